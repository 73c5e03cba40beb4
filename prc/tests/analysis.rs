//! The design analysis (`prc::analysis`): the key facts of the study and
//! cross-checks of every ingredient against an independent computation.

// Channel loops index several arrays at once; iterators would hide the math.
#![allow(clippy::needless_range_loop)]

mod common;

use nalgebra::{Complex, DMatrix, DVector};
use prc::analysis::{
    Bound, C64, ClosedLoop, MarginOptions, Perturbation, growth_rate, loop_spectral_radius,
    margins, sampled_plant,
};
use prc::closed_loop::{DiscretePlant, spectral_radius};
use prc::controller::{Controller, ControllerConfig};
use prc::mpc::InputBasis;
use prc::plant::{Plant, PlantParams};
use prc::realization::{BlockStateSpace, ccf16};

const N: usize = 400;

fn model() -> BlockStateSpace {
    ccf16(&prc::model::TfModel::arm()).unwrap()
}

fn table1(rob: f64) -> ControllerConfig {
    ControllerConfig {
        rob,
        ..ControllerConfig::default()
    }
}

fn design(cfg: ControllerConfig) -> Controller {
    let arm = common::arm(0.05);
    Controller::design(cfg, &arm.am, &arm.bm, &arm.cm, &common::pick_and_place(0)).unwrap()
}

fn closed_loop(c: &Controller, gain: f64, dead_time: f64) -> (DiscretePlant, ClosedLoop) {
    let p = sampled_plant(&model(), 0.05, &Perturbation::uniform(2, gain, dead_time)).unwrap();
    let cl = ClosedLoop::new(c, &p).unwrap();
    (p, cl)
}

fn harmonic_omegas(k: usize) -> Vec<f64> {
    (0..=k)
        .map(|i| 2.0 * std::f64::consts::PI * i as f64 / N as f64)
        .collect()
}

