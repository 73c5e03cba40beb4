//! The master on real FMUs: ArmPlant and the FaultInjector test FMU, packaged into a
//! temporary directory by the same code as `cosim package` (a nested `cargo build`).

use cosim::master::{self, RunOptions};
use cosim::model::ModelInfo;
use cosim::output;
use cosim::plot::Compression;
use cosim::recording::{self as rec_mod, Column};
use cosim::system::{self, Overrides, Source, System};
use fmi2_testkit::plot::{AffineMap, Curve, check_curves, read_png};

mod common;
use common::fmu_dir;

fn load(toml: &str, ov: &Overrides) -> System {
    let src = Source {
        name: "test.toml".into(),
        text: toml,
        base_dir: fmu_dir().to_path_buf(),
    };
    match system::load(&src, ov, &ModelInfo::from_fmu) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// ArmPlant driven by the signal table `csv` (component "drive", in a temporary folder)
/// for `stop` seconds: every column named like an input of the plant (u1, u2, d1, d2)
/// drives it; `at_zero` starts the plant at rest at y = 0 instead of the pick posture;
/// `rest` adds the record list or a `[report]`.
fn plant_with_signal(
    csv: &str,
    stop: f64,
    at_zero: bool,
    rest: &str,
) -> (tempfile::TempDir, System) {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("drive.csv"), csv).unwrap();
    let connections: Vec<String> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .filter(|c| ["u1", "u2", "d1", "d2"].contains(c))
        .map(|c| format!("\"drive.{c} -> ArmPlant.{c}\""))
        .collect();
    let params = if at_zero {
        "y1_start = 0.0, y2_start = 0.0"
    } else {
        ""
    };
    let toml = format!(
        "stop = {stop:?}\nstep = 0.05\nconnections = [{}]\n{rest}\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\nparameters = {{ {params} }}\n\
         [[signals]]\nname = \"drive\"\nfile = \"{}\"\n",
        connections.join(", "),
        d.path().join("drive.csv").display()
    );
    let sys = load(&toml, &Overrides::default());
    (d, sys)
}

/// u1 = 0.1 until 5 s, then u1 = -0.2 and d2 = 0.05.
/// ArmPlant in a loop with the FaultInjector, whose step from t = 1.25 fails (26 rows
/// recorded, an Integer column among them).
const FAILS_AT_1_25: &str = "stop = 5.0\nstep = 0.05\nconnections = [\"ArmPlant.y1 -> F.u\", \"F.y -> ArmPlant.u1\"]\n\
         record = [\"ArmPlant.y1\", \"F.y\", \"F.steps\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\n\
         [[components]]\nname = \"F\"\nfmu = \"FaultInjector.fmu\"\nparameters = { fail_at = 1.25 }\n";

const STEP_AT_5_S: &str = "time,u1,d2\n0,0.1,0\n5,0.1,0\n5,-0.2,0.05\n";
/// u = (0.1, 0) until 100 s, then (-0.2, 0.3).
const STEP_AT_100_S: &str = "time,u1,u2\n0,0.1,0\n100,0.1,0\n100,-0.2,0.3\n";
/// u = r = (0.1, -0.1) until 20 s, then (-0.2, 0.3).
const STEP_AT_20_S_WITH_REFERENCE: &str =
    "time,u1,u2,r1,r2\n0,0.1,-0.1,0.1,-0.1\n20,0.1,-0.1,0.1,-0.1\n20,-0.2,0.3,-0.2,0.3\n";

fn real<'a>(rec: &'a rec_mod::Recording, name: &str) -> &'a [f64] {
    rec.column(name).and_then(Column::as_real).unwrap()
}

