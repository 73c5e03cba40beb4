use super::*;
use crate::analysis::{Perturbation, sampled_plant};
use crate::discretize::DiscreteModel;
use crate::model::TfModel;
use crate::realization::ccf16;
use crate::trajectory::pick_and_place;

const N: usize = 400;

fn arm() -> (DiscreteModel, DiscretePlant) {
    let ss = ccf16(&TfModel::arm()).unwrap();
    let dm = DiscreteModel::new(&ss, 0.05).unwrap();
    let plant = sampled_plant(&ss, 0.05, &Perturbation::nominal(2)).unwrap();
    (dm, plant)
}

fn reference() -> Vec<Vec<f64>> {
    (0..N as u64)
        .map(|k| pick_and_place(k, 0.05, 20.0).to_vec())
        .collect()
}

/// |X_h| of the DFT of one period `e` at harmonic h.
fn harmonic(e: &[f64], h: usize) -> f64 {
    let n = e.len() as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in e.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * (h * k) as f64 / n;
        re += v * w.cos();
        im -= v * w.sin();
    }
    (re * re + im * im).sqrt() / n
}

const GAINS: PidGains = PidGains {
    kp: 0.3,
    ki: 0.05,
    kd: 0.0,
};

#[test]
fn pid_closed_loop_matrix_reproduces_the_stepped_loop() {
    // The matrix is built from the equations; the run steps the controller code. A kick
    // of the measurement at k = 0 starts both from the same state at k = 1.
    let (dm, plant) = arm();
    let g = PidGains {
        kp: 0.3,
        ki: 0.05,
        kd: 0.2,
    };
    let zero = vec![vec![0.0; 2]; N];
    let mut pid = Pid::new(&dm.am, &dm.bm, &dm.cm, g, &zero, 0).unwrap();
    let delta = [1.0, -0.5];
    let tr = simulate(&plant, &mut pid, &|_| vec![0.0; 2], 200, &mut |k, j| {
        if k == 0 { delta[j] } else { 0.0 }
    })
    .unwrap();
    let pid0 = Pid::new(&dm.am, &dm.bm, &dm.cm, g, &zero, 0).unwrap();
    let acl = pid0.closed_loop(&plant);
    let n = plant.a.nrows();
    let mut s = DVector::zeros(n + 6);
    let e0 = DVector::from_column_slice(&[-delta[0], -delta[1]]);
    let u1 = pid0.k0() * &e0 * (g.kp + g.ki + g.kd);
    s.rows_mut(n, 2).copy_from(&u1);
    s.rows_mut(n + 2, 2).copy_from(&e0);
    s.rows_mut(n + 4, 2).copy_from(&e0);
    let mut worst: f64 = 0.0;
    for k in 1..=200 {
        let y = &plant.c * s.rows(0, n);
        for j in 0..2 {
            worst = worst.max((tr.e[j][k] + y[j]).abs());
        }
        s = &acl * s;
    }
    assert!(worst < 1e-10, "{worst}");
}

#[test]
fn pid_integral_action_removes_a_constant_offset() {
    // Type-1 loop: for a constant reference away from the start, e → 0.
    let (dm, plant) = arm();
    let r0 = vec![vec![0.0; 2]; N];
    let mut pid = Pid::new(&dm.am, &dm.bm, &dm.cm, GAINS, &r0, 0).unwrap();
    let rho = crate::closed_loop::spectral_radius(&pid.closed_loop(&plant)).unwrap();
    assert!(rho < 1.0, "{rho}");
    let tr = simulate(
        &plant,
        &mut pid,
        &|k| {
            if k == 0 {
                vec![0.0; 2]
            } else {
                vec![1.0, -2.0]
            }
        },
        4000,
        &mut |_, _| 0.0,
    )
    .unwrap();
    for j in 0..2 {
        assert!(tr.e[j][4000].abs() < 1e-6, "{}", tr.e[j][4000]);
    }
}

