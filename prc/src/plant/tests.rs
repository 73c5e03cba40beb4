//! Unit tests of the plant simulator (exact ZOH, dead time, gains, noise, state).

use super::*;
use crate::model::TfModel;
use crate::realization::ccf16;
use crate::trajectory::pick_and_place;

fn arm() -> BlockStateSpace {
    ccf16(&TfModel::arm()).unwrap()
}

fn params(gain: [f64; 2], dead_time: f64) -> PlantParams {
    PlantParams {
        gain: gain.to_vec(),
        dead_time,
        ..PlantParams::arm()
    }
}

/// Drive u that, with gain 1, holds the default plant at rest.
fn u_rest() -> Vec<f64> {
    rest_drive(&arm(), &PlantParams::arm().y_start).unwrap()
}

/// Outputs at t = 0, h, 2h, ... with input u(t) given per step start.
fn run(
    plant: &mut Plant,
    h: f64,
    steps: usize,
    u: impl Fn(usize) -> Vec<f64>,
    d: impl Fn(usize) -> Vec<f64>,
) -> Vec<Vec<f64>> {
    let mut ys = vec![plant.outputs().to_vec()];
    for k in 0..steps {
        plant.step(h, &u(k), &d(k)).unwrap();
        ys.push(plant.outputs().to_vec());
    }
    ys
}

/// Outputs of a plant with dead time `tau` stepped 200 times by 0.05 s with `u_coarse`,
/// and their largest difference from those of a plant with dead time `tau_fine` stepped
/// 1000 times by 0.01 s with `u_fine`, at the common times.
fn coarse_vs_fine(
    tau: f64,
    tau_fine: f64,
    u_coarse: impl Fn(usize) -> Vec<f64>,
    u_fine: impl Fn(usize) -> Vec<f64>,
) -> (Vec<Vec<f64>>, f64) {
    let ss = arm();
    let mut coarse = Plant::new(&ss, &params([1.0, 1.0], tau), &[0.0, 0.0]).unwrap();
    let mut fine = Plant::new(&ss, &params([1.0, 1.0], tau_fine), &[0.0, 0.0]).unwrap();
    let yc = run(&mut coarse, 0.05, 200, u_coarse, |_| vec![0.0; 2]);
    let yf = run(&mut fine, 0.01, 1000, u_fine, |_| vec![0.0; 2]);
    let err = (0..=200).fold(0.0f64, |m, k| m.max(max_diff(&yc[k], &yf[5 * k])));
    (yc, err)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn defaults_are_the_pick_posture() {
    let r0 = pick_and_place(0, 0.05, 20.0);
    let p = PlantParams::arm();
    assert!((p.y_start[0] - r0[0]).abs() <= 1e-12 && (p.y_start[1] - r0[1]).abs() <= 1e-12);
}

#[test]
fn rest_holds_for_gain_mismatch_and_disturbance() {
    let ss = arm();
    let v_star = u_rest();
    let gain = [0.7, 1.3];
    let d0 = [0.2, -0.15];
    for tau in [0.0, 0.12] {
        let mut plant = Plant::new(&ss, &params(gain, tau), &d0).unwrap();
        let y0 = PlantParams::arm().y_start;
        assert!(
            max_diff(plant.outputs(), &y0) <= 1e-13,
            "{:?}",
            plant.outputs()
        );
        // The input that keeps gain·u + d = v*.
        let u: Vec<f64> = (0..2).map(|j| (v_star[j] - d0[j]) / gain[j]).collect();
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            plant.step(0.05, &u, &d0).unwrap();
            worst = worst.max(max_diff(plant.outputs(), &y0));
        }
        eprintln!("tau = {tau}: max |y − y_start| over 100 s = {worst:.3e}");
        assert!(worst <= 1e-12, "{worst}");
    }
}

