//! The controller binary as a generated FMU: with a `generated.toml`, a 2×3 wide model
//! and a two-harmonic reference period in its resources it serves the table of that
//! model (chosen at fmi2Instantiate; the GUID of the modelDescription built from the same
//! resources), tracks the reference in a closed loop with the model's own plant math to
//! zero steady-state error, and its steps allocate nothing.

use std::path::{Path, PathBuf};

use fmi2_slave::{Model, Resources};
use fmi2_testkit::Recorder;
use fmi2_testkit::alloc::counters;
use fmi2_testkit::slave::Slave;
use fmu_gen::manifest::Manifest;
use fmu_gen::table::vr_of;
use prccontroller::PrcController;

#[global_allocator]
static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;

const TS: f64 = 0.05;
const N: usize = 80;

/// r_i(t) = a constant and two harmonics of a period of N samples.
fn reference(k: usize, i: usize) -> f64 {
    let w = 2.0 * std::f64::consts::PI / (N as f64 * TS);
    let t = (k % N) as f64 * TS;
    0.5 * (i + 1) as f64 + (w * t + 0.3 * i as f64).cos() + 0.4 * (2.0 * w * t).sin()
}

fn resources() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("prc-generated-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::copy(
        root.join("models/examples/wide2x3.toml"),
        dir.join("wide.toml"),
    )
    .unwrap();
    let mut csv = String::from("time,x,y\n");
    for k in 0..N {
        csv.push_str(&format!(
            "{:?},{:?},{:?}\n",
            k as f64 * TS,
            reference(k, 0),
            reference(k, 1)
        ));
    }
    std::fs::write(dir.join("period.csv"), csv).unwrap();
    let manifest = Manifest {
        model_identifier: "WideController".into(),
        model_name: "WideController".into(),
        model_file: "wide.toml".into(),
        reference: Some("period.csv".into()),
    };
    std::fs::write(dir.join(fmu_gen::manifest::FILE), manifest.to_toml()).unwrap();
    dir
}

#[test]
fn a_generated_wide_controller_tracks_and_does_not_allocate_per_step() {
    let dir = resources();
    PrcController::prepare(&Resources::Dir(dir.clone())).unwrap();
    let info = PrcController::info();
    assert_eq!(info.model_identifier, "WideController");
    let t = info.variables;
    let vr = |n: &str| vr_of(t, n).unwrap_or_else(|| panic!("{n}"));
    // 2 outputs, 3 inputs: u3 and its limits above the shipped block.
    assert_eq!(vr("u3"), 43);
    assert!(vr_of(t, "y3").is_none());
    let guid = fmi2_slave::guid::guid(info);
    let rec = Recorder::new();
    let uri = format!("file://{}", dir.display());
    let mut s = Slave::instantiate(fmi2_testkit::rlib_fns!(), "ctrl", &guid, Some(&uri), &rec);
    s.initialize(0.0);

    // The plant: the same model file, its own math (prc::plant), at rest at r(0).
    let model = prc::model::TfModel::from_file(&dir.join("wide.toml")).unwrap();
    let ss = prc::realization::ccf16(&model).unwrap();
    let params = prc::plant::PlantParams {
        y_start: vec![reference(0, 0), reference(0, 1)],
        gain: vec![1.0; 3],
        u_sat: vec![prc::plant::NO_SATURATION; 3],
        ..prc::plant::PlantParams::arm()
    };
    let mut plant = prc::plant::Plant::new(&ss, &params, &[0.0; 3]).unwrap();
    let (u_vr, y_vr) = ([vr("u1"), vr("u2"), vr("u3")], [vr("y1"), vr("y2")]);
    let mut u = [0.0; 3];
    let mut allocs = 0;
    let mut worst = 0.0f64;
    let periods = 20;
    for k in 0..periods * N {
        let y = [plant.outputs()[0], plant.outputs()[1]];
        if k >= (periods - 1) * N {
            for (i, yi) in y.iter().enumerate() {
                worst = worst.max((yi - reference(k, i)).abs());
            }
        }
        let before = counters().0;
        s.get_reals(&u_vr, &mut u);
        s.set_reals(&y_vr, &y);
        s.do_step(TS);
        if k > 10 {
            allocs += counters().0 - before;
        }
        plant.step(TS, &u, &[0.0; 3]).unwrap();
    }
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(allocs, 0, "allocations in the steps");
    // The internal model cancels the two harmonics: the error vanishes.
    assert!(worst < 1e-9, "last-period max |e| = {worst:e}");
}