#[test]
fn inverse_feedforward_tracks_the_periodic_reference_exactly_on_the_model() {
    // All harmonics up to Nyquist and no feedback: the periodic steady state of y is r.
    let (dm, plant) = arm();
    let r = reference();
    let none = PidGains {
        kp: 0.0,
        ki: 0.0,
        kd: 0.0,
    };
    let mut ff = Pid::new(&dm.am, &dm.bm, &dm.cm, none, &r, N / 2).unwrap();
    let tr = simulate(
        &plant,
        &mut ff,
        &|k| pick_and_place(k, 0.05, 20.0).to_vec(),
        10 * N,
        &mut |_, _| 0.0,
    )
    .unwrap();
    for j in 0..2 {
        let last = &tr.e[j][9 * N + 1..];
        let rms = (last.iter().map(|x| x * x).sum::<f64>() / N as f64).sqrt();
        assert!(rms < 1e-8, "joint {j}: {rms}");
    }
}

/// The tuning of the study's plug-in RC (module docs of `rc.rs`).
const RC: RcParams = RcParams {
    kr: 0.5,
    pass: 12,
    stop: 24,
};

fn rc_on(dm: &DiscreteModel, params: RcParams) -> PlugInRc {
    let pid = Pid::new(&dm.am, &dm.bm, &dm.cm, GAINS, &reference(), 0).unwrap();
    PlugInRc::new(pid, params, N, &dm.am, &dm.bm, &dm.cm).unwrap()
}

/// DFT of one period of each channel at harmonic h (complex, 1/N normalized).
fn dft(e: &[Vec<f64>], from: usize, h: usize) -> Vec<C64> {
    e.iter()
        .map(|ch| {
            let mut acc = C64::new(0.0, 0.0);
            for k in 0..N {
                let w = -2.0 * std::f64::consts::PI * (h * k) as f64 / N as f64;
                acc += C64::from_polar(ch[from + k] / N as f64, w);
            }
            acc
        })
        .collect()
}

#[test]
fn repetitive_controller_cancels_the_error_at_the_harmonics() {
    // On the model the period map is Q_h (1 − kr) = 0.5 per period at the passed
    // harmonics: after 40 periods the error there is 0.5^40 ≈ 1e-12 of the PID's.
    let (dm, plant) = arm();
    let refn = |k: u64| pick_and_place(k, 0.05, 20.0).to_vec();
    let mut pid = Pid::new(&dm.am, &dm.bm, &dm.cm, GAINS, &reference(), 0).unwrap();
    let base = simulate(&plant, &mut pid, &refn, 3 * N, &mut |_, _| 0.0).unwrap();
    let mut rc = rc_on(&dm, RC);
    let periods = 40;
    let tr = simulate(&plant, &mut rc, &refn, periods * N, &mut |_, _| 0.0).unwrap();
    for j in 0..2 {
        let b = &base.e[j][2 * N + 1..];
        let l = &tr.e[j][(periods - 1) * N + 1..];
        for h in 1..=RC.pass {
            let (hb, hl) = (harmonic(b, h), harmonic(l, h));
            assert!(
                hl < 1e-6 * hb.max(1e-6),
                "joint {j}, harmonic {h}: {hl} vs {hb}"
            );
        }
        // Above the stop band nothing is learned: the PID's error stays.
        for h in RC.stop + 1..RC.stop + 4 {
            let (hb, hl) = (harmonic(b, h), harmonic(l, h));
            assert!(
                (hl - hb).abs() < 0.05 * hb,
                "joint {j}, harmonic {h}: {hl} vs {hb}"
            );
        }
    }
}

#[test]
fn filters_have_the_designed_values_at_the_harmonics() {
    // Frequency sampling: the FIR responses at ω_h equal Q_h and Q_h·kr·Ps_model⁻¹, where
    // Ps_model is evaluated here from the closed-loop matrix of the PID loop (an
    // independent route: v enters where u does, e = −y).
    let (dm, plant) = arm();
    let rc = rc_on(&dm, RC);
    let acl = rc.pid().closed_loop(&plant);
    let n = plant.a.nrows();
    let mut bv = DMatrix::zeros(n + 6, 2);
    bv.view_mut((0, 0), (n, 2)).copy_from(&plant.b);
    let mut cy = DMatrix::zeros(2, n + 6);
    cy.view_mut((0, 0), (2, n)).copy_from(&plant.c);
    let res = crate::analysis::Resolvent::new(&acl, &bv, &cy);
    for h in [1usize, 5, 12, 18] {
        let w = 2.0 * std::f64::consts::PI * h as f64 / N as f64;
        let (q, hm) = rc.filters(w);
        let qd = if h <= RC.pass {
            1.0
        } else {
            0.5 * (1.0 + (std::f64::consts::PI * (h - RC.pass) as f64 / 12.0).cos())
        };
        assert!((q - qd).abs() < 1e-9, "h {h}: {q} vs {qd}");
        let ps = res.eval(w).unwrap();
        let want = DMatrix::identity(2, 2) * C64::new(qd * RC.kr, 0.0);
        let got = &hm * &ps;
        assert!((got - want).norm() < 1e-7, "h {h}");
    }
}

