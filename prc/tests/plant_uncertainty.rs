//! The plant's uncertainty and actuator parameters against analytic results:
//! `freq_scale` α (G(s) → G(s/α)) by the closed-form step responses of a first- and a
//! second-order element (partial fractions, independent of the crate's expm), the DC gain
//! kept on the arm, and the actuator saturation (`u_sat`) before gain and dead time.

use prc::model::{TfModel, TransferFunction};
use prc::plant::{Plant, PlantError, PlantParams};
use prc::realization::ccf16;

fn siso(num: &[f64], den: &[f64]) -> TfModel {
    TfModel {
        name: "test element".into(),
        inputs: vec!["u".into()],
        outputs: vec!["y".into()],
        elements: vec![vec![
            TransferFunction::new(num.to_vec(), den.to_vec()).expect("element"),
        ]],
    }
}

fn siso_params(alpha: f64) -> PlantParams {
    PlantParams {
        y_start: vec![0.0],
        gain: vec![1.0],
        freq_scale: alpha,
        ..PlantParams::arm()
    }
}

/// y(t_k), t_k = k·h, k = 0..=steps, of the plant for a unit step at t = 0.
fn step_response(model: &TfModel, alpha: f64, h: f64, steps: usize, level: f64) -> Vec<f64> {
    let ss = ccf16(model).expect("realization");
    let mut plant = Plant::new(&ss, &siso_params(alpha), &[0.0]).expect("plant");
    let mut y = vec![plant.outputs()[0]];
    for _ in 0..steps {
        plant.step(h, &[level], &[0.0]).expect("step");
        y.push(plant.outputs()[0]);
    }
    y
}

