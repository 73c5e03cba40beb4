//! The master on real FMUs: ArmPlant and the FaultInjector test FMU, packaged into a
//! temporary directory by the same code as `cosim package` (a nested `cargo build`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::output;
use cosim::recording::{self as rec_mod, Column};
use cosim::system::{self, Overrides, Source, System};
use prc_fmu::package;

fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = package::workspace_root();
        let dir = package::target_dir(&root).join("cosim-test-fmus");
        let plant = package::FMUS
            .iter()
            .copied()
            .filter(|f| f.model_identifier == "ArmPlant");
        let list: Vec<_> = plant.chain(package::FIXTURES.iter().copied()).collect();
        package::package(&list, &root, &dir).expect("packaging the test FMUs");
        dir
    })
}

fn load(toml: &str, ov: &Overrides) -> System {
    let src = Source {
        name: "test.toml".into(),
        text: toml,
        base_dir: fmu_dir().to_path_buf(),
    };
    match system::load(&src, ov, &|p| ModelInfo::from_fmu(p)) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn with_signal(csv: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("drive.csv"), csv).unwrap();
    d
}

fn real<'a>(rec: &'a rec_mod::Recording, name: &str) -> &'a [f64] {
    rec.column(name).and_then(Column::as_real).unwrap()
}

#[test]
fn plant_driven_by_a_csv_signal() {
    cosim::logging::init(0);
    let d = with_signal("time,u1,d2\n0,0.1,0\n5,0.1,0\n5,-0.2,0.05\n");
    let toml = format!(
        "stop = 200.0\nstep = 0.05\nconnections = [\"drive.u1 -> ArmPlant.u1\", \"drive.d2 -> ArmPlant.d2\"]\n\
         record = [\"ArmPlant.y1\", \"ArmPlant.y2\", \"ArmPlant.u1\", \"drive.u1\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\nparameters = {{ y1_start = 0.0, y2_start = 0.0 }}\n\
         [[signals]]\nname = \"drive\"\nfile = \"{}\"\n",
        d.path().join("drive.csv").display()
    );
    let sys = load(&toml, &Overrides::default());
    let out = master::run(&sys, &RunOptions::default()).unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    let rec = &out.recording;
    assert_eq!(rec.time.len(), 4001);
    assert_eq!(rec.time[100], 5.0);
    let u1 = real(rec, "ArmPlant.u1");
    // Sample and hold: the value after the jump applies at the jump time.
    assert_eq!((u1[99], u1[100]), (0.1, -0.2));
    assert_eq!(real(rec, "drive.u1"), u1);
    // At rest at 0 with zero input, then the step responses settle at G(0)·v.
    let (y1, y2) = (real(rec, "ArmPlant.y1"), real(rec, "ArmPlant.y2"));
    assert_eq!((y1[0], y2[0]), (0.0, 0.0));
    // G(0) = [[1, -0.022*0/...]]: G11(0) = 1, G12(0) = 0, G21(0) = 0, G22(0) = 1;
    // v = (u1, d2) = (-0.2, 0.05) at the end.
    assert!((y1[4000] + 0.2).abs() < 1e-9, "{}", y1[4000]);
    assert!((y2[4000] - 0.05).abs() < 1e-9, "{}", y2[4000]);
    // The CSV reads back to the same numbers.
    let csv = d.path().join("out.csv");
    output::write_csv(rec, &csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time,ArmPlant.y1,ArmPlant.y2,ArmPlant.u1,drive.u1"
    );
    for (k, l) in lines.enumerate() {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f[0], rec.time[k]);
        assert_eq!(f[1], y1[k]);
        assert_eq!(f[2], y2[k]);
    }
}

#[test]
fn an_fmu_error_mid_run_stops_with_its_message_and_keeps_the_rows() {
    cosim::logging::init(0);
    let toml = "stop = 5.0\nstep = 0.05\nconnections = [\"ArmPlant.y1 -> F.u\", \"F.y -> ArmPlant.u1\"]\n\
         record = [\"ArmPlant.y1\", \"F.y\", \"F.steps\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\n\
         [[components]]\nname = \"F\"\nfmu = \"FaultInjector.fmu\"\nparameters = { fail_at = 1.25 }\n";
    let sys = load(toml, &Overrides::default());
    let out = master::run(&sys, &RunOptions::default()).unwrap();
    let f = format!("{:#}", out.failure.expect("the run must fail"));
    assert_eq!(
        f,
        "F returned fmi2Error at t = 1.25: fmi2DoStep: step from t = 1.25 failed: injected failure: the step from t = 1.25 reaches fail_at = 1.25"
    );
    // Rows t = 0 … 1.25 were recorded.
    let rec = &out.recording;
    assert_eq!(rec.time.len(), 26);
    assert_eq!(*rec.time.last().unwrap(), 1.25);
    assert_eq!(
        rec.column("F.steps"),
        Some(&Column::Integer((0..26).collect()))
    );
    // The unit delay: F.y(k) = ArmPlant.y1(k - 1).
    let (y1, fy) = (real(rec, "ArmPlant.y1"), real(rec, "F.y"));
    assert_eq!(fy[0], 0.0);
    assert_eq!(&fy[1..], &y1[..25]);
}

