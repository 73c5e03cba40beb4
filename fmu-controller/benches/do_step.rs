//! PrcController `fmi2DoStep` through the exported C functions of the rlib (the performance target), in
//! a closed loop with the arm plant's math (`prc::plant::Plant`, exact ZOH, untimed), and
//! the value exchange of a master; then one whole Jacobi co-simulation step of both FMUs
//! (outputs of both, inputs of both, `fmi2DoStep` of both) with the plant FMU loaded
//! from its shared library like a master loads it.
//!
//! Only the FMU calls are timed (`iter_custom`, one `Instant` pair per step, ~25 ns of
//! the figure); the plant math in between is not.

#[macro_use]
#[path = "../../bench/short_criterion.rs"]
mod short_criterion;

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use criterion::Criterion;
use fmi2_slave::Model;
use fmi2_testkit::slave::{Fns, Slave};
use fmi2_testkit::{Fmi2Library, Recorder};
use prccontroller::{PrcController, vr};

const H: f64 = 0.05;

/// Parameters set before initialization.
#[derive(Default, Clone)]
struct Params {
    reals: Vec<(u32, f64)>,
    ints: Vec<(u32, i32)>,
}

fn controller<'a>(rec: &'a Recorder, p: &Params) -> Slave<'a> {
    let guid = fmi2_slave::guid::guid(PrcController::info());
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "ctrl", &guid, None, rec);
    for &(r, v) in &p.reals {
        s.set_reals(&[r], &[v]);
    }
    for &(r, v) in &p.ints {
        s.set_integers(&[r], &[v]);
    }
    s.initialize(0.0);
    s
}

fn plant() -> prc::plant::Plant {
    let model = prc::realization::ccf16(&prc::model::TfModel::arm()).unwrap();
    prc::plant::Plant::new(&model, &prc::plant::PlantParams::arm(), &[0.0; 2]).unwrap()
}

/// One closed-loop sample: y → controller (timed: `fmi2DoStep` only), u → plant math.
/// Returns the time of the timed call.
#[inline]
fn sample(s: &mut Slave<'_>, p: &mut prc::plant::Plant) -> Duration {
    let y = [p.outputs()[0], p.outputs()[1]];
    s.set_reals(&[vr::Y1, vr::Y2], &y);
    let mut u = [0.0; 2];
    s.get_reals(&[vr::U1, vr::U2], &mut u);
    let t0 = Instant::now();
    s.do_step(H);
    let dt = t0.elapsed();
    p.step(H, &u, &[0.0, 0.0]).unwrap();
    dt
}

/// Amplitude limits at 80 % of the peaks of u over 3 periods of the unconstrained loop
/// (as `tests/test_controller.py`).
fn limits_80() -> Params {
    let rec = Recorder::new();
    let mut s = controller(&rec, &Params::default());
    let mut p = plant();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for _ in 0..1200 {
        let mut u = [0.0; 2];
        s.get_reals(&[vr::U1, vr::U2], &mut u);
        for i in 0..2 {
            lo[i] = lo[i].min(u[i]);
            hi[i] = hi[i].max(u[i]);
        }
        sample(&mut s, &mut p);
    }
    Params {
        reals: vec![
            (vr::U1_MIN, 0.8 * lo[0]),
            (vr::U2_MIN, 0.8 * lo[1]),
            (vr::U1_MAX, 0.8 * hi[0]),
            (vr::U2_MAX, 0.8 * hi[1]),
        ],
        ints: vec![],
    }
}