/// Largest |y_sim(t_k) − y(α t_k)| over `steps` steps of 0.05 s of the unit-step response
/// of `model` scaled by α, against the unscaled analytic response `y`.
fn scaled_step_error(model: &TfModel, y: &dyn Fn(f64) -> f64, alpha: f64, steps: usize) -> f64 {
    let h = 0.05;
    step_response(model, alpha, h, steps, 1.0)
        .iter()
        .enumerate()
        .map(|(k, yk)| (yk - y(alpha * k as f64 * h)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn first_order_element_scales_time_by_alpha() {
    // G(s) = 2/(s + 3): y(t) = (2/3)(1 − e^{−3t}); G(s/α) has y_α(t) = y(αt).
    let g = siso(&[2.0], &[1.0, 3.0]);
    let y = |t: f64| 2.0 / 3.0 * (1.0 - (-3.0 * t).exp());
    for alpha in [2.0, 0.8, 1.0, 1.15] {
        let err = scaled_step_error(&g, &y, alpha, 100);
        assert!(err <= 1e-13, "alpha = {alpha}: {err:.2e}");
    }
}

#[test]
fn second_order_element_with_a_zero_scales_time_by_alpha() {
    // G(s) = (s + 2)/(s² + 2s + 5), poles −1 ± 2i. Partial fractions of G(s)/s:
    // y(t) = 2/5 − (2/5) e^{−t} cos 2t + (3/10) e^{−t} sin 2t.
    let g = siso(&[1.0, 2.0], &[1.0, 2.0, 5.0]);
    let y = |t: f64| 0.4 - 0.4 * (-t).exp() * (2.0 * t).cos() + 0.3 * (-t).exp() * (2.0 * t).sin();
    for alpha in [2.0, 0.8, 1.2] {
        let err = scaled_step_error(&g, &y, alpha, 200);
        assert!(err <= 1e-13, "alpha = {alpha}: {err:.2e}");
        // DC gain G(0) = 2/5 is kept: the scaled response settles there too.
        let settled = step_response(&g, alpha, 1.0, 60, 1.0);
        assert!((settled[60] - 0.4).abs() <= 1e-12, "alpha = {alpha}");
    }
}

#[test]
fn arm_with_scaled_frequencies_keeps_its_dc_gain_and_runs_faster() {
    let ss = ccf16(&TfModel::arm()).unwrap();
    let at_zero = |alpha: f64| PlantParams {
        y_start: vec![0.0, 0.0],
        freq_scale: alpha,
        ..PlantParams::arm()
    };
    let v = [0.7, -0.4];
    let run = |alpha: f64, h: f64, steps: usize| {
        let mut p = Plant::new(&ss, &at_zero(alpha), &[0.0; 2]).unwrap();
        let mut y = vec![p.outputs().to_vec()];
        for _ in 0..steps {
            p.step(h, &v, &[0.0; 2]).unwrap();
            y.push(p.outputs().to_vec());
        }
        y
    };
    // G(0)·v from the unscaled model, after a long time, for every α.
    let g0 = ss.dc_gain().unwrap();
    let expected = [
        g0[(0, 0)] * v[0] + g0[(0, 1)] * v[1],
        g0[(1, 0)] * v[0] + g0[(1, 1)] * v[1],
    ];
    for alpha in [0.8, 1.2, 2.0] {
        let y = run(alpha, 1.0, 200);
        for i in 0..2 {
            assert!(
                (y[200][i] - expected[i]).abs() <= 1e-9 * expected[i].abs().max(1.0),
                "alpha = {alpha}: y{} = {} vs {}",
                i + 1,
                y[200][i],
                expected[i]
            );
        }
    }
    // α = 2 at t equals α = 1 at 2t.
    let fast = run(2.0, 0.05, 100);
    let slow = run(1.0, 0.1, 100);
    let peak = slow.iter().flatten().fold(0.0f64, |m, y| m.max(y.abs()));
    for (a, b) in fast.iter().zip(&slow) {
        for i in 0..2 {
            assert!((a[i] - b[i]).abs() <= 1e-10 * peak, "{} vs {}", a[i], b[i]);
        }
    }
    // α = 1 is the unscaled plant bit for bit.
    let mut p1 = Plant::new(&ss, &at_zero(1.0), &[0.0; 2]).unwrap();
    let mut p0 = Plant::new(
        &ss,
        &PlantParams {
            y_start: vec![0.0, 0.0],
            ..PlantParams::arm()
        },
        &[0.0; 2],
    )
    .unwrap();
    for _ in 0..50 {
        p1.step(0.05, &v, &[0.0; 2]).unwrap();
        p0.step(0.05, &v, &[0.0; 2]).unwrap();
        assert_eq!(p1.outputs(), p0.outputs());
    }
}

#[test]
fn saturation_clips_the_command_before_gain_and_dead_time() {
    let ss = ccf16(&TfModel::arm()).unwrap();
    let base = PlantParams {
        y_start: vec![0.0, 0.0],
        gain: vec![0.7, 1.3],
        dead_time: 0.12,
        ..PlantParams::arm()
    };
    let saturated = PlantParams {
        u_sat: vec![1.0, 2.0],
        ..base.clone()
    };
    let unlimited = PlantParams {
        u_sat: vec![1e300, f64::INFINITY],
        ..base.clone()
    };
    let run = |params: &PlantParams, u: &dyn Fn(usize) -> [f64; 2]| {
        let mut p = Plant::new(&ss, params, &[0.0; 2]).unwrap();
        let mut bits = Vec::new();
        for k in 0..120 {
            p.step(0.05, &u(k), &[0.0; 2]).unwrap();
            bits.extend(p.outputs().iter().map(|y| y.to_bits()));
        }
        bits
    };
    // A step of 5 (and −7) saturated at 1 (2) is exactly the step of 1 (−2).
    let big = |k: usize| if k >= 5 { [5.0, -7.0] } else { [0.0, 0.0] };
    let clipped = |k: usize| if k >= 5 { [1.0, -2.0] } else { [0.0, 0.0] };
    assert_eq!(run(&saturated, &big), run(&base, &clipped));
    // Inside the limits nothing changes, and ≥ 1e300 / ∞ means no saturation.
    let small = |k: usize| {
        [
            0.9 * ((k as f64) * 0.3).sin(),
            1.9 * ((k as f64) * 0.2).cos(),
        ]
    };
    assert_eq!(run(&saturated, &small), run(&base, &small));
    assert_eq!(run(&unlimited, &big), run(&base, &big));
    assert_ne!(run(&saturated, &big), run(&base, &big));
}

#[test]
fn new_parameters_are_validated_with_names() {
    let ss = ccf16(&TfModel::arm()).unwrap();
    let msg = |p: PlantParams| Plant::new(&ss, &p, &[0.0; 2]).unwrap_err().to_string();
    for (alpha, text) in [
        (0.0, "freq_scale = 0: must be finite and > 0"),
        (-1.0, "freq_scale = -1: must be finite and > 0"),
        (f64::NAN, "freq_scale = NaN: must be finite and > 0"),
        (f64::INFINITY, "freq_scale = inf: must be finite and > 0"),
    ] {
        let p = PlantParams {
            freq_scale: alpha,
            ..PlantParams::arm()
        };
        assert_eq!(msg(p), text);
    }
    for (sat, text) in [
        (
            [1.0, 0.0],
            "u2_sat = 0: must be > 0 (>= 1e300: no saturation)",
        ),
        (
            [-1.0, 1.0],
            "u1_sat = -1: must be > 0 (>= 1e300: no saturation)",
        ),
        (
            [f64::NAN, 1.0],
            "u1_sat = NaN: must be > 0 (>= 1e300: no saturation)",
        ),
    ] {
        let p = PlantParams {
            u_sat: sat.to_vec(),
            ..PlantParams::arm()
        };
        assert_eq!(msg(p), text);
    }
    let p = PlantParams {
        u_sat: vec![1.0],
        ..PlantParams::arm()
    };
    assert!(matches!(
        Plant::new(&ss, &p, &[0.0; 2]),
        Err(PlantError::Length { name: "u_sat", .. })
    ));
}

#[test]
fn state_carries_scale_and_saturation() {
    let ss = ccf16(&TfModel::arm()).unwrap();
    let params = PlantParams {
        freq_scale: 1.1,
        u_sat: vec![150.0, 150.0],
        dead_time: 0.07,
        ..PlantParams::arm()
    };
    let u = |k: usize| [-40.0 + 200.0 * ((k as f64) * 0.1).sin(), 95.0];
    let mut a = Plant::new(&ss, &params, &[0.0; 2]).unwrap();
    for k in 0..37 {
        a.step(0.05, &u(k), &[0.0; 2]).unwrap();
    }
    let snap = a.state();
    // The snapshot's fields are private; that it carries its freq_scale shows in the
    // refusal below.
    assert_eq!(a.freq_scale(), 1.1);
    assert_eq!(a.u_sat(), [150.0, 150.0]);
    let cont = |p: &mut Plant| {
        (37..120)
            .flat_map(|k| {
                p.step(0.05, &u(k), &[0.0; 2]).unwrap();
                p.outputs().to_vec()
            })
            .collect::<Vec<f64>>()
    };
    let first = cont(&mut a);
    let mut b = Plant::new(&ss, &params, &[0.0; 2]).unwrap();
    b.restore(&snap).unwrap();
    assert_eq!(cont(&mut b), first);
    // A state of a plant with another frequency scale does not fit.
    let mut other = Plant::new(&ss, &PlantParams::arm(), &[0.0; 2]).unwrap();
    let err = other.restore(&snap).unwrap_err().to_string();
    assert!(err.contains("freq_scale"), "{err}");
}
