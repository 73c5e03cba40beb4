//! `Controller::step` does not allocate on the unconstrained path; on the constrained path
//! only Clarabel's solve does — this test measures how much (run with `--nocapture` to
//! see the figures).

mod common;

use prc::constraints::{Limits, QpStatus};
use prc::controller::{Controller, ControllerConfig};
use prc::internal_model::InternalModelForm;
use prc::observer::ObserverWeighting;

#[global_allocator]
static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;

use fmi2_testkit::alloc::counted;

/// Runs `steps` samples of the nominal arm loop on pick-and-place, with the plant update
/// done on preallocated buffers, and counts the allocations inside `step` only.
fn run(cfg: ControllerConfig, steps: u64) -> (usize, usize, usize, usize) {
    let arm = common::arm(0.05);
    let r0 = common::pick_and_place(0);
    let mut c = Controller::design(cfg, &arm.am, &arm.bm, &arm.cm, &r0).unwrap();
    let plant =
        prc::closed_loop::DiscretePlant::new(arm.am.clone(), arm.bm.clone(), arm.cm.clone());
    let mut x = plant.at_rest_state(&r0).unwrap();
    let mut x_next = x.clone();
    let mut y = nalgebra::DVector::zeros(2);
    let mut u = nalgebra::DVector::zeros(2);
    let (mut allocs, mut bytes, mut solves, mut solve_allocs) = (0, 0, 0, 0);
    for k in 0..steps {
        y.gemv(1.0, &plant.c, &x, 0.0);
        let r = common::pick_and_place(k);
        u.copy_from_slice(c.u());
        let (res, n, b) = counted(|| c.step(y.as_slice(), &r).unwrap());
        allocs += n;
        bytes += b;
        if res.qp_status == QpStatus::Solved {
            solves += 1;
            solve_allocs += n;
        } else {
            assert_eq!(
                n, 0,
                "step without a QP solve allocated ({:?})",
                res.qp_status
            );
        }
        x_next.gemv(1.0, &plant.a, &x, 0.0);
        x_next.gemv(1.0, &plant.b, &u, 1.0);
        std::mem::swap(&mut x, &mut x_next);
    }
    (allocs, solves, solve_allocs, bytes)
}

#[test]
fn step_allocations() {
    // Unconstrained: Table 1 and the robust configuration.
    let (n, _, _, _) = run(ControllerConfig::default(), 800);
    assert_eq!(n, 0);
    let robust = ControllerConfig {
        form: InternalModelForm::Modal,
        harmonics: 40,
        weighting: ObserverWeighting::Harmonic { exponent: 1.0 },
        ..ControllerConfig::default()
    };
    let (n, _, _, _) = run(robust, 400);
    assert_eq!(n, 0);
    // First-move rate limit (condensed 2-variable QP) and output limits (full 12-variable
    // QP with 80 output rows): only the steps that solve a QP allocate, inside Clarabel.
    let rate = ControllerConfig {
        limits: Limits {
            du_max: vec![2.0, 2.0],
            ..Limits::none()
        },
        ..ControllerConfig::default()
    };
    let (n, solves, solve_allocs, bytes) = run(rate, 800);
    assert!(solves > 50);
    eprintln!(
        "condensed QP: {solves} solves, {:.1} allocations and {:.0} bytes per solve",
        solve_allocs as f64 / solves as f64,
        bytes as f64 / solves as f64
    );
    assert_eq!(n, solve_allocs);
    let outputs = ControllerConfig {
        limits: Limits {
            y_min: vec![-39.0, -44.0],
            y_max: vec![59.0, 94.0],
            ..Limits::none()
        },
        ..ControllerConfig::default()
    };
    let (n, solves, solve_allocs, bytes) = run(outputs, 800);
    eprintln!(
        "full QP: {solves} solves, {:.1} allocations and {:.0} bytes per solve",
        solve_allocs as f64 / solves.max(1) as f64,
        bytes as f64 / solves.max(1) as f64
    );
    assert_eq!(n, solve_allocs);
}
