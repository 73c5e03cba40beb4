//! Per-sample cost of `Controller::step`, each fast path beside its baseline in
//! the same group so the ratio comes from one run:
//!
//! - `unconstrained_k2`: Table 1 (companion, K = 2) — `fast` vs `baseline_fresh_dynamic`
//!   (eq. 19 + eq. 18 with freshly allocated dense `nalgebra` matrices per step);
//! - `amplitude80`: amplitude limits at 80 % of the unconstrained peaks on the first move
//!   (condensed QP, about half of the steps solve one) — `fast` vs
//!   `baseline_fresh_clarabel` (the full 12-variable QP, a new Clarabel solver every step);
//! - `amplitude80_all_moves`: the same limits on all Nc moves (full 12-variable, 24-row
//!   QP) — `fast` vs `baseline_fresh_clarabel`;
//! - `robust_k40`: docs/interface.md §7 robust mode (modal, K = 40, 206 states) — `fast` vs
//!   `baseline_dense_preallocated` (dense 206×206 Ao gemv, no allocation).
//!
//! Each iteration is one step of a recorded closed loop, replayed from its start (the
//! loop is deterministic, so the constrained replay hits the limits exactly as recorded).

#[macro_use]
#[path = "../../bench/short_criterion.rs"]
mod short_criterion;

mod common;

use common::{DenseController, NaiveController, Recording, Replay};
use criterion::Criterion;
use prc::controller::{Controller, ControllerConfig, ControllerState};
use std::hint::black_box;

fn fast(c: &mut Criterion, group: &str, ctrl: &mut Controller, rec: &Recording) -> Replay {
    let start = ctrl.state();
    ctrl.restore(&rec.start).unwrap();
    let mut replay = Replay::new(Recording {
        start: rec.start.clone(),
        y: rec.y.clone(),
        r: rec.r.clone(),
        u: rec.u.clone(),
        status: rec.status.clone(),
    });
    c.benchmark_group(group).bench_function("fast", |b| {
        b.iter(|| {
            let (wrap, y, r) = replay.next();
            if wrap {
                ctrl.restore(&replay.rec.start).unwrap();
            }
            black_box(ctrl.step(black_box(&y), black_box(&r)).unwrap())
        })
    });
    ctrl.restore(&start).unwrap();
    replay
}

/// Checks that a baseline computes the same moves as the controller: at every step of the
/// recording both start from the controller's state (the companion-form loop amplifies
/// rounding differences, so free-running copies drift apart at the 1e-5 level over 400
/// steps; one step from the same state must agree to `tol`).
fn check_baseline(
    name: &str,
    ctrl: &mut Controller,
    rec: &Recording,
    mut step: impl FnMut(&ControllerState, &[f64], &[f64]) -> [f64; 2],
    tol: f64,
) {
    let saved = ctrl.state();
    ctrl.restore(&rec.start).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..rec.y.len().min(400) {
        let s = ctrl.state();
        let u = step(&s, &rec.y[k], &rec.r[k]);
        ctrl.step(&rec.y[k], &rec.r[k]).unwrap();
        for (a, b) in u.iter().zip(ctrl.u()) {
            worst = worst.max((a - b).abs() / b.abs().max(1.0));
        }
    }
    ctrl.restore(&saved).unwrap();
    assert!(
        worst <= tol,
        "{name}: baseline differs from the controller by {worst:e}"
    );
}

fn naive(c: &mut Criterion, group: &str, ctrl: &mut Controller, rec: Recording, tol: f64) {
    let mut base = NaiveController::from(ctrl);
    check_baseline(
        group,
        ctrl,
        &rec,
        |s, y, r| {
            base.restore(s);
            base.step(y, r);
            [base.u[0], base.u[1]]
        },
        tol,
    );
    base.restore(&rec.start);
    let name = if base.qp.is_some() {
        "baseline_fresh_clarabel"
    } else {
        "baseline_fresh_dynamic"
    };
    let mut replay = Replay::new(rec);
    c.benchmark_group(group).bench_function(name, |b| {
        b.iter(|| {
            let (wrap, y, r) = replay.next();
            if wrap {
                base.restore(&replay.rec.start);
            }
            base.step(black_box(&y), black_box(&r));
            black_box(base.u[0])
        })
    });
}

fn dense(c: &mut Criterion, group: &str, ctrl: &mut Controller, rec: Recording) {
    let mut base = DenseController::from(ctrl);
    check_baseline(
        group,
        ctrl,
        &rec,
        |s, y, r| {
            base.inner.restore(s);
            base.step(y, r);
            [base.inner.u[0], base.inner.u[1]]
        },
        1e-10,
    );
    base.inner.restore(&rec.start);
    let mut replay = Replay::new(rec);
    c.benchmark_group(group)
        .bench_function("baseline_dense_preallocated", |b| {
            b.iter(|| {
                let (wrap, y, r) = replay.next();
                if wrap {
                    base.inner.restore(&replay.rec.start);
                }
                base.step(black_box(&y), black_box(&r));
                black_box(base.inner.u[0])
            })
        });
}

fn unconstrained_k2(c: &mut Criterion) {
    let mut ctrl = common::design_from_scratch(&ControllerConfig::default());
    let rec = common::record(&mut ctrl, 800);
    let rec = fast(c, "controller_step/unconstrained_k2", &mut ctrl, &rec).rec;
    naive(c, "controller_step/unconstrained_k2", &mut ctrl, rec, 1e-10);
}

fn amplitude80(c: &mut Criterion, all_moves: bool) {
    let cfg = ControllerConfig {
        limits: common::limits_80(all_moves),
        ..ControllerConfig::default()
    };
    let mut ctrl = common::design_from_scratch(&cfg);
    let rec = common::record(&mut ctrl, 800);
    let group = if all_moves {
        "controller_step/amplitude80_all_moves"
    } else {
        "controller_step/amplitude80"
    };
    eprintln!(
        "{group}: {:.0} % of the replayed steps solve a QP",
        100.0 * rec.qp_fraction()
    );
    let rec = fast(c, group, &mut ctrl, &rec).rec;
    naive(c, group, &mut ctrl, rec, 1e-5);
}

fn constrained(c: &mut Criterion) {
    amplitude80(c, false);
    amplitude80(c, true);
}

fn robust_k40(c: &mut Criterion) {
    let mut ctrl = common::design_from_scratch(&ControllerConfig::robust());
    let rec = common::record(&mut ctrl, 400);
    let rec = fast(c, "controller_step/robust_k40", &mut ctrl, &rec).rec;
    dense(c, "controller_step/robust_k40", &mut ctrl, rec);
}

short_criterion_main!(unconstrained_k2, constrained, robust_k40);
