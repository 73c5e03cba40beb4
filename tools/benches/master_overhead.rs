//! The master's own cost per step: the stepping loop of `cosim::master::run` on the
//! default system (ArmPlant + PrcController, four connections, nine recorded variables,
//! Table 1) against a hand-written loop making exactly the same FMI calls through
//! `fmi2_host` (get the plant's two outputs and the controller's six Real outputs — its
//! recorded r1, r2, mu1, mu2 ride with the connected u1, u2, as the master batches them —,
//! set the four inputs, get qp_status, two `fmi2DoStep`, store nine values per row: seven
//! FMI calls per step) — the FMUs' own time.
//! Both run one simulated hour (72 000 steps); only the loop is timed (the master's
//! `Outcome::timings.run`). The difference divided by 72 000 is the master's overhead
//! per step (target ≤ 0.2 µs).

use std::path::Path;
use std::time::{Duration, Instant};

use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::system::{self, Overrides, Source};
use criterion::{Criterion, criterion_group, criterion_main};
use fmi2_host::{Fmu, Logger, OpenOptions};
use prc_fmu::demo::DEFAULT_SYSTEM;

const STEPS: usize = 72_000;
const H: f64 = 0.05;

fn ensure_fmus(root: &Path) {
    let fmus = root.join("target").join("fmu");
    if !fmus.join("PrcController.fmu").exists() || !fmus.join("ArmPlant.fmu").exists() {
        prc_fmu::package::package_all(root, &fmus).expect("packaging the FMUs");
    }
}

/// The same FMI calls as the master's loop, written out by hand.
fn direct_loop(root: &Path) -> Duration {
    let dir = root.join("target").join("fmu");
    let plant = Fmu::open(&dir.join("ArmPlant.fmu"), &OpenOptions::default()).unwrap();
    let ctrl = Fmu::open(&dir.join("PrcController.fmu"), &OpenOptions::default()).unwrap();
    let mut p = plant
        .instantiate("ArmPlant", false, false, Logger::new())
        .unwrap();
    let mut c = ctrl
        .instantiate("PrcController", false, false, Logger::new())
        .unwrap();
    let vr = |f: &Fmu, n: &str| f.description().variable(n).unwrap().value_reference;
    let p_out = [vr(&plant, "y1"), vr(&plant, "y2")];
    let p_in = [vr(&plant, "u1"), vr(&plant, "u2")];
    let c_out = [
        vr(&ctrl, "u1"),
        vr(&ctrl, "u2"),
        vr(&ctrl, "r1"),
        vr(&ctrl, "r2"),
        vr(&ctrl, "mu1"),
        vr(&ctrl, "mu2"),
    ];
    let c_in = [vr(&ctrl, "y1"), vr(&ctrl, "y2")];
    let c_qp = [vr(&ctrl, "qp_status")];
    let stop = STEPS as f64 * H;
    for i in [&mut p, &mut c] {
        i.setup_experiment(None, 0.0, Some(stop)).unwrap();
        i.enter_initialization_mode().unwrap();
    }
    // u = [u1, u2, r1, r2, mu1, mu2]: its first two feed the plant.
    let (mut y, mut u, mut qp) = ([0.0; 2], [0.0; 6], [0; 1]);
    let exchange = |p: &mut fmi2_host::Instance,
                    c: &mut fmi2_host::Instance,
                    y: &mut [f64; 2],
                    u: &mut [f64; 6]| {
        p.get_real(&p_out, y).unwrap();
        c.get_real(&c_out, u).unwrap();
        p.set_real(&p_in, &u[..2]).unwrap();
        c.set_real(&c_in, y).unwrap();
    };
    exchange(&mut p, &mut c, &mut y, &mut u);
    p.exit_initialization_mode().unwrap();
    c.exit_initialization_mode().unwrap();
    let mut cols = vec![vec![0.0f64; STEPS + 1]; 9];
    let t0 = Instant::now();
    for k in 0..=STEPS {
        let t = k as f64 * H;
        exchange(&mut p, &mut c, &mut y, &mut u);
        c.get_integer(&c_qp, &mut qp).unwrap();
        for (col, x) in cols.iter_mut().zip(y.iter().chain(&u)) {
            col[k] = *x;
        }
        cols[8][k] = f64::from(qp[0]);
        if k == STEPS {
            break;
        }
        p.do_step(t, H, true).unwrap();
        c.do_step(t, H, true).unwrap();
    }
    let d = t0.elapsed();
    std::hint::black_box(&cols);
    d
}

fn master_loop(root: &Path) -> Duration {
    let src = Source {
        name: "default system".into(),
        text: DEFAULT_SYSTEM,
        base_dir: prc_fmu::demo::base_dir(root),
    };
    let ov = Overrides {
        stop: Some(STEPS as f64 * H),
        ..Overrides::default()
    };
    let sys = system::load(&src, &ov, &|p: &Path| ModelInfo::from_fmu(p)).expect("system");
    let outcome = master::run(&sys, &RunOptions::default()).expect("run");
    assert!(outcome.failure.is_none());
    assert_eq!(outcome.recording.time.len(), STEPS + 1);
    outcome.timings.run
}

fn overhead(c: &mut Criterion) {
    let root = prc_fmu::package::workspace_root();
    ensure_fmus(&root);
    let mut g = c.benchmark_group("master_loop_one_hour");
    g.sample_size(10);
    g.bench_function("direct_fmi_calls", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| direct_loop(&root)).sum())
    });
    g.bench_function("cosim_master", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| master_loop(&root)).sum())
    });
    g.finish();
}

criterion_group!(benches, overhead);
criterion_main!(benches);
