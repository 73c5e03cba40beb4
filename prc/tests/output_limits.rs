//! Output limits in the loop (sec. 3.1): the arm's own design model as the plant, the
//! pick-and-place reference, one output limit that the reference crosses. The physical
//! expectation is the independent source: after the transient the limited output stays
//! on its side of the limit (to a small estimation tolerance) and follows
//! clamp(r, ymin, ymax), i.e. it rides the limit while the reference is beyond it and
//! tracks elsewhere, and the other joint keeps tracking. With output rows over the whole
//! prediction horizon the QP drove the limited joint ≈ 80° away instead.

// Channel loops index several arrays at once; iterators would hide the math.
#![allow(clippy::needless_range_loop)]

mod common;

use prc::closed_loop::{DiscretePlant, simulate};
use prc::constraints::{Limits, QpStatus};
use prc::controller::{Controller, ControllerConfig, Reference};
use prc::model::TfModel;

/// Samples per period (20 s at Ts = 0.05 s).
const N: usize = 400;
/// Periods simulated; the last one is checked.
const PERIODS: usize = 4;

/// One output limit: channel, upper (true) or lower, value [deg].
#[derive(Debug, Clone, Copy)]
struct OutputLimit {
    ch: usize,
    upper: bool,
    value: f64,
}

/// Worst values over the last period.
#[derive(Debug)]
struct Outcome {
    /// Largest excursion beyond the limit [deg] (≤ 0 if never beyond).
    beyond: f64,
    /// Largest |y − clamp(r)| on the limited channel [deg].
    deviation: f64,
    /// Largest |y − r| on the other channel [deg].
    other_error: f64,
    /// Samples of the last period at which the QP was solved.
    solved: usize,
    /// Samples of the whole run with the fallback move.
    fallbacks: usize,
    /// Samples of the last period with a relaxed output limit.
    softened: usize,
}

/// The loop with the plant's input gains `gain` (1 = the design model) for `periods`
/// periods; the last one is evaluated.
fn run(base: ControllerConfig, lim: OutputLimit, gain: [f64; 2], periods: usize) -> Outcome {
    let tp = common::arm(0.05);
    let mut plant = DiscretePlant::new(tp.am.clone(), tp.bm.clone(), tp.cm.clone());
    plant.gain = gain.to_vec();
    let mut limits = Limits {
        y_min: vec![f64::NEG_INFINITY; 2],
        y_max: vec![f64::INFINITY; 2],
        ..Limits::none()
    };
    if lim.upper {
        limits.y_max[lim.ch] = lim.value;
    } else {
        limits.y_min[lim.ch] = lim.value;
    }
    let cfg = ControllerConfig { limits, ..base };
    let reference = |k: u64, r: &mut [f64]| r.copy_from_slice(&common::pick_and_place(k));
    let mut c = Controller::design_for(&TfModel::arm(), &cfg, Reference::Known(&reference))
        .expect("design");
    let x0 = plant
        .at_rest_state(&common::pick_and_place(0))
        .expect("at-rest state");
    let sim = simulate(&mut c, &plant, &x0, &reference, None, periods * N).expect("loop");
    let all_fallbacks = sim
        .qp_status
        .iter()
        .filter(|&&s| s == QpStatus::Fallback)
        .count();
    let (ch, other) = (lim.ch, 1 - lim.ch);
    let mut out = Outcome {
        beyond: f64::NEG_INFINITY,
        deviation: 0.0,
        other_error: 0.0,
        solved: 0,
        fallbacks: all_fallbacks,
        softened: 0,
    };
    for k in (periods - 1) * N..periods * N {
        let (y, r) = (&sim.y[k], &sim.r[k]);
        let (target, beyond) = if lim.upper {
            (r[ch].min(lim.value), y[ch] - lim.value)
        } else {
            (r[ch].max(lim.value), lim.value - y[ch])
        };
        out.beyond = out.beyond.max(beyond);
        out.deviation = out.deviation.max((y[ch] - target).abs());
        out.other_error = out.other_error.max((y[other] - r[other]).abs());
        match sim.qp_status[k] {
            QpStatus::Solved => out.solved += 1,
            QpStatus::Fallback => out.fallbacks += 1,
            QpStatus::Softened => out.softened += 1,
            QpStatus::Unconstrained => {}
        }
    }
    out
}

/// Extremes of the reference over one period, per channel: (min, max).
fn reference_range() -> [(f64, f64); 2] {
    let mut out = [(f64::INFINITY, f64::NEG_INFINITY); 2];
    for k in 0..N as u64 {
        let r = common::pick_and_place(k);
        for ch in 0..2 {
            out[ch] = (out[ch].0.min(r[ch]), out[ch].1.max(r[ch]));
        }
    }
    out
}