/// The spectral radius of the loop of `c` with the design model under a uniform input
/// gain `g`, built here by hand and solved by nalgebra's own eigenvalue routine: the
/// plant (Am, g·Bm, Cm) and the controller in predictor form, x̂⁺ = Ac x̂ + Kob (y − r),
/// u = −Kz x̂ with Ac = Ao − Bo Kz − Kob Co (r = 0: the loop's free response), so
/// [x; x̂]⁺ = [[Am, −g Bm Kz], [Kob Cm, Ac]] [x; x̂].
fn rho_by_hand(c: &Controller, g: f64) -> f64 {
    let arm = common::arm(0.05);
    let kz = c.state_feedback();
    let ac = c.ao() - c.bo() * &kz - c.kob() * c.co();
    let (n, m) = (arm.am.nrows(), ac.nrows());
    let mut a = DMatrix::zeros(n + m, n + m);
    a.view_mut((0, 0), (n, n)).copy_from(&arm.am);
    a.view_mut((0, n), (n, m)).copy_from(&(-g * &arm.bm * &kz));
    a.view_mut((n, 0), (m, n)).copy_from(&(c.kob() * &arm.cm));
    a.view_mut((n, n), (m, m)).copy_from(&ac);
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[test]
fn perturbed_loops_reproduce_the_paper_finding() {
    // Paper sec. 4 / Figure 4: rob = 1e3 loses stability under model error, 1e4 and 1e5
    // do not. In the ccf16 coordinates this is a uniform input gain of 0.93. Every ρ of
    // `loop_spectral_radius` (balancing + real Schur on prc's closed-loop matrices) equals
    // the one of the loop built by hand above.
    let m = model();
    let mut rho = std::collections::HashMap::new();
    for rob in [1e3, 1e4, 1e5] {
        let c = design(table1(rob));
        for g in [1.0, 0.93] {
            let r = loop_spectral_radius(&c, &m, &Perturbation::uniform(2, g, 0.0)).unwrap();
            let by_hand = rho_by_hand(&c, g);
            assert!(
                (r - by_hand).abs() < 1e-9,
                "rob {rob}, gain {g}: rho {r} vs {by_hand} by hand"
            );
            rho.insert((rob as u64, (g * 100.0) as u64), r);
        }
    }
    let (r3, r4, r5) = (rho[&(1000, 93)], rho[&(10_000, 93)], rho[&(100_000, 93)]);
    eprintln!("rho at gain 0.93: rob 1e3 {r3}, 1e4 {r4}, 1e5 {r5}");
    for rob in [1000, 10_000, 100_000] {
        assert!(
            rho[&(rob, 100)] < 1.0,
            "rob {rob}: the nominal loop is unstable"
        );
    }
    assert!(r3 > 1.0, "rob 1e3 at gain 0.93 must be unstable: {r3}");
    assert!(
        r4 < 1.0 && r5 < 1.0,
        "rob 1e4 / 1e5 at gain 0.93: {r4} / {r5}"
    );
}

#[test]
fn sensitivity_vanishes_at_the_embedded_harmonics() {
    // Internal model principle: S(e^{jω_k}) = 0 at every embedded harmonic, for the true
    // plant too (gain and dead-time errors), as long as the loop is stable.
    for (name, cfg, gain, tau) in [
        ("Table 1", table1(1e4), 1.0, 0.0),
        ("Table 1, gain 1.03, 2 ms", table1(1e4), 1.03, 0.002),
        ("modal K = 10", ControllerConfig::modal(10), 1.0, 0.0),
        ("robust", ControllerConfig::robust(), 1.0, 0.0),
        (
            "robust, gain 2, 80 ms",
            ControllerConfig::robust(),
            2.0,
            0.08,
        ),
    ] {
        let k = cfg.harmonics;
        let c = design(cfg);
        let (_, cl) = closed_loop(&c, gain, tau);
        assert!(cl.spectral_radius().unwrap() < 1.0, "{name}: unstable");
        let s = cl.sigma(&harmonic_omegas(k));
        let worst = s.iter().map(|p| p.s_max).fold(0.0, f64::max);
        eprintln!(
            "{name}: max σmax(S) over the {} harmonics = {worst:.2e}",
            k + 1
        );
        assert!(worst < 1e-6, "{name}: |S| at a harmonic = {worst:e}");
        for p in &s {
            assert!((p.t_max - 1.0).abs() < 1e-6 && (p.t_min - 1.0).abs() < 1e-6);
        }
        // Half-way beyond the last harmonic S is far from its notches (the fast Table 1
        // observer makes the whole band below 0.1 Hz small, but not that small).
        let mid = cl.sigma(&[2.0 * std::f64::consts::PI * (k as f64 + 0.5) / N as f64]);
        assert!(mid[0].s_max > 1e3 * worst, "{name}: {:e}", mid[0].s_max);
    }
}

/// (zI − A)⁻¹ B by a dense complex LU solve.
fn resolvent(a: &DMatrix<f64>, b: &DMatrix<f64>, z: C64) -> DMatrix<C64> {
    let n = a.nrows();
    let m = DMatrix::from_diagonal_element(n, n, z) - a.map(|x| Complex::new(x, 0.0));
    m.lu().solve(&b.map(|x| Complex::new(x, 0.0))).unwrap()
}

#[test]
fn s_and_t_match_the_loop_transfer_functions() {
    // S = (I − P C)⁻¹ with P(z) the true plant and C(z) = −Kz (zI − Ac)⁻¹ Kob the
    // controller (u = C(z)·(y − r)), evaluated directly away from the harmonics.
    let c = design(table1(1e4));
    let (plant, cl) = closed_loop(&c, 1.04, 0.0123);
    let kz = c.state_feedback();
    let ac = c.ao() - c.bo() * &kz - c.kob() * c.co();
    let g = DMatrix::from_diagonal(&DVector::from_column_slice(&plant.gain));
    let omegas = [0.013, 0.2, 0.9, 2.5, std::f64::consts::PI];
    let resp = cl.response(&omegas);
    let sig = cl.sigma(&omegas);
    for (i, &w) in omegas.iter().enumerate() {
        let z = C64::from_polar(1.0, w);
        let pz = plant.c.map(|x| Complex::new(x, 0.0)) * resolvent(&plant.a, &(&plant.b * &g), z);
        let cz = -(kz.map(|x| Complex::new(x, 0.0)) * resolvent(&ac, c.kob(), z));
        let eye = DMatrix::<C64>::identity(2, 2);
        let s_direct = (&eye - &pz * &cz).try_inverse().unwrap();
        let s = &eye + resp[i].as_ref().unwrap();
        // Relative to max(‖S‖, ‖T‖) ≥ 1/2: where |S| is tiny both forms carry the
        // cancellation error of I + G (the direct one also that of a large P·C).
        let scale = s_direct.norm().max(resp[i].as_ref().unwrap().norm());
        let err = (&s - &s_direct).norm() / scale;
        assert!(err < 1e-9, "ω = {w}: relative difference {err:e}");
        // T = I − S = −G, and the closed-form singular values.
        let t = -resp[i].as_ref().unwrap();
        let sv = s.clone().singular_values();
        assert!((sig[i].s_max - sv.max()).abs() < 1e-9 * sv.max());
        assert!((sig[i].s_min - sv.min()).abs() < 1e-9 * sv.max());
        let tv = t.singular_values();
        assert!((sig[i].t_max - tv.max()).abs() < 1e-9 * tv.max());
    }
}

#[test]
fn periodic_error_from_s_equals_the_time_domain_steady_state() {
    for (cfg, periods) in [(table1(1e4), 4), (ControllerConfig::modal(10), 40)] {
        let mut c = design(cfg);
        let (plant, cl) = closed_loop(&c, 1.0, 0.0);
        let r: Vec<Vec<f64>> = (0..N as u64)
            .map(|k| common::pick_and_place(k).to_vec())
            .collect();
        let pred = cl.periodic_error_rms(&r).unwrap();
        let sim = common::run_pick_and_place(&mut c, &plant, periods * N);
        for ch in 0..2 {
            let e = sim.error(ch);
            let tail = &e[e.len() - N..];
            let rms = (tail.iter().map(|v| v * v).sum::<f64>() / N as f64).sqrt();
            assert!(
                (rms - pred[ch]).abs() < 1e-8 * pred[ch],
                "channel {ch}: time domain {rms} vs −S·r {}",
                pred[ch]
            );
        }
    }
}

#[test]
fn robust_configuration_margins() {
    // docs/interface.md §7: stable for uniform input gains 0.3 and 3 and for an input
    // dead time of 0.1 s.
    let c = design(ControllerConfig::robust());
    let m = model();
    for (g, tau) in [(0.3, 0.0), (3.0, 0.0), (1.0, 0.1)] {
        let rho = loop_spectral_radius(&c, &m, &Perturbation::uniform(2, g, tau)).unwrap();
        assert!(rho < 1.0, "gain {g}, dead time {tau}: rho {rho}");
    }
    let mg = margins(&c, &m, &Perturbation::nominal(2), &MarginOptions::default()).unwrap();
    eprintln!("robust margins: {mg:?}");
    assert!(mg.gain_low.value() < 0.3, "{:?}", mg.gain_low);
    assert!(mg.gain_high.value() > 3.0, "{:?}", mg.gain_high);
    assert!(
        matches!(mg.dead_time, Bound::At(t) if t > 0.1 && t < 0.2),
        "{:?}",
        mg.dead_time
    );
}

#[test]
fn margins_bracket_the_stability_boundary() {
    let c = design(table1(1e4));
    let m = model();
    let mg = margins(&c, &m, &Perturbation::nominal(2), &MarginOptions::default()).unwrap();
    let rho =
        |g: f64, tau: f64| loop_spectral_radius(&c, &m, &Perturbation::uniform(2, g, tau)).unwrap();
    let (Bound::At(lo), Bound::At(hi), Bound::At(tau)) = (mg.gain_low, mg.gain_high, mg.dead_time)
    else {
        panic!("Table 1 has finite margins: {mg:?}");
    };
    eprintln!("Table 1 margins: gain {lo} – {hi}, dead time {tau}");
    // docs/interface.md §7: about 0.93–1.07 and under about 4 ms.
    assert!(lo > 0.92 && lo < 0.94 && hi > 1.06 && hi < 1.08 && tau > 0.002 && tau < 0.004);
    let d = 1e-4;
    assert!(rho(lo * (1.0 + d), 0.0) < 1.0 && rho(lo * (1.0 - d), 0.0) > 1.0);
    assert!(rho(hi * (1.0 - d), 0.0) < 1.0 && rho(hi * (1.0 + d), 0.0) > 1.0);
    assert!(rho(1.0, tau * (1.0 - d)) < 1.0 && rho(1.0, tau * (1.0 + d)) > 1.0);
}

#[test]
fn exact_dead_time_model_matches_the_plant_simulator() {
    // The sampled loop model (Φ, Γ0, Γ1 and the delay line) against prc::plant::Plant,
    // which integrates the dead time piecewise, for fractional and whole-sample delays.
    let ss = model();
    let gain = [0.9, 1.15];
    for tau in [0.0, 0.0123, 0.05, 0.0731, 0.1, 0.1499] {
        let params = PlantParams {
            y_start: vec![0.0, 0.0],
            gain: gain.to_vec(),
            dead_time: tau,
            ..PlantParams::arm()
        };
        let mut plant = Plant::new(&ss, &params, &[0.0, 0.0]).unwrap();
        let dp = sampled_plant(
            &ss,
            0.05,
            &Perturbation {
                gain: gain.to_vec(),
                dead_time: tau,
            },
        )
        .unwrap();
        let g = DMatrix::from_diagonal(&DVector::from_column_slice(&dp.gain));
        let bg = &dp.b * g;
        let mut x = DVector::zeros(dp.a.nrows());
        let mut rng = common::Rng(11);
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for _ in 0..300 {
            let u = [10.0 * rng.next(), 10.0 * rng.next()];
            let y = &dp.c * &x;
            for i in 0..2 {
                worst = worst.max((y[i] - plant.outputs()[i]).abs());
                scale = scale.max(y[i].abs());
            }
            plant.step(0.05, &u, &[0.0, 0.0]).unwrap();
            x = &dp.a * &x + &bg * DVector::from_column_slice(&u);
        }
        eprintln!("dead time {tau}: max |Δy| = {worst:.2e} (|y| up to {scale:.1})");
        assert!(worst <= 1e-10 * scale, "dead time {tau}: {worst:e}");
    }
}

#[test]
fn spectral_radius_is_reliable_for_the_250_state_loop() {
    // Plant = model: the separation principle gives the loop's eigenvalues as those of
    // Am − Bm K and Ao − Kob Co; balancing + real Schur on the 250-state loop must agree.
    let c = design(ControllerConfig::robust());
    let arm = common::arm(0.05);
    let (_, cl) = closed_loop(&c, 1.0, 0.0);
    assert_eq!(cl.n_states(), 250);
    let rho = cl.spectral_radius().unwrap();
    let rho_obs = spectral_radius(&(c.ao() - c.kob() * c.co())).unwrap();
    let rho_sf = spectral_radius(&(&arm.am - &arm.bm * c.mpc_gain())).unwrap();
    assert!(
        (rho - rho_obs.max(rho_sf)).abs() < 1e-9,
        "{rho} vs {rho_obs} / {rho_sf}"
    );
    // The same eigenvalues as a set (each loop eigenvalue close to one of the parts').
    let mut parts = prc::closed_loop::eigenvalues(&(c.ao() - c.kob() * c.co())).unwrap();
    parts.extend(prc::closed_loop::eigenvalues(&(&arm.am - &arm.bm * c.mpc_gain())).unwrap());
    for z in cl.eigenvalues().unwrap() {
        let d = parts
            .iter()
            .map(|p| (p - z).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d < 1e-6,
            "loop eigenvalue {z} is {d:e} from the separated ones"
        );
    }
    // An unstable loop: the free response grows at the rate of the spectral radius.
    let c3 = design(table1(1e3));
    let (_, cl3) = closed_loop(&c3, 0.93, 0.0);
    let rho3 = cl3.spectral_radius().unwrap();
    let x0 = DVector::from_fn(cl3.n_states(), |i, _| ((i * 7919) % 13) as f64 - 6.0);
    let growth = growth_rate(&cl3.a, &x0, 20_000);
    assert!(
        (growth - rho3).abs() < 2e-4,
        "growth {growth} vs rho {rho3}"
    );
    assert!(growth > 1.0);
}

#[test]
fn noise_gain_equals_the_impulse_response_energy() {
    let c = design(table1(1e4));
    let (_, cl) = closed_loop(&c, 1.0, 0.0);
    let h2 = cl.noise_gains().unwrap();
    // Σ_k ‖row_i(C A^k B)‖², truncated where ρ^k is negligible (ρ = 0.93: 0.93^3000 ≈ 1e-95).
    let mut x = cl.b.clone();
    let mut e = [0.0; 2];
    for _ in 0..3000 {
        let y = &cl.c * &x;
        for i in 0..2 {
            e[i] += y.row(i).norm_squared();
        }
        x = &cl.a * x;
    }
    for i in 0..2 {
        assert!(
            (h2[i] - e[i].sqrt()).abs() < 1e-7 * h2[i],
            "{} vs {}",
            h2[i],
            e[i].sqrt()
        );
    }
    // An unstable loop has no H2 norm.
    let c3 = design(table1(1e3));
    let (_, cl3) = closed_loop(&c3, 0.93, 0.0);
    assert!(cl3.noise_gains().is_none());
}

fn laguerre(a: f64, terms: usize, base: ControllerConfig) -> ControllerConfig {
    ControllerConfig {
        basis: InputBasis::Laguerre { a, terms },
        ..base
    }
}

fn run_loop(cfg: ControllerConfig, periods: usize) -> prc::closed_loop::Simulation {
    let mut c = design(cfg);
    let (plant, _) = closed_loop(&c, 1.0, 0.0);
    common::run_pick_and_place(&mut c, &plant, periods * N)
}

fn max_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn laguerre_with_a_zero_equals_the_pulse_basis() {
    // `laguerre_a = 0` with N functions is the pulse basis with Nc = N, for the
    // gain and for closed-loop runs (unconstrained and with rate + all-moves limits).
    let limits = prc::constraints::Limits {
        u_min: vec![-45.0, -50.0],
        u_max: vec![62.0, 97.0],
        du_max: vec![2.0, 2.0],
        all_moves: true,
        ..prc::constraints::Limits::none()
    };
    for n in [2, 3, 6] {
        let pulse = ControllerConfig {
            nc: n,
            ..ControllerConfig::default()
        };
        let lag = laguerre(0.0, n, pulse.clone());
        let (cp, cl) = (design(pulse.clone()), design(lag.clone()));
        let d = (cp.mpc_gain() - cl.mpc_gain()).amax();
        assert!(
            d <= 1e-12 * cp.mpc_gain().amax(),
            "N = {n}: gain differs by {d:e}"
        );
        let (sp, sl) = (run_loop(pulse.clone(), 2), run_loop(lag.clone(), 2));
        assert!(max_diff(&sp.y, &sl.y) <= 1e-12 * 100.0, "N = {n}: y");
        assert!(max_diff(&sp.u, &sl.u) <= 1e-12 * 100.0, "N = {n}: u");
        let limited = |c: ControllerConfig| ControllerConfig {
            limits: limits.clone(),
            ..c
        };
        let (sp, sl) = (run_loop(limited(pulse), 1), run_loop(limited(lag), 1));
        assert!(
            sp.qp_status
                .iter()
                .any(|s| *s != prc::constraints::QpStatus::Unconstrained)
        );
        assert!(max_diff(&sp.u, &sl.u) <= 1e-9, "N = {n}: constrained u");
    }
}

#[test]
fn laguerre_loop_is_stable_and_respects_move_limits() {
    let cfg = laguerre(0.6, 3, ControllerConfig::default());
    let c = design(cfg.clone());
    let (_, cl) = closed_loop(&c, 1.0, 0.0);
    assert!(cl.spectral_radius().unwrap() < 1.0);
    // Notches at the harmonics do not depend on the MPC parameterization.
    let worst = cl
        .sigma(&harmonic_omegas(2))
        .iter()
        .map(|p| p.s_max)
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst:e}");
    let limits = prc::constraints::Limits {
        u_min: vec![-45.0, -50.0],
        u_max: vec![62.0, 97.0],
        all_moves: true,
        ..prc::constraints::Limits::none()
    };
    let sim = run_loop(
        ControllerConfig {
            limits: limits.clone(),
            ..cfg
        },
        2,
    );
    for u in &sim.u {
        for ch in 0..2 {
            assert!(u[ch] <= limits.u_max[ch] + 1e-7 && u[ch] >= limits.u_min[ch] - 1e-7);
        }
    }
    assert!(
        sim.qp_status
            .iter()
            .all(|s| *s != prc::constraints::QpStatus::Fallback)
    );
    assert!(sim.qp_status.contains(&prc::constraints::QpStatus::Solved));
}