#[test]
fn step_size_independence() {
    let v = u_rest();
    // Piecewise constant, switching on the 0.05 grid (every 10th 0.05 sample).
    let u_at = |t: f64| -> Vec<f64> {
        let k = (t / 0.05 + 1e-9).floor() as i64;
        let level = ((k / 10) % 5) as f64 - 2.0;
        vec![v[0] + 3.0 * level, v[1] - 2.0 * level]
    };
    for tau in [0.0, 0.12] {
        let (_, err) = coarse_vs_fine(
            tau,
            tau,
            |k| u_at(k as f64 * 0.05),
            |k| u_at(k as f64 * 0.01),
        );
        eprintln!("tau = {tau}: h 0.05 vs 0.01 max diff {err:.3e}");
        assert!(err <= 1e-9, "{err}");
    }
}

#[test]
fn dead_time_shifts_the_response() {
    let v = u_rest();
    let stepped = vec![v[0] + 0.5, v[1] - 0.3];
    let k_step = 20; // the input steps at t = 1.0 s, a grid point of h = 0.05
    for (tau, shift) in [(0.12, 12usize), (0.03, 3), (0.1, 10), (0.0, 0)] {
        let u1 = |k: usize, at: usize| if k < at { v.clone() } else { stepped.clone() };
        // Reference: undelayed, on a 0.01 grid, stepping at 1.0 + τ.
        let (yd, err) = coarse_vs_fine(tau, 0.0, |k| u1(k, k_step), |k| u1(k, 100 + shift));
        eprintln!("tau = {tau}: delayed vs shifted max diff {err:.3e}");
        assert!(err <= 1e-9, "tau = {tau}: {err}");
        // The response did move (the test is not vacuous).
        assert!(max_diff(&yd[200], &yd[0]) > 0.1);
    }
}

#[test]
fn dead_time_on_the_grid_uses_one_segment_per_step() {
    let ss = arm();
    let v = u_rest();
    for (tau, h, keys) in [
        (0.1, 0.05, 1usize),
        (0.15, 0.05, 1),
        (0.0, 0.05, 1),
        (0.12, 0.05, 3),
    ] {
        let mut plant = Plant::new(&ss, &params([1.0, 1.0], tau), &[0.0, 0.0]).unwrap();
        for k in 0..100 {
            let u = vec![v[0] + (k % 7) as f64, v[1]];
            plant.step(h, &u, &[0.0, 0.0]).unwrap();
        }
        let used = plant.cache.keys.iter().filter(|k| !k.is_nan()).count();
        assert_eq!(used, keys, "tau = {tau}: keys {:?}", plant.cache.keys);
        // The delay line stays short: ⌈τ/h⌉ + 1 entries at most after pruning.
        assert!(plant.history.len() <= (tau / h).ceil() as usize + 1);
    }
}

#[test]
fn variable_steps_match_a_fixed_grid() {
    let ss = arm();
    let v = u_rest();
    let tau = 0.12;
    // Same input (switching every 0.05 s) stepped as 0.02 + 0.03 vs 0.05.
    let u_k = |k: usize| vec![v[0] + ((k / 3) % 4) as f64, v[1] - ((k / 5) % 3) as f64];
    let mut a = Plant::new(&ss, &params([1.0, 1.0], tau), &[0.0, 0.0]).unwrap();
    let mut b = Plant::new(&ss, &params([1.0, 1.0], tau), &[0.0, 0.0]).unwrap();
    let mut err = 0.0f64;
    for k in 0..200 {
        a.step(0.05, &u_k(k), &[0.0, 0.0]).unwrap();
        b.step(0.02, &u_k(k), &[0.0, 0.0]).unwrap();
        b.step(0.03, &u_k(k), &[0.0, 0.0]).unwrap();
        err = err.max(max_diff(a.outputs(), b.outputs()));
    }
    eprintln!("0.05 vs 0.02+0.03 with tau = {tau}: {err:.3e}");
    assert!(err <= 1e-9, "{err}");
}