#[test]
fn an_initialization_error_names_the_phase() {
    cosim::logging::init(0);
    let toml = "stop = 1.0\nstep = 0.05\n[[components]]\nname = \"F\"\nfmu = \"FaultInjector.fmu\"\nparameters = { fail_in_init = true }\n";
    let sys = load(toml, &Overrides::default());
    let out = master::run(&sys, &RunOptions::default()).unwrap();
    let f = format!("{:#}", out.failure.expect("the run must fail"));
    assert!(
        f.starts_with("F returned fmi2Error during initialization: fmi2ExitInitializationMode: "),
        "{f}"
    );
    assert!(f.contains("injected initialization failure"), "{f}");
    assert!(out.recording.time.is_empty());
}

#[test]
fn one_hour_of_the_plant_is_fast() {
    cosim::logging::init(0);
    let d = with_signal("time,u1,u2\n0,0.1,0\n100,0.1,0\n100,-0.2,0.3\n");
    let toml = format!(
        "stop = 3600.0\nstep = 0.05\nconnections = [\"drive.u1 -> ArmPlant.u1\", \"drive.u2 -> ArmPlant.u2\"]\n\
         record = [\"ArmPlant.y1\", \"ArmPlant.y2\", \"ArmPlant.u1\", \"ArmPlant.u2\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\n\
         [[signals]]\nname = \"drive\"\nfile = \"{}\"\n",
        d.path().join("drive.csv").display()
    );
    let t0 = Instant::now();
    let sys = load(&toml, &Overrides::default());
    let out = master::run(&sys, &RunOptions::default()).unwrap();
    output::write_csv(&out.recording, &d.path().join("hour.csv")).unwrap();
    let total = t0.elapsed();
    assert!(out.failure.is_none());
    assert_eq!(out.recording.time.len(), 72001);
    eprintln!(
        "72 000 plant steps: load {:?}, run {:?}, total with CSV {:?}",
        out.timings.load, out.timings.run, total
    );
    // The target is 0.2 s on an idle machine; this bound only catches gross regressions
    // on a loaded CI machine.
    assert!(total.as_secs_f64() < 2.0, "{total:?}");
}

#[test]
fn the_error_table_and_the_plot() {
    cosim::logging::init(0);
    let d = with_signal(
        "time,u1,u2,r1,r2\n0,0.1,-0.1,0.1,-0.1\n20,0.1,-0.1,0.1,-0.1\n20,-0.2,0.3,-0.2,0.3\n",
    );
    let toml = format!(
        "stop = 60.0\nstep = 0.05\nconnections = [\"ref.u1 -> ArmPlant.u1\", \"ref.u2 -> ArmPlant.u2\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\nparameters = {{ y1_start = 0.0, y2_start = 0.0 }}\n\
         [[signals]]\nname = \"ref\"\nfile = \"{}\"\n\
         [report]\ntracking = [{{ output = \"ArmPlant.y1\", reference = \"ref.r1\", label = \"joint 1\" }}, {{ output = \"ArmPlant.y2\", reference = \"ref.r2\", label = \"joint 2\" }}]\n\
         controls = [\"ref.u1\", \"ref.u2\"]\nperiod = \"ArmPlant.dead_time\"\n",
        d.path().join("drive.csv").display()
    );
    let sys = load(&toml, &Overrides::default());
    let out = master::run(&sys, &RunOptions::default()).unwrap();
    assert!(out.failure.is_none());
    // The period is read from the FMU after initialization: dead_time = 0 is no period.
    assert_eq!(out.period, None);
    let rec = &out.recording;
    let t = cosim::report::error_table(&sys, rec, 20.0).unwrap();
    assert_eq!((t.from, t.to, t.full_period), (40.0, 60.0, true));
    assert_eq!(t.unit.as_deref(), Some("deg"));
    for (j, row) in t.rows.iter().enumerate() {
        let y = real(rec, &format!("ArmPlant.y{}", j + 1));
        let r = real(rec, &format!("ref.r{}", j + 1));
        let e: Vec<f64> = (801..1201).map(|k| y[k] - r[k]).collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / 400.0).sqrt();
        assert_eq!(row.rms, rms);
        assert_eq!(row.max_abs, e.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    }
    let text = t.render();
    assert!(
        text.starts_with("last period (40 s – 60 s)   RMS [deg]"),
        "{text}"
    );
    assert!(
        text.lines().nth(1).unwrap().starts_with("joint 1 "),
        "{text}"
    );
    let png = d.path().join("plot.png");
    cosim::plot::write_png(&sys, rec, Some(20.0), false, &png).unwrap();
    assert_eq!(&std::fs::read(&png).unwrap()[..4], b"\x89PNG");
}

/// The unpacked FMUs are removed on a thread of their own while the plot is written
/// (`cosim::component::Unload`), and still before the process ends: a run given its own
/// TMPDIR leaves it empty.
#[test]
fn a_run_leaves_no_unpacked_fmu_behind() {
    let d = with_signal("time,u1,u2\n0,0.1,0\n10,-0.2,0.3\n");
    let toml = format!(
        "stop = 20.0\nstep = 0.05\nconnections = [\"drive.u1 -> ArmPlant.u1\", \"drive.u2 -> ArmPlant.u2\"]\n\
         record = [\"ArmPlant.y1\", \"ArmPlant.y2\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"{}\"\n\
         [[signals]]\nname = \"drive\"\nfile = \"{}\"\n",
        fmu_dir().join("ArmPlant.fmu").display(),
        d.path().join("drive.csv").display()
    );
    let system = d.path().join("plant.toml");
    std::fs::write(&system, toml).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_prc-fmu"))
        .arg("run")
        .arg(&system)
        .arg("--out")
        .arg(d.path().join("out"))
        .env("TMPDIR", tmp.path())
        .env_remove("RUST_LOG")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(d.path().join("out.png").is_file(), "the plot was written");
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
