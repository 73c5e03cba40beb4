//! Closed loop: observer and loop stability, internal-model disturbance rejection, the
//! arm with the pick-and-place reference (docs/interface.md §7 figures), constraints in the loop.

// Channel loops index several arrays at once; iterators would hide the math.
#![allow(clippy::needless_range_loop)]

mod common;

use nalgebra::DVector;
use prc::closed_loop::{DiscretePlant, closed_loop_matrix, simulate, spectral_radius};
use prc::constraints::{Limits, QpStatus};
use prc::controller::{Controller, ControllerConfig};

const N: usize = 400;

fn nominal(tp: &common::TestPlant) -> DiscretePlant {
    DiscretePlant::new(tp.am.clone(), tp.bm.clone(), tp.cm.clone())
}

#[test]
fn observer_and_loop_are_stable_over_rob() {
    let rnd = common::random_plant(7, 0.05);
    let arm = common::arm(0.05);
    for (name, tp) in [("random", &rnd), ("arm", &arm)] {
        for base in [ControllerConfig::default(), ControllerConfig::modal(2)] {
            for rob in [1e3, 1e4, 1e5] {
                let cfg = ControllerConfig {
                    rob,
                    ..base.clone()
                };
                let c = Controller::design(cfg, &tp.am, &tp.bm, &tp.cm, &[0.0; 2]).unwrap();
                assert!(c.dare_residual() <= 1e-8);
                let rho_obs = spectral_radius(&(c.ao() - c.kob() * c.co())).unwrap();
                let rho_sf = spectral_radius(&(&tp.am - &tp.bm * c.mpc_gain())).unwrap();
                let rho = spectral_radius(&closed_loop_matrix(&c, &nominal(tp))).unwrap();
                assert!(rho_obs < 1.0, "{name} rob={rob}: observer rho {rho_obs}");
                assert!(rho < 1.0, "{name} rob={rob}: closed loop rho {rho}");
                // Separation principle: plant = model gives eig(Am − BmK) ∪ eig(Ao − KobCo).
                assert!(
                    (rho - rho_obs.max(rho_sf)).abs() < 1e-6,
                    "{name} rob={rob}: {rho} vs {rho_obs} / {rho_sf}"
                );
            }
        }
    }
}

/// d(k) (input disturbance) and r(k) made only of the modes of D: a constant and the
/// harmonics 1..=2 of the N-sample period.
fn harmonic_signal(k: u64, amp: [f64; 2], phase: f64, harmonics: &[usize]) -> [f64; 2] {
    let w = 2.0 * std::f64::consts::PI / N as f64;
    let mut out = [amp[0] * 0.5, -amp[1] * 0.3];
    for (j, &h) in harmonics.iter().enumerate() {
        let a = w * h as f64 * k as f64 + phase * (j + 1) as f64;
        out[0] += amp[0] * a.cos() / (j + 1) as f64;
        out[1] += amp[1] * (a + 0.7).sin() / (j + 1) as f64;
    }
    out
}

fn max_error_last_period(sim: &prc::closed_loop::Simulation) -> f64 {
    let len = sim.y.len();
    (0..2)
        .map(|ch| {
            sim.error(ch)[len - N..]
                .iter()
                .fold(0.0f64, |a, e| a.max(e.abs()))
        })
        .fold(0.0, f64::max)
}

fn run_periodic(
    tp: &common::TestPlant,
    cfg: ControllerConfig,
    periods: usize,
    dist_harmonics: &[usize],
) -> f64 {
    let mut c = Controller::design(cfg, &tp.am, &tp.bm, &tp.cm, &[0.0; 2]).unwrap();
    let x0 = DVector::zeros(tp.am.nrows());
    let sim = simulate(
        &mut c,
        &nominal(tp),
        &x0,
        &|k, r: &mut [f64]| r.copy_from_slice(&harmonic_signal(k, [1.0, 0.5], 0.3, &[1, 2])),
        Some(&|k, d: &mut [f64]| {
            d.copy_from_slice(&harmonic_signal(k, [0.4, 0.8], 1.1, dist_harmonics))
        }),
        periods * N,
    )
    .unwrap();
    max_error_last_period(&sim)
}

#[test]
fn periodic_disturbance_and_reference_in_d_are_rejected() {
    let rnd = common::random_plant(7, 0.05);
    let arm = common::arm(0.05);
    let cfg = || ControllerConfig {
        start_at_rest: false,
        ..ControllerConfig::default()
    };
    let e = run_periodic(&rnd, cfg(), 6, &[1, 2]);
    assert!(e < 1e-6, "random plant, companion: max error {e:e}");
    let e = run_periodic(&arm, cfg(), 6, &[1, 2]);
    assert!(e < 1e-6, "arm, Table 1: max error {e:e}");
    // The modal observer is much slower on this plant (ρ ≈ 0.9996) but converges as well.
    let e = run_periodic(
        &rnd,
        ControllerConfig {
            start_at_rest: false,
            ..ControllerConfig::modal(2)
        },
        120,
        &[1, 2],
    );
    assert!(e < 1e-6, "random plant, modal: max error {e:e}");
    // Negative control: a 3rd harmonic is not in D (K = 2) and is not rejected.
    let e = run_periodic(&rnd, cfg(), 6, &[1, 3]);
    assert!(e > 1e-5, "3rd harmonic unexpectedly rejected: {e:e}");
    // … but it is with K = 3 (on the arm: for this random plant the companion K = 3
    // observer DARE is too ill-conditioned, ‖P‖ ≈ 1e15, and the design refuses it).
    let e = run_periodic(
        &arm,
        ControllerConfig {
            harmonics: 3,
            start_at_rest: false,
            ..ControllerConfig::default()
        },
        8,
        &[1, 3],
    );
    assert!(e < 1e-6, "K = 3: max error {e:e}");
}