#[test]
fn gain_scales_the_response() {
    let ss = arm();
    let zero = PlantParams {
        y_start: vec![0.0, 0.0],
        ..params([1.0, 1.0], 0.07)
    };
    let g2 = PlantParams {
        gain: vec![2.5, -0.5],
        ..zero.clone()
    };
    // Only one input at a time, so each output scales by that input's gain.
    for (j, g) in [(0usize, 2.5), (1, -0.5)] {
        let mut p1 = Plant::new(&ss, &zero, &[0.0, 0.0]).unwrap();
        let mut p2 = Plant::new(&ss, &g2, &[0.0, 0.0]).unwrap();
        let u = |k: usize| {
            let mut u = vec![0.0; 2];
            u[j] = if k >= 10 { 1.0 + (k % 3) as f64 } else { 0.0 };
            u
        };
        let y1 = run(&mut p1, 0.05, 100, u, |_| vec![0.0; 2]);
        let y2 = run(&mut p2, 0.05, 100, u, |_| vec![0.0; 2]);
        let peak = y1.iter().flatten().fold(0.0f64, |m, y| m.max(y.abs()));
        for (a, b) in y1.iter().zip(&y2) {
            for i in 0..2 {
                assert!(
                    (b[i] - g * a[i]).abs() <= 1e-12 * peak,
                    "{} vs {}",
                    b[i],
                    g * a[i]
                );
            }
        }
    }
}

#[test]
fn disturbance_adds_like_an_undelayed_input() {
    let ss = arm();
    let v = u_rest();
    let bump = |k: usize| {
        if (10..60).contains(&k) {
            vec![0.4, -0.2]
        } else {
            vec![0.0; 2]
        }
    };
    for tau in [0.0, 0.12] {
        let mut by_d = Plant::new(&ss, &params([0.8, 1.0], tau), &[0.0, 0.0]).unwrap();
        let mut by_u = Plant::new(&ss, &params([1.0, 1.0], 0.0), &[0.0, 0.0]).unwrap();
        let u_rest_gain = vec![v[0] / 0.8, v[1]];
        let yd = run(&mut by_d, 0.05, 120, |_| u_rest_gain.clone(), bump);
        let yu = run(
            &mut by_u,
            0.05,
            120,
            |k| {
                let b = bump(k);
                vec![v[0] + b[0], v[1] + b[1]]
            },
            |_| vec![0.0; 2],
        );
        let err = yd
            .iter()
            .zip(&yu)
            .fold(0.0f64, |m, (a, b)| m.max(max_diff(a, b)));
        assert!(err <= 1e-9, "tau = {tau}: {err}");
    }
    // d0 ≠ 0 at the start is part of the rest: v* − d0 is in the delay line.
    let mut p = Plant::new(&ss, &params([1.0, 1.0], 0.2), &[1.0, 2.0]).unwrap();
    let u = vec![v[0] - 1.0, v[1] - 2.0];
    for _ in 0..50 {
        p.step(0.05, &u, &[1.0, 2.0]).unwrap();
    }
    assert!(max_diff(p.outputs(), &PlantParams::arm().y_start) <= 1e-11);
}