#[test]
fn plant_driven_by_a_csv_signal() {
    cosim::logging::init(0);
    let record = "record = [\"ArmPlant.y1\", \"ArmPlant.y2\", \"ArmPlant.u1\", \"drive.u1\"]";
    let (d, sys) = plant_with_signal(STEP_AT_5_S, 200.0, true, record);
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
    let sys = load(FAILS_AT_1_25, &Overrides::default());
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

/// The FMUs are opened in parallel, but a load error is that of opening them in file
/// order: of two components whose libraries cannot be loaded (a preload that is no shared
/// library), the first in the file is reported, every time.
#[test]
fn a_load_error_names_the_first_failing_component() {
    cosim::logging::init(0);
    let d = tempfile::tempdir().unwrap();
    for bad in ["bad1.so", "bad2.so"] {
        std::fs::write(d.path().join(bad), "not a shared library").unwrap();
    }
    let second = d.path().join("F2.fmu");
    std::fs::copy(fmu_dir().join("FaultInjector.fmu"), &second).unwrap();
    let toml = format!(
        "stop = 1.0\nstep = 0.05\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"ArmPlant.fmu\"\n\
         [[components]]\nname = \"B\"\nfmu = \"FaultInjector.fmu\"\npreload = [{:?}]\n\
         [[components]]\nname = \"C\"\nfmu = {:?}\npreload = [{:?}]\n",
        d.path().join("bad1.so"),
        second,
        d.path().join("bad2.so"),
    );
    let sys = load(&toml, &Overrides::default());
    for _ in 0..5 {
        let e = format!(
            "{:#}",
            master::run(&sys, &RunOptions::default()).unwrap_err()
        );
        assert!(e.starts_with("B: cannot load "), "{e}");
        assert!(e.contains("bad1.so") && !e.contains("bad2.so"), "{e}");
    }
}

#[test]
fn one_hour_of_the_plant() {
    // Speed is measured by the `one_hour` bench; here the hour's result: the step from
    // u = (0.1, 0) to (-0.2, 0.3) at t = 100 s settles at G(0)·u = u (G(0) = I).
    cosim::logging::init(0);
    let outputs = "record = [\"ArmPlant.y1\", \"ArmPlant.y2\"]";
    let (d, sys) = plant_with_signal(STEP_AT_100_S, 3600.0, false, outputs);
    let out = master::run(&sys, &RunOptions::default()).unwrap();
    output::write_csv(&out.recording, &d.path().join("hour.csv")).unwrap();
    assert!(out.failure.is_none());
    let rec = &out.recording;
    assert_eq!(rec.time.len(), 72001);
    let (y1, y2) = (real(rec, "ArmPlant.y1"), real(rec, "ArmPlant.y2"));
    assert!((y1[72000] + 0.2).abs() < 1e-9, "{}", y1[72000]);
    assert!((y2[72000] - 0.3).abs() < 1e-9, "{}", y2[72000]);
    let rows = std::fs::read_to_string(d.path().join("hour.csv")).unwrap();
    assert_eq!(rows.lines().count(), 72002);
}

/// RMS and max |e| of `e` by another route than the report's mean of squares: the mean
/// and the variance by Welford's recurrence (RMS² = variance + mean²), the maximum from
/// the sorted magnitudes.
fn rms_and_max_by_welford(e: &[f64]) -> (f64, f64) {
    let (mut mean, mut m2) = (0.0f64, 0.0f64);
    for (k, &x) in e.iter().enumerate() {
        let d = x - mean;
        mean += d / (k + 1) as f64;
        m2 += d * (x - mean);
    }
    let n = e.len() as f64;
    let mut mags: Vec<f64> = e.iter().map(|x| x.abs()).collect();
    mags.sort_by(f64::total_cmp);
    ((m2 / n + mean * mean).sqrt(), mags[mags.len() - 1])
}

#[test]
fn the_error_table_and_the_plot() {
    cosim::logging::init(0);
    let (d, sys) = plant_with_signal(
        STEP_AT_20_S_WITH_REFERENCE,
        60.0,
        true,
        "[report]\ntracking = [{ output = \"ArmPlant.y1\", reference = \"drive.r1\", label = \"joint 1\" }, { output = \"ArmPlant.y2\", reference = \"drive.r2\", label = \"joint 2\" }]\n\
         controls = [\"drive.u1\", \"drive.u2\"]\nperiod = \"ArmPlant.dead_time\"",
    );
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
        let r = real(rec, &format!("drive.r{}", j + 1));
        // The last period: the 400 points t ∈ (40 s, 60 s].
        let e: Vec<f64> = (801..1201).map(|k| y[k] - r[k]).collect();
        let (rms, max) = rms_and_max_by_welford(&e);
        assert!((row.rms - rms).abs() <= 1e-12 * rms, "{} vs {rms}", row.rms);
        assert_eq!(row.max_abs, max);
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
    // The default plot (last period) decodes to the documented layout: 700 px per
    // column, 300 px per panel row under the title; the canvases the CLI makes ahead for
    // the system fit it (else they would be made again), and give the same file.
    let png = d.path().join("plot.png");
    cosim::plot::write_png(&sys, rec, Some(20.0), false, &png, None).unwrap();
    let img = read_png(&png).unwrap();
    assert_eq!((img.width, img.height), (1400, 950));
    let (width, heights) = cosim::plot::canvas_sizes(&sys);
    let canvases = cosim::plot::Canvases::new(width, &heights);
    let fig = cosim::plot::run_figure(&sys, rec, Some(20.0), false).unwrap();
    assert!(fig.fits(&canvases), "{canvases:?}");
    let on_canvases = d.path().join("plot-on-canvases.png");
    cosim::plot::write_png(&sys, rec, Some(20.0), false, &on_canvases, Some(canvases)).unwrap();
    assert!(std::fs::read(&on_canvases).unwrap() == std::fs::read(&png).unwrap());
    // The whole run without legends: every curve's pixels where the data put them.
    let mut fig = cosim::plot::run_figure(&sys, rec, Some(20.0), true).unwrap();
    for p in fig.columns.iter_mut().flatten() {
        for s in &mut p.series {
            s.label.clear();
        }
    }
    let all = d.path().join("all.png");
    fig.write(&all, Compression::Fast).unwrap();
    let img = read_png(&all).unwrap();
    let (blue, orange, green, red) = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40));
    for j in 0..2 {
        let cols = j * img.width / 2..(j + 1) * img.width / 2;
        let y = real(rec, &format!("ArmPlant.y{}", j + 1));
        let r = real(rec, &format!("drive.r{}", j + 1));
        let u = real(rec, &format!("drive.u{}", j + 1));
        let e: Vec<f64> = y.iter().zip(r).map(|(a, b)| a - b).collect();
        let px = img.curve_pixels(&[blue, orange], cols.clone());
        let both = [y, r].concat();
        let m = AffineMap::from_extent(&px, &rec.time, &both).unwrap();
        let curves = [
            Curve {
                name: "y",
                mapped: m.map(&rec.time, y),
                coverage: 0.99,
                width: 1.0,
            },
            Curve {
                name: "r",
                mapped: m.map(&rec.time, r),
                coverage: 0.5,
                width: 2.0,
            },
        ];
        check_curves(&px, &curves).unwrap_or_else(|e| panic!("joint {}, y and r: {e}", j + 1));
        for (name, color, v) in [("e", red, &e[..]), ("u", green, u)] {
            let px = img.curve_pixels(&[color], cols.clone());
            let m = AffineMap::from_extent(&px, &rec.time, v).unwrap();
            let c = [Curve {
                name,
                mapped: m.map(&rec.time, v),
                coverage: 0.99,
                width: 1.0,
            }];
            check_curves(&px, &c).unwrap_or_else(|err| panic!("joint {}, {name}: {err}", j + 1));
        }
        // A control drawn 1 s (20 samples, about 10 px) late does not pass.
        let late: Vec<f64> = std::iter::repeat_n(u[0], 20)
            .chain(u[..u.len() - 20].iter().copied())
            .collect();
        let px = img.curve_pixels(&[green], cols);
        let m = AffineMap::from_extent(&px, &rec.time, &late).unwrap();
        let c = [Curve {
            name: "late u",
            mapped: m.map(&rec.time, &late),
            coverage: 0.99,
            width: 1.0,
        }];
        assert!(
            check_curves(&px, &c).is_err(),
            "joint {}: a late u passes",
            j + 1
        );
    }
}

