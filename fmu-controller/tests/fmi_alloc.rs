//! Heap allocations per `fmi2DoStep` of PrcController through the exported C functions of
//! the rlib, counted with a global allocator (the performance target), in a closed loop with the arm
//! plant's math: none on the unconstrained path (Table 1 and the robust mode), and on the
//! constrained path only inside Clarabel's solve, at most [`QP_ALLOCS`] allocations /
//! [`QP_BYTES`] bytes per step that solves a QP (the measured figures are printed, see
//! `--nocapture`). The math-level check is `prc/tests/alloc.rs`.

use fmi2_slave::Model;
use fmi2_testkit::Recorder;
use fmi2_testkit::alloc::counters;
use fmi2_testkit::slave::Slave;
use prccontroller::{PrcController, vr};

/// Bound on the allocations of one step that solves a QP (inside Clarabel's solve;
/// measured with clarabel 0.11.1: exactly one, 404 bytes, for the condensed and the full QP).
const QP_ALLOCS: usize = 1;
/// Bound on the bytes allocated by one step that solves a QP.
const QP_BYTES: usize = 512;

#[global_allocator]
static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;

/// Parameters set before initialization.
#[derive(Default)]
struct Params {
    reals: Vec<(u32, f64)>,
    ints: Vec<(u32, i32)>,
    bools: Vec<(u32, bool)>,
}

/// Figures of one run (after the warm-up).
#[derive(Debug, Default)]
struct Counts {
    steps: usize,
    qp_steps: usize,
    /// Steps whose QP failed (qp_status = 2).
    fallbacks: usize,
    /// Allocations in the steps without a QP solve.
    other_allocs: usize,
    /// Worst and total allocations / bytes of the steps with a QP solve.
    qp_allocs_max: usize,
    qp_bytes_max: usize,
    qp_allocs_total: usize,
    qp_bytes_total: usize,
}

/// Closed loop of the controller FMU (built-in reference) with the arm plant's math. A
/// master's calls per step are counted (fmi2GetReal of the six Real outputs, fmi2SetReal y,
/// fmi2DoStep, fmi2GetInteger qp_status); the plant math is not. Returns the figures
/// and u(k).
fn run(p: &Params, warm: usize, steps: usize) -> (Counts, Vec<[f64; 2]>) {
    let guid = fmi2_slave::guid::guid(PrcController::info());
    let rec = Recorder::new();
    let at_start = counters().0;
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "ctrl", &guid, None, &rec);
    assert!(
        counters().0 > at_start,
        "the counter sees the FMU's allocations"
    );
    for &(r, v) in &p.reals {
        s.set_reals(&[r], &[v]);
    }
    for &(r, v) in &p.ints {
        s.set_integers(&[r], &[v]);
    }
    for &(r, v) in &p.bools {
        s.set_booleans(&[r], &[v]);
    }
    s.initialize(0.0);
    let model = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    let mut plant =
        prc::plant::Plant::new(&model, &prc::plant::PlantParams::arm(), &[0.0; 2]).unwrap();
    let outputs = [vr::U1, vr::U2, vr::R1, vr::R2, vr::MU1, vr::MU2];
    let mut out = [0.0; 6];
    let mut us = Vec::with_capacity(warm + steps);
    let mut c = Counts::default();
    for k in 0..warm + steps {
        let y = [plant.outputs()[0], plant.outputs()[1]];
        let before = counters();
        // Jacobi order: read u(k), set y(k), step; qp_status then tells how u(k+1) was made.
        s.get_reals(&outputs, &mut out);
        s.set_reals(&[vr::Y1, vr::Y2], &y);
        s.do_step(0.05);
        let status = s.get_integer(vr::QP_STATUS);
        let after = counters();
        let (n, b) = (after.0 - before.0, after.1 - before.1);
        if k >= warm {
            c.steps += 1;
            if status == 2 {
                c.fallbacks += 1;
            }
            if status == 1 {
                c.qp_steps += 1;
                c.qp_allocs_max = c.qp_allocs_max.max(n);
                c.qp_bytes_max = c.qp_bytes_max.max(b);
                c.qp_allocs_total += n;
                c.qp_bytes_total += b;
            } else {
                c.other_allocs += n;
            }
        }
        us.push([out[0], out[1]]);
        plant.step(0.05, &[out[0], out[1]], &[0.0, 0.0]).unwrap();
    }
    (c, us)
}

#[test]
fn unconstrained_steps_do_not_allocate() {
    let robust = Params {
        ints: vec![
            (vr::INTERNAL_MODEL, 1),
            (vr::HARMONICS, 40),
            (vr::OBSERVER_WEIGHTING, 1),
        ],
        ..Params::default()
    };
    // (The plant here has no dead time; the robust loop tolerates the design's extra one.)
    let robust_delayed_periodic = Params {
        ints: [robust.ints.as_slice(), &[(vr::DESIGN_DELAY, 1)]].concat(),
        bools: vec![(vr::START_PERIODIC, true)],
        ..Params::default()
    };
    for (name, p) in [
        ("Table 1", Params::default()),
        ("robust K = 40", robust),
        (
            "robust, design_delay 1, start_periodic",
            robust_delayed_periodic,
        ),
    ] {
        let (c, _) = run(&p, 5, 1200);
        assert_eq!(c.qp_steps, 0);
        assert_eq!(c.other_allocs, 0, "{name}: {c:?}");
    }
}

#[test]
fn constrained_steps_allocate_only_inside_the_qp_solve() {
    // Amplitude limits at 80 % of the unconstrained peaks (as tests/test_controller.py).
    let (_, u) = run(&Params::default(), 0, 1200);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in &u {
        for i in 0..2 {
            lo[i] = lo[i].min(v[i]);
            hi[i] = hi[i].max(v[i]);
        }
    }
    for (name, all_moves) in [
        ("first move (condensed QP)", false),
        ("all moves (full QP)", true),
    ] {
        let p = Params {
            reals: vec![
                (vr::U1_MIN, 0.8 * lo[0]),
                (vr::U2_MIN, 0.8 * lo[1]),
                (vr::U1_MAX, 0.8 * hi[0]),
                (vr::U2_MAX, 0.8 * hi[1]),
            ],
            bools: vec![(vr::CONSTRAIN_ALL_MOVES, all_moves)],
            ..Params::default()
        };
        let (c, _) = run(&p, 5, 1200);
        eprintln!(
            "{name}: {} of {} steps solve a QP; per solving step {:.2} allocations / {:.0} bytes on average, at most {} / {}",
            c.qp_steps,
            c.steps,
            c.qp_allocs_total as f64 / c.qp_steps as f64,
            c.qp_bytes_total as f64 / c.qp_steps as f64,
            c.qp_allocs_max,
            c.qp_bytes_max
        );
        assert_eq!(c.fallbacks, 0, "{name}: no QP may fail here: {c:?}");
        assert!(
            c.qp_steps * 5 > c.steps,
            "{name}: the limits must bind often: {c:?}"
        );
        assert_eq!(
            c.other_allocs, 0,
            "{name}: steps without a QP allocated: {c:?}"
        );
        assert!(c.qp_allocs_max <= QP_ALLOCS, "{name}: {c:?}");
        assert!(c.qp_bytes_max <= QP_BYTES, "{name}: {c:?}");
    }
}