#[test]
fn period_map_predicts_the_simulated_decay() {
    // Plant gain 0.6 and freq_scale 1.1: the error's deviation from its limit at harmonic
    // h, period by period, follows Δ_{j+1} ≈ M(ω_h) Δ_j with M from the frequency
    // responses of the true plant; the simulation knows nothing of M. A slow learning
    // gain keeps the change within one period small (the DFT of a period sees a decaying,
    // not a periodic signal: the relation holds to first order in ln|λ|, 2–4 % here).
    // Harmonics 1–3 carry most of the reference; the weaker ones see the leakage of
    // these at first order.
    let (dm, _) = arm();
    let ss = ccf16(&TfModel::arm()).unwrap().frequency_scaled(1.1);
    let plant = sampled_plant(&ss, 0.05, &Perturbation::uniform(2, 0.6, 0.0)).unwrap();
    let mut rc = rc_on(&dm, RcParams { kr: 0.2, ..RC });
    let refn = |k: u64| pick_and_place(k, 0.05, 20.0).to_vec();
    let periods = 200;
    let tr = simulate(&plant, &mut rc, &refn, periods * N, &mut |_, _| 0.0).unwrap();
    let g = DMatrix::from_diagonal(&DVector::from_column_slice(&plant.gain));
    let res = crate::analysis::Resolvent::new(&plant.a, &(&plant.b * g), &plant.c);
    for h in [1usize, 2, 3] {
        let w = 2.0 * std::f64::consts::PI * h as f64 / N as f64;
        let ps =
            process_sensitivity(&res.eval(w).unwrap(), &rc.pid().controller_response(w)).unwrap();
        let map = rc.period_map(w, &ps);
        let lim = dft(&tr.e, (periods - 1) * N + 1, h);
        let delta = |p: usize| -> DVector<C64> {
            let d = dft(&tr.e, p * N + 1, h);
            DVector::from_iterator(2, d.iter().zip(&lim).map(|(a, b)| a - b))
        };
        for p in [5usize, 10, 20] {
            let (d0, d1) = (delta(p), delta(p + 1));
            let pred = &map * &d0;
            let rel = (&pred - &d1).norm() / d1.norm();
            assert!(
                rel < 0.05,
                "h {h}, period {p}: predicted {pred} vs {d1} ({rel})"
            );
        }
    }
}

#[test]
fn the_index_separates_converging_from_diverging_loops() {
    // Without the low pass (Q = 1 up to Nyquist but for the last harmonic) the model's
    // errors near Nyquist make σ_max(M) > 1 at freq_scale 0.8, and the simulated error
    // grows; with the study's Q the index is < 1 and the error stays bounded.
    let (dm, _) = arm();
    let ss = ccf16(&TfModel::arm()).unwrap().frequency_scaled(0.8);
    let plant = sampled_plant(&ss, 0.05, &Perturbation::nominal(2)).unwrap();
    let omegas: Vec<f64> = (0..=800)
        .map(|i| std::f64::consts::PI * i as f64 / 800.0)
        .collect();
    let refn = |k: u64| pick_and_place(k, 0.05, 20.0).to_vec();
    let wide = RcParams {
        kr: 0.5,
        pass: N / 2 - 2,
        stop: N / 2,
    };
    for (params, stable) in [(RC, true), (wide, false)] {
        let mut rc = rc_on(&dm, params);
        let idx = rc.index(&plant, &omegas).unwrap();
        assert_eq!(idx < 1.0, stable, "{params:?}: index {idx}");
        let tr = simulate(&plant, &mut rc, &refn, 60 * N, &mut |_, _| 0.0).unwrap();
        let r = |p: usize| {
            let e = &tr.e[0][(p - 1) * N + 1..p * N + 1];
            (e.iter().map(|x| x * x).sum::<f64>() / N as f64).sqrt()
        };
        let grows = !(r(60).is_finite()) || r(60) > 2.0 * r(30);
        assert_eq!(!grows, stable, "{params:?}: RMS {} → {}", r(30), r(60));
    }
}