/// The unpacked FMUs are removed on a thread of their own while the plot is written
/// (`cosim::component::Unload`), and still before the process ends; archives unpacked
/// ahead while the system is checked (`cosim::unpacking`) are removed also when the
/// system is then refused, or when the component runs isolated (its worker unpacks its
/// own): a run given its own TMPDIR leaves it empty.
#[test]
fn a_run_leaves_no_unpacked_fmu_behind() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("drive.csv"), STEP_AT_100_S).unwrap();
    let system = |record: &str, isolate: bool| {
        format!(
            "stop = 20.0\nstep = 0.05\nconnections = [\"drive.u1 -> ArmPlant.u1\", \"drive.u2 -> ArmPlant.u2\"]\n\
             record = [{record}]\n\
             [[components]]\nname = \"ArmPlant\"\nfmu = \"{}\"\nisolate = {isolate}\n\
             [[signals]]\nname = \"drive\"\nfile = \"{}\"\n",
            fmu_dir().join("ArmPlant.fmu").display(),
            d.path().join("drive.csv").display()
        )
    };
    let good = "\"ArmPlant.y1\", \"ArmPlant.y2\"";
    for (what, toml, status) in [
        ("a run", system(good, false), 0),
        ("an isolated run", system(good, true), 0),
        ("a refused system", system("\"ArmPlant.nothing\"", false), 2),
    ] {
        let file = d.path().join("plant.toml");
        std::fs::write(&file, toml).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let _ = std::fs::remove_file(d.path().join("out.png"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_prc-fmu"))
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(d.path().join("out"))
            .env("TMPDIR", tmp.path())
            .env_remove("RUST_LOG")
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(status),
            "{what}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            d.path().join("out.png").is_file(),
            status == 0,
            "{what}: the plot"
        );
        let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert!(left.is_empty(), "{what}: left behind: {left:?}");
    }
}