fn rms_last_period(sim: &prc::closed_loop::Simulation, ch: usize) -> f64 {
    let e = sim.error(ch);
    let tail = &e[e.len() - N..];
    (tail.iter().map(|v| v * v).sum::<f64>() / N as f64).sqrt()
}

fn pick_and_place(k: u64, r: &mut [f64]) {
    r.copy_from_slice(&common::pick_and_place(k));
}

#[test]
fn arm_pick_and_place_matches_spec_figures() {
    // docs/interface.md §7: RMS tracking error about 0.18 / 0.29 deg for Table 1 and 0.005 / 0.008 deg
    // for the robust configuration from the 20th period on.
    let arm = common::arm(0.05);
    let plant = nominal(&arm);
    let r0 = common::pick_and_place(0);
    let x0 = plant.at_rest_state(&r0).unwrap();
    for (cfg, periods, lo, hi) in [
        (ControllerConfig::default(), 3, [0.17, 0.27], [0.20, 0.30]),
        (
            ControllerConfig::robust(),
            21,
            [0.004, 0.006],
            [0.006, 0.009],
        ),
    ] {
        let mut c = Controller::design(cfg, &arm.am, &arm.bm, &arm.cm, &r0).unwrap();
        let sim = simulate(&mut c, &plant, &x0, &pick_and_place, None, periods * N).unwrap();
        for ch in 0..2 {
            let rms = rms_last_period(&sim, ch);
            assert!(rms > lo[ch] && rms < hi[ch], "y{}: RMS {rms}", ch + 1);
        }
        // The at-rest start holds the pick posture until the first move at t = 1 s.
        for k in 0..20 {
            assert!((sim.y[k][0] - r0[0]).abs() < 1e-9 && (sim.y[k][1] - r0[1]).abs() < 1e-9);
        }
    }
}

#[test]
fn input_gain_robustness_matches_spec() {
    // docs/interface.md §7: Table 1 stable for a uniform input gain of about 0.93–1.07, the robust
    // configuration for 0.3–3.
    let arm = common::arm(0.05);
    let rho = |c: &Controller, g: f64| {
        let mut p = nominal(&arm);
        p.gain = vec![g, g];
        spectral_radius(&closed_loop_matrix(c, &p)).unwrap()
    };
    let t1 = Controller::design(
        ControllerConfig::default(),
        &arm.am,
        &arm.bm,
        &arm.cm,
        &[0.0; 2],
    )
    .unwrap();
    assert!(rho(&t1, 0.94) < 1.0 && rho(&t1, 1.06) < 1.0);
    assert!(rho(&t1, 0.92) > 1.0 && rho(&t1, 1.08) > 1.0);
    let rb = Controller::design(
        ControllerConfig::robust(),
        &arm.am,
        &arm.bm,
        &arm.cm,
        &[0.0; 2],
    )
    .unwrap();
    assert!(rho(&rb, 0.3) < 1.0 && rho(&rb, 3.0) < 1.0);
    assert!(rho(&rb, 3.5) > 1.0);
}

#[test]
fn rate_and_amplitude_limits_hold_in_the_loop() {
    let arm = common::arm(0.05);
    let plant = nominal(&arm);
    let r0 = common::pick_and_place(0);
    let x0 = plant.at_rest_state(&r0).unwrap();
    let limits = Limits {
        u_min: vec![-45.0, -50.0],
        u_max: vec![62.0, 97.0],
        du_max: vec![2.0, 2.0],
        ..Limits::none()
    };
    let cfg = ControllerConfig {
        limits: limits.clone(),
        ..ControllerConfig::default()
    };
    let mut c = Controller::design(cfg, &arm.am, &arm.bm, &arm.cm, &r0).unwrap();
    let sim = simulate(&mut c, &plant, &x0, &pick_and_place, None, 3 * N).unwrap();
    let mut u_prev = r0; // u(−1) = u* = r(0) for the nominal arm
    for (k, u) in sim.u.iter().enumerate() {
        for ch in 0..2 {
            assert!(u[ch] <= limits.u_max[ch] + 1e-7 && u[ch] >= limits.u_min[ch] - 1e-7);
            assert!(
                (u[ch] - u_prev[ch]).abs() <= limits.du_max[ch] + 1e-7,
                "k={k}: |Δu| = {}",
                (u[ch] - u_prev[ch]).abs()
            );
        }
        u_prev = [u[0], u[1]];
    }
    let solved = sim
        .qp_status
        .iter()
        .filter(|s| **s == QpStatus::Solved)
        .count();
    assert!(
        solved > 50,
        "rate limit should bind during the moves ({solved})"
    );
    assert!(sim.qp_status.iter().all(|s| *s != QpStatus::Fallback));
    // Still tracks (unconstrained, |Δu2| peaks at 5.3 per sample; RMS 0.21 / 0.56 here).
    for ch in 0..2 {
        assert!(rms_last_period(&sim, ch) < 1.0);
    }
}