#[test]
fn noise_statistics_and_determinism() {
    let ss = arm();
    let v = u_rest();
    let sigma = 0.5;
    let noisy = PlantParams {
        noise_std: sigma,
        noise_seed: 42,
        ..PlantParams::arm()
    };
    let mut a = Plant::new(&ss, &noisy, &[0.0, 0.0]).unwrap();
    let mut b = Plant::new(&ss, &noisy, &[0.0, 0.0]).unwrap();
    let mut clean = Plant::new(&ss, &PlantParams::arm(), &[0.0, 0.0]).unwrap();
    let other_seed = PlantParams {
        noise_seed: 43,
        ..noisy.clone()
    };
    let mut c = Plant::new(&ss, &other_seed, &[0.0, 0.0]).unwrap();
    let u = |k: usize| vec![v[0] + ((k / 40) % 3) as f64, v[1]];
    let mut e = Vec::new();
    let mut same_as_other = 0;
    for k in 0..5000 {
        for i in 0..2 {
            e.push(a.outputs()[i] - clean.outputs()[i]);
        }
        assert_eq!(a.outputs(), b.outputs());
        same_as_other += usize::from(a.outputs() == c.outputs());
        for p in [&mut a, &mut b, &mut clean, &mut c] {
            p.step(0.05, &u(k), &[0.0, 0.0]).unwrap();
        }
    }
    assert_eq!(same_as_other, 0);
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let lag1 = e
        .windows(2)
        .map(|w| (w[0] - mean) * (w[1] - mean))
        .sum::<f64>()
        / (n * var);
    eprintln!(
        "noise: n = {n}, mean {mean:.4e}, std {:.5}, lag-1 corr {lag1:.4e}",
        var.sqrt()
    );
    // 4-sigma CLT bounds: mean ~ σ/√n, sample std ~ σ/√(2n), correlation ~ 1/√n.
    assert!(mean.abs() <= 4.0 * sigma / n.sqrt());
    assert!((var.sqrt() - sigma).abs() <= 4.0 * sigma / (2.0 * n).sqrt());
    assert!(lag1.abs() <= 4.0 / n.sqrt());
}

#[test]
fn zero_noise_is_exactly_c_x() {
    let ss = arm();
    let mut p = Plant::new(&ss, &PlantParams::arm(), &[0.0, 0.0]).unwrap();
    let v = u_rest();
    p.step(0.05, &[v[0] + 1.0, v[1]], &[0.0, 0.0]).unwrap();
    let mut y = [0.0; 2];
    for (info, c) in p.blocks.iter().zip(&p.c) {
        y[info.output] += c.dot(&p.x.rows(info.offset, info.n));
    }
    assert_eq!(p.outputs(), y);
}

#[test]
fn state_restore_continues_bit_identically() {
    let ss = arm();
    let v = u_rest();
    let prm = PlantParams {
        noise_std: 0.1,
        noise_seed: 7,
        ..params([1.1, 0.9], 0.12)
    };
    let u = |k: usize| vec![v[0] + ((k / 7) % 5) as f64, v[1] - ((k / 3) % 2) as f64];
    let d = |k: usize| vec![0.01 * (k % 4) as f64, 0.0];
    let h = |k: usize| if k.is_multiple_of(5) { 0.03 } else { 0.05 };
    let mut a = Plant::new(&ss, &prm, &[0.0, 0.0]).unwrap();
    for k in 0..53 {
        a.step(h(k), &u(k), &d(k)).unwrap();
    }
    let snap = a.state();
    let cont = |p: &mut Plant| -> Vec<u64> {
        let mut bits = Vec::new();
        for k in 53..200 {
            p.step(h(k), &u(k), &d(k)).unwrap();
            bits.extend(p.outputs().iter().map(|y| y.to_bits()));
            bits.extend(p.x.iter().map(|x| x.to_bits()));
        }
        bits
    };
    let first = cont(&mut a);
    a.restore(&snap).unwrap();
    assert_eq!(cont(&mut a), first);
    let mut fresh = Plant::new(&ss, &PlantParams::arm(), &[0.0, 0.0]).unwrap();
    fresh.restore(&snap).unwrap();
    assert_eq!(fresh.outputs(), snap.y.as_slice());
    assert_eq!(cont(&mut fresh), first);
    // A snapshot from another model is refused and leaves the plant unchanged.
    let mut bad = snap.clone();
    bad.x.pop();
    let before = fresh.state();
    assert!(matches!(fresh.restore(&bad), Err(PlantError::State(_))));
    assert_eq!(fresh.state(), before);
}