/// A run replaces the outputs of the previous one at the same `--out`, also when it
/// fails after loading: the previous plot is removed when the run starts, as the CSV is
/// replaced then, so a run that fails in initialization leaves a CSV of its header only
/// and no plot of another run beside it; a good run over stale files writes both anew.
#[test]
fn a_run_replaces_the_previous_outputs() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let (csv, png) = (out.with_extension("csv"), out.with_extension("png"));
    let system = |fail_in_init: bool| {
        format!(
            "stop = 1.0\nstep = 0.05\nrecord = [\"F.y\"]\n\
             [[components]]\nname = \"F\"\nfmu = \"{}\"\nparameters = {{ fail_in_init = {fail_in_init} }}\n",
            fmu_dir().join("FaultInjector.fmu").display()
        )
    };
    for fail_in_init in [true, false] {
        std::fs::write(&csv, "stale").unwrap();
        std::fs::write(&png, "stale").unwrap();
        let file = d.path().join("f.toml");
        std::fs::write(&file, system(fail_in_init)).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_prc-fmu"))
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .env("TMPDIR", tmp.path())
            .env_remove("RUST_LOG")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        let text = std::fs::read_to_string(&csv).unwrap();
        if fail_in_init {
            assert_eq!(run.status.code(), Some(1), "{stderr}");
            assert_eq!(text, "time,F.y\n");
            assert!(!png.exists(), "the previous plot is left: {stderr}");
        } else {
            assert_eq!(run.status.code(), Some(0), "{stderr}");
            assert_eq!(text.lines().count(), 22, "{text}");
            let img = read_png(&png).unwrap();
            assert!(img.width > 100 && img.height > 100);
        }
    }
}