/// Limits 5° inside the reference's extremes (issue 11: y2 ≥ min r2 + 5 = −39.6).
fn limits_inside_the_reference() -> Vec<OutputLimit> {
    let range = reference_range();
    let mut out = Vec::new();
    for ch in 0..2 {
        out.push(OutputLimit {
            ch,
            upper: false,
            value: range[ch].0 + 5.0,
        });
        out.push(OutputLimit {
            ch,
            upper: true,
            value: range[ch].1 - 5.0,
        });
    }
    out
}

/// `beyond`: the limit is only met on the predicted outputs, the loop sees the observer's
/// estimate, hence a small tolerance. `deviation`: at the entry into the limit the
/// reference moves at up to ≈ 1.2°/sample and the output must brake onto the limit.
fn check(mode: &str, base: ControllerConfig, beyond: f64, deviation: f64, other: f64) {
    for lim in limits_inside_the_reference() {
        let o = run(base.clone(), lim, [1.0; 2], PERIODS);
        eprintln!("{mode} {lim:?}: {o:?}");
        assert!(o.solved > 0, "{mode} {lim:?}: the limit never bound");
        assert_eq!(o.fallbacks, 0, "{mode} {lim:?}: {o:?}");
        assert_eq!(o.softened, 0, "{mode} {lim:?}: {o:?}");
        assert!(o.beyond <= beyond, "{mode} {lim:?}: {o:?}");
        assert!(o.deviation <= deviation, "{mode} {lim:?}: {o:?}");
        assert!(o.other_error <= other, "{mode} {lim:?}: {o:?}");
    }
}

#[test]
fn table1_output_rides_the_limit_and_tracks_elsewhere() {
    check("Table 1", ControllerConfig::default(), 1.0, 3.0, 4.0);
}

#[test]
fn recommended_output_rides_the_limit_and_tracks_elsewhere() {
    check(
        "recommended",
        ControllerConfig::recommended(),
        0.2,
        1.5,
        2.0,
    );
}

/// The Laguerre parameterization (sec. 3) decays instead of stopping after Nc moves;
/// the window is the same, and so is the expectation.
#[test]
fn laguerre_output_rides_the_limit_and_tracks_elsewhere() {
    let base = ControllerConfig {
        basis: prc::mpc::InputBasis::Laguerre { a: 0.5, terms: 4 },
        ..ControllerConfig::default()
    };
    check("Laguerre", base, 1.0, 3.0, 4.0);
}

/// The constraint window starts after the design delay: the outputs at k+1..k+d cannot be
/// moved by any planned move, the window is d+1..d+Nc (capped at Np).
#[test]
fn output_window_follows_the_design_delay() {
    let tp = common::arm(0.05);
    let limits = Limits {
        y_min: vec![-50.0, -50.0],
        ..Limits::none()
    };
    for (d, nc, np) in [(0, 6, 20), (3, 6, 20), (2, 5, 6), (0, 20, 20)] {
        let cfg = ControllerConfig {
            design_delay: d,
            nc,
            np,
            limits: limits.clone(),
            ..ControllerConfig::default()
        };
        let c = Controller::design(cfg, &tp.am, &tp.bm, &tp.cm, &[0.0; 2]).expect("design");
        let window = c.constraints().expect("limits").output_window();
        assert_eq!(window, (d + 1, (d + nc).min(np)), "d {d} nc {nc} np {np}");
    }
}

/// The recommended mode is made for plant mismatch: with joint 2's input gain 0.3 or 3
/// (docs/REPORT.md's bounds) the limit still holds after 60 periods (systems/robust.toml),
/// and no step falls back (with hard output rows, the cosim runs of the recommended
/// mode with these gains had up to 2 fallback steps in 24000, with the soft rows and a slack
/// weight of 1e4 or more Clarabel hit its iteration limit on a few steps).
#[test]
fn recommended_keeps_the_limit_under_input_gain_mismatch() {
    let lim = OutputLimit {
        ch: 1,
        upper: true,
        value: reference_range()[1].1 - 5.0,
    };
    for g in [0.3, 3.0] {
        let o = run(ControllerConfig::recommended(), lim, [1.0, g], 60);
        eprintln!("gain2 {g}: {o:?}");
        assert_eq!(o.fallbacks, 0, "gain2 {g}: {o:?}");
        assert_eq!(o.softened, 0, "gain2 {g}: {o:?}");
        assert!(o.solved > 0 && o.beyond <= 0.2, "gain2 {g}: {o:?}");
        assert!(
            o.deviation <= 1.5 && o.other_error <= 2.0,
            "gain2 {g}: {o:?}"
        );
    }
}