#[test]
fn parameters_are_validated_with_names() {
    let ss = arm();
    let msg = |p: PlantParams, d0: &[f64]| Plant::new(&ss, &p, d0).unwrap_err().to_string();
    assert_eq!(
        msg(params([1.0, f64::NAN], 0.0), &[0.0, 0.0]),
        "gain2 = NaN: must be finite"
    );
    assert_eq!(
        msg(params([1.0, 1.0], -0.1), &[0.0, 0.0]),
        "dead_time = -0.1: must be finite and >= 0 [s]"
    );
    let noisy = PlantParams {
        noise_std: -1.0,
        ..PlantParams::arm()
    };
    assert_eq!(
        msg(noisy, &[0.0, 0.0]),
        "noise_std = -1: must be finite and >= 0"
    );
    let ys = PlantParams {
        y_start: vec![f64::INFINITY, 0.0],
        ..PlantParams::arm()
    };
    assert_eq!(msg(ys, &[0.0, 0.0]), "y1_start = inf: must be finite");
    assert_eq!(
        msg(PlantParams::arm(), &[0.0]),
        "d has 1 entries, the model has 2"
    );
    let mut p = Plant::new(&ss, &PlantParams::arm(), &[0.0, 0.0]).unwrap();
    let before = p.state();
    assert_eq!(
        p.step(0.0, &[0.0, 0.0], &[0.0, 0.0])
            .unwrap_err()
            .to_string(),
        "h = 0: must be finite and > 0 [s]"
    );
    assert_eq!(
        p.step(0.05, &[f64::NAN, 0.0], &[0.0, 0.0])
            .unwrap_err()
            .to_string(),
        "u1 = NaN: must be finite"
    );
    assert_eq!(p.state(), before);
}

#[test]
fn generator_matches_reference_xoshiro() {
    // Reference values of xoshiro256++ for the state [1, 2, 3, 4].
    let mut r = NormalRng {
        s: [1, 2, 3, 4],
        spare: None,
    };
    let got: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
    assert_eq!(got, [41943041, 58720359, 3588806011781223]);
}

/// The step without dead time takes a shortcut past the delay-line bookkeeping; a dead
/// time of 1e-300 s (below every step's time tolerance, so the input is in force at once
/// and the old entry retires, with the same numbers) takes the general path. With gains,
/// saturation, a disturbance, varying step lengths (new and cached ZOH lengths, a short
/// step) and noise, both give bit-identical outputs, states and delay-line values.
#[test]
fn no_dead_time_shortcut_equals_the_general_path() {
    let ss = arm();
    let with = |tau: f64| PlantParams {
        gain: vec![1.1, 0.9],
        dead_time: tau,
        noise_std: 0.01,
        u_sat: vec![30.0, f64::INFINITY],
        ..PlantParams::arm()
    };
    let mut a = Plant::new(&ss, &with(0.0), &[0.2, -0.1]).unwrap();
    let mut b = Plant::new(&ss, &with(1e-300), &[0.2, -0.1]).unwrap();
    let mut rnd = crate::test_rng::uniform(0x5eed_0fde_1a2b);
    let steps = [0.05, 0.05, 0.02, 0.05, 0.013, 0.05, 0.05, 0.1, 0.02];
    for k in 0..600 {
        let h = steps[k % steps.len()];
        let u = [80.0 * rnd() - 40.0, 80.0 * rnd() - 40.0];
        let d = [rnd() - 0.5, 0.0];
        a.step(h, &u, &d).unwrap();
        b.step(h, &u, &d).unwrap();
        let (sa, sb) = (a.state(), b.state());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a.outputs()), bits(b.outputs()), "step {k}");
        assert_eq!(bits(&sa.x), bits(&sb.x), "step {k}");
        assert_eq!(sa.history.len(), 1);
        assert_eq!(bits(&sa.history[0].value), bits(&sb.history[0].value));
        assert_eq!(
            (sa.history[0].count, sa.history[0].count_h.to_bits()),
            (sb.history[0].count, sb.history[0].count_h.to_bits())
        );
    }
}