/// What `RunOptions::keep` keeps: the last rows of the run, exactly as a run that keeps
/// all of them holds them (times, Reals, Integers), also when the run stops early; and
/// the last period kept is all that the error table and the last-period plot read.
#[test]
fn a_run_keeping_its_last_rows_holds_those_of_the_whole_run() {
    use cosim::master::Keep;
    cosim::logging::init(0);
    let keeping = |sys: &System, keep: Keep| {
        master::run(
            sys,
            &RunOptions {
                keep,
                ..RunOptions::default()
            },
        )
        .unwrap()
    };
    let same_rows = |all: &rec_mod::Recording, part: &rec_mod::Recording, what: &str| {
        let n = part.time.len();
        assert_eq!(part.first + n, all.time.len(), "{what}: the last rows");
        assert_eq!(part.names, all.names, "{what}");
        assert_eq!(part.time, all.time[part.first..], "{what}: times");
        for (a, p) in all.columns.iter().zip(&part.columns) {
            assert_eq!(p.len(), n, "{what}");
            for i in 0..n {
                assert_eq!(
                    p.get(i).to_bits(),
                    a.get(part.first + i).to_bits(),
                    "{what}: row {}",
                    part.first + i
                );
            }
        }
    };
    // Stopped early by an FMU error at t = 1.25 (26 rows), with an Integer column.
    let sys = load(FAILS_AT_1_25, &Overrides::default());
    let all = master::run(&sys, &RunOptions::default()).unwrap();
    assert_eq!((all.rows, all.recording.time.len()), (26, 26));
    for n in [1, 7, 25, 26, 27, 101] {
        let part = keeping(&sys, Keep::Last(n));
        assert!(part.failure.is_some());
        assert_eq!(part.rows, 26);
        assert_eq!(part.recording.time.len(), n.min(26), "Last({n})");
        same_rows(&all.recording, &part.recording, &format!("Last({n})"));
    }
    // Without a [report], LastPeriod keeps every row.
    let part = keeping(&sys, Keep::LastPeriod);
    assert_eq!(part.recording.time.len(), 26);

    // A report period given in seconds (7.5 s: 150 rows and the one before), and one
    // that does not resolve (the 20 s fallback: 401 rows).
    for (period, rows) in [("7.5", 151), ("\"ArmPlant.dead_time\"", 401)] {
        let (_d, sys) = plant_with_signal(
            STEP_AT_20_S_WITH_REFERENCE,
            60.0,
            true,
            &format!(
                "[report]\ntracking = [{{ output = \"ArmPlant.y1\", reference = \"drive.r1\", label = \"joint 1\" }}, {{ output = \"ArmPlant.y2\", reference = \"drive.r2\", label = \"joint 2\" }}]\n\
                 controls = [\"drive.u1\", \"drive.u2\"]\nperiod = {period}"
            ),
        );
        let all = master::run(&sys, &RunOptions::default()).unwrap();
        let part = keeping(&sys, Keep::LastPeriod);
        assert_eq!(part.rows, 1201);
        assert_eq!(part.recording.time.len(), rows, "period {period}");
        same_rows(&all.recording, &part.recording, &format!("period {period}"));
        let p = all.period.unwrap_or(cosim::report::FALLBACK_PERIOD);
        let (ta, tp) = (
            cosim::report::error_table(&sys, &all.recording, p).unwrap(),
            cosim::report::error_table(&sys, &part.recording, p).unwrap(),
        );
        assert_eq!(ta.render(), tp.render(), "period {period}");
        assert_eq!((ta.from, ta.to, ta.full_period), (tp.from, tp.to, true));
        let (fa, fp) = (
            cosim::plot::run_figure(&sys, &all.recording, Some(p), false).unwrap(),
            cosim::plot::run_figure(&sys, &part.recording, Some(p), false).unwrap(),
        );
        assert_eq!(format!("{fa:?}"), format!("{fp:?}"), "period {period}");
    }
}
