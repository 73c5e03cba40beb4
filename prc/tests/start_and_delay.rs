//! The periodic start (`start_periodic`) and the design for a known input delay
//! (`design_delay`) on the math crate: the structured step with the delay chain against
//! the dense eq. 19, the at-rest start with the delay, and the periodic start against the
//! state a long run converges to.

// Channel loops index several arrays at once.
#![allow(clippy::needless_range_loop)]

mod common;

use prc::analysis::{Perturbation, sampled_plant};
use prc::closed_loop::{DiscretePlant, simulate};
use prc::controller::{Controller, ControllerConfig, DesignError};

const R0: [f64; 2] = [-40.019487185716294, 95.07413519068092];

#[test]
fn delayed_observer_step_equals_dense_formula() {
    let arm = common::arm(0.05);
    let rnd = common::random_plant(7, 0.05);
    for (plant, scale) in [(&arm, 50.0), (&rnd, 1.0)] {
        for d in [1usize, 3] {
            for base in [ControllerConfig::default(), ControllerConfig::robust()] {
                let cfg = ControllerConfig {
                    design_delay: d,
                    ..base
                };
                let mut c = Controller::design_with_blocks(
                    cfg.clone(),
                    &plant.am,
                    &plant.bm,
                    &plant.cm,
                    Some(&plant.blocks),
                    &[0.0; 2],
                )
                .unwrap();
                let n = plant.am.nrows();
                assert_eq!(c.dims(), (n + 2 * d, 2));
                assert_eq!(c.z_hat().len(), n + 2 * d + c.internal_model().dim());
                assert_eq!(c.design_model().0.nrows(), n + 2 * d);
                let worst = common::worst_observer_step_error(&mut c, scale);
                assert!(worst < 1e-12, "d = {d}, K = {}: {worst:e}", cfg.harmonics);
            }
        }
    }
}

#[test]
fn at_rest_start_with_a_design_delay_is_an_equilibrium() {
    let ss = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    let arm = common::arm(0.05);
    for d in [1usize, 2] {
        // The true plant with the dead time d·Ts, sampled exactly (delayed inputs as states).
        let plant =
            sampled_plant(&ss, 0.05, &Perturbation::uniform(2, 1.0, d as f64 * 0.05)).unwrap();
        for base in [ControllerConfig::default(), ControllerConfig::robust()] {
            let cfg = ControllerConfig {
                design_delay: d,
                ..base
            };
            let mut c = Controller::design(cfg, &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
            common::assert_stays_at_rest(&mut c, &plant, &R0, 200, 1e-8, &format!("d = {d}"));
        }
    }
}

/// A periodic reference with content inside and outside the internal model.
fn reference(k: u64, r: &mut [f64]) {
    let w = 2.0 * std::f64::consts::PI * (k % 400) as f64 / 400.0;
    r[0] = 1.0 + (w).cos() + 0.3 * (3.0 * w).sin() + 0.1 * (7.0 * w).cos();
    r[1] = -0.5 + 0.8 * (2.0 * w).sin() + 0.2 * (5.0 * w).cos();
}

fn error_per_period(sim: &prc::closed_loop::Simulation, period: usize) -> Vec<f64> {
    (0..2)
        .flat_map(|i| sim.error(i)[period * 400..(period + 1) * 400].to_vec())
        .collect()
}

#[test]
fn periodic_start_is_the_state_a_long_run_converges_to() {
    // The random plant (fast, stable) with the modal K = 2 design, the plant at rest at r(0).
    let tp = common::random_plant(7, 0.05);
    let plant = DiscretePlant::new(tp.am.clone(), tp.bm.clone(), tp.cm.clone());
    let mut r0 = [0.0; 2];
    reference(0, &mut r0);
    for d in [0usize, 1] {
        let delayed = prc::delay::with_input_delay(&tp.am, &tp.bm, &tp.cm, d);
        let plant = if d == 0 {
            plant.clone()
        } else {
            DiscretePlant::new(delayed.0, delayed.1, delayed.2)
        };
        let x0 = plant.at_rest_state(&r0).unwrap();
        let cfg = ControllerConfig {
            design_delay: d,
            ..ControllerConfig::modal(2)
        };
        // The observer converges slowly (about 5 % per period): run long enough that the
        // last periods agree to far below the tolerances.
        let periods = 300;
        let mut long = Controller::design(cfg.clone(), &tp.am, &tp.bm, &tp.cm, &r0).unwrap();
        let sim_long = simulate(&mut long, &plant, &x0, &reference, None, periods * 400).unwrap();
        let converged = error_per_period(&sim_long, periods - 1);
        let amplitude = converged.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        // Largest |Δe| against the converged period, from sample `from` of period `p` on.
        let diff_from = |sim: &prc::closed_loop::Simulation, p: usize, from: usize| {
            let e = error_per_period(sim, p);
            (0..2)
                .flat_map(|i| (from..400).map(move |k| i * 400 + k))
                .map(|j| (e[j] - converged[j]).abs())
                .fold(0.0, f64::max)
        };
        let drift = diff_from(&sim_long, periods - 2, 0);
        let periodic_cfg = ControllerConfig {
            start_periodic: true,
            ..cfg
        };
        let mut c = Controller::design_with_reference(
            periodic_cfg,
            &tp.am,
            &tp.bm,
            &tp.cm,
            None,
            &reference,
        )
        .unwrap();
        let figures = c.periodic_start().unwrap().clone();
        assert!(figures.residual < 1e-10, "{figures:?}");
        assert!(figures.spectral_radius < 1.0);
        let sim = simulate(&mut c, &plant, &x0, &reference, None, 3 * 400).unwrap();
        let first_at_rest = diff_from(&sim_long, 0, 0);
        eprintln!(
            "d = {d}: periodic error amplitude {amplitude:.3e}; periodic start vs converged: period 1 {:.2e} (from sample 100 on {:.2e}), period 2 {:.2e}, period 3 {:.2e}; at-rest start period 1 {first_at_rest:.2e}; long-run drift {drift:.1e}; {figures:?}",
            diff_from(&sim, 0, 0),
            diff_from(&sim, 0, 100),
            diff_from(&sim, 1, 0),
            diff_from(&sim, 2, 0),
        );
        assert!(
            drift <= 1e-9 * amplitude,
            "the long run has not converged: {drift:e}"
        );
        // The only transient left is the plant's offset from the orbit at the start, which
        // decays with the fast MPC loop within the first samples (ρ(Am − Bm K) ≈ 0.77).
        assert!(diff_from(&sim, 1, 0) <= 1e-8 * amplitude, "d = {d}");
        assert!(diff_from(&sim, 2, 0) <= 1e-8 * amplitude, "d = {d}");
        assert!(diff_from(&sim, 0, 100) <= 1e-6 * amplitude, "d = {d}");
        assert!(
            first_at_rest > 0.5 * amplitude,
            "the at-rest start is not on the orbit"
        );
        // The figures of the orbit are those of the converged run.
        for i in 0..2 {
            let e = &converged[i * 400..(i + 1) * 400];
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / 400.0).sqrt();
            assert!((figures.rms_error[i] - rms).abs() <= 1e-8 * rms);
        }
    }
}