fn do_step(c: &mut Criterion) {
    let robust = Params {
        reals: vec![],
        ints: vec![
            (vr::INTERNAL_MODEL, 1),
            (vr::HARMONICS, 40),
            (vr::OBSERVER_WEIGHTING, 1),
        ],
    };
    let cases = [
        ("fmi2DoStep_unconstrained_k2", Params::default()),
        ("fmi2DoStep_amplitude80", limits_80()),
        ("fmi2DoStep_robust_k40", robust),
    ];
    let mut g = c.benchmark_group("controller_fmu");
    for (name, params) in &cases {
        let rec = Recorder::new();
        let mut s = controller(&rec, params);
        let mut p = plant();
        // Share of the moves that needed the QP over one period.
        let mut qp = 0;
        for _ in 0..400 {
            sample(&mut s, &mut p);
            qp += i32::from(s.get_integer(vr::QP_STATUS) == 1);
        }
        eprintln!("{name}: {:.0} % of the moves solve a QP", qp as f64 / 4.0);
        g.bench_function(*name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    total += sample(&mut s, &mut p);
                }
                total
            })
        });
    }
    let rec = Recorder::new();
    let mut s = controller(&rec, &Params::default());
    let mut y = [-40.0, 95.0];
    g.bench_function("fmi2SetReal_2_inputs", |b| {
        b.iter(|| {
            y[0] += 1e-9;
            s.set_reals(&[vr::Y1, vr::Y2], black_box(&y))
        })
    });
    let mut out = [0.0; 6];
    let outputs = [vr::U1, vr::U2, vr::R1, vr::R2, vr::MU1, vr::MU2];
    g.bench_function("fmi2GetReal_6_outputs", |b| {
        b.iter(|| {
            s.get_reals(&outputs, &mut out);
            black_box(out[0])
        })
    });
    g.finish();
}

/// `target/<profile>/libarmplant.so` next to this benchmark's `deps/` folder.
fn plant_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("libarmplant.so")
}

/// The GUID in the committed modelDescription.xml (= the one the binary was built with).
fn plant_guid() -> String {
    let xml_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/ArmPlant.xml");
    let xml = std::fs::read_to_string(xml_path).unwrap();
    let start = xml.find("guid=\"").unwrap() + 6;
    let end = start + xml[start..].find('"').unwrap();
    xml[start..end].to_string()
}

/// Newest modification time of the files under `dir`.
fn newest(dir: &Path) -> std::time::SystemTime {
    let mut t = std::time::SystemTime::UNIX_EPOCH;
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let m = if e.path().is_dir() {
            newest(&e.path())
        } else {
            e.metadata().unwrap().modified().unwrap()
        };
        t = t.max(m);
    }
    t
}

fn cosim_step(c: &mut Criterion) {
    let so = plant_library();
    let Ok(meta) = std::fs::metadata(&so) else {
        eprintln!(
            "cosim_step skipped: {} not found; build the FMU binaries first (cargo build --release)",
            so.display()
        );
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let sources = ["prc/src", "fmi2-slave/src", "fmu-plant/src"]
        .iter()
        .map(|d| newest(&root.join(d)))
        .max()
        .unwrap();
    if meta.modified().unwrap() < sources {
        eprintln!(
            "cosim_step: WARNING {} is older than its sources; rebuild it (cargo build --release)",
            so.display()
        );
    }
    let lib = Fmi2Library::load(&so).unwrap();
    let rec = Recorder::new();
    let mut plant = Slave::instantiate(Fns::from_library(&lib), "plant", &plant_guid(), None, &rec);
    plant.initialize(0.0);
    let mut ctrl = controller(&rec, &Params::default());
    let (mut y, mut u) = ([0.0; 2], [0.0; 6]);
    let ctrl_out = [vr::U1, vr::U2, vr::R1, vr::R2, vr::MU1, vr::MU2];
    let plant_y = [armplant_vr::Y1, armplant_vr::Y2];
    let plant_u = [armplant_vr::U1, armplant_vr::U2];
    let mut g = c.benchmark_group("cosim_step");
    g.bench_function("jacobi_both_fmus_get_set_do_step", |b| {
        b.iter(|| {
            plant.get_reals(&plant_y, &mut y);
            ctrl.get_reals(&ctrl_out, &mut u);
            ctrl.set_reals(&[vr::Y1, vr::Y2], &y);
            plant.set_reals(&plant_u, &u[..2]);
            plant.do_step(H);
            ctrl.do_step(H);
        })
    });
    g.finish();
}

/// ArmPlant's value references (docs/interface.md §5 table order; its rlib cannot be linked here, both
/// FMU crates export the same C symbols).
mod armplant_vr {
    pub const U1: u32 = 0;
    pub const U2: u32 = 1;
    pub const Y1: u32 = 4;
    pub const Y2: u32 = 5;
}

short_criterion_main!(do_step, cosim_step);