#[test]
fn periodic_start_needs_the_reference_over_a_period_and_the_rest_start() {
    let arm = common::arm(0.05);
    let cfg = ControllerConfig {
        start_periodic: true,
        ..ControllerConfig::default()
    };
    let err = Controller::design(cfg.clone(), &arm.am, &arm.bm, &arm.cm, &R0).unwrap_err();
    assert!(
        matches!(err, DesignError::Config(ref e) if e.name == "start_periodic"),
        "{err}"
    );
    let no_rest = ControllerConfig {
        start_at_rest: false,
        ..cfg
    };
    let err = Controller::design_with_reference(
        no_rest,
        &arm.am,
        &arm.bm,
        &arm.cm,
        None,
        &|_, r: &mut [f64]| r.copy_from_slice(&R0),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid parameter `start_periodic` = true: must be false while start_at_rest = false: the periodic start assumes the plant at rest at r(0)"
    );
}

#[test]
fn periodic_start_of_a_constant_reference_is_the_rest_start() {
    let arm = common::arm(0.05);
    for base in [ControllerConfig::default(), ControllerConfig::robust()] {
        let rest = Controller::design(base.clone(), &arm.am, &arm.bm, &arm.cm, &R0).unwrap();
        let periodic = Controller::design_with_reference(
            ControllerConfig {
                start_periodic: true,
                ..base
            },
            &arm.am,
            &arm.bm,
            &arm.cm,
            None,
            &|_, r: &mut [f64]| r.copy_from_slice(&R0),
        )
        .unwrap();
        let dz = rest
            .z_hat()
            .iter()
            .zip(periodic.z_hat())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(dz <= 1e-7, "{dz:e}");
        for i in 0..2 {
            assert!((rest.u()[i] - periodic.u()[i]).abs() <= 1e-8);
            assert!((rest.u_prev()[i] - periodic.u_prev()[i]).abs() <= 1e-8);
        }
    }
}
