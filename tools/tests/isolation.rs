//! Crashes, interrupts and kills of the master, through the binary (`prc-fmu run`, the
//! same `cosim::cli::run` as `cosim run`), on ArmPlant and the FaultInjector test FMU
//! packaged into a temporary directory (the packaging build also makes the isolation
//! worker `target/release/fmi2-worker`, passed as `FMI2_WORKER`).
//!
//! The loop system: `ArmPlant.y1 -> F.u`, `F.y -> ArmPlant.u1`, recording
//! `ArmPlant.y1, F.y, F.steps`: row k has t = k·0.05, `F.steps` = k and `F.y` = the
//! previous row's `ArmPlant.y1` (a unit delay), so every row can be checked on its own
//! and against the one before.
//!
//! Every run gets a temporary folder of its own (`TMPDIR`, inside the test's folder), so
//! that a master killed on purpose leaves nothing in the system's, and the tests check
//! what each outcome leaves there.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use fmi2_testkit::process::gone;
use prc_fmu::package;

mod common;
use common::fmu_dir;

const SIGSEGV: i32 = 11;
const SIGABRT: i32 = 6;

fn worker() -> PathBuf {
    fmu_dir();
    package::target_dir(&package::workspace_root())
        .join("release")
        .join("fmi2-worker")
}

/// The long runs share the two cores: one at a time.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static M: Mutex<()> = Mutex::new(());
    M.lock().unwrap_or_else(|e| e.into_inner())
}

/// The loop system; `f_params` are FaultInjector parameters (TOML inline-table body).
fn loop_system(dir: &Path, stop: f64, isolate: bool, f_params: &str) -> PathBuf {
    let fmus = fmu_dir();
    let text = format!(
        "stop = {stop:?}\nstep = 0.05\nconnections = [\"ArmPlant.y1 -> F.u\", \"F.y -> ArmPlant.u1\"]\n\
         record = [\"ArmPlant.y1\", \"F.y\", \"F.steps\"]\n\
         [[components]]\nname = \"ArmPlant\"\nfmu = \"{}\"\n\
         [[components]]\nname = \"F\"\nfmu = \"{}\"\nisolate = {isolate}\nparameters = {{ {f_params} }}\n",
        fmus.join("ArmPlant.fmu").display(),
        fmus.join("FaultInjector.fmu").display()
    );
    let p = dir.join("loop.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The temporary folder of the runs of a test in the folder `dir`.
fn tmp(dir: &Path) -> PathBuf {
    dir.join("tmp")
}

/// `prc-fmu run` with `TMPDIR` = `tmp(dir)`.
fn command(dir: &Path, system: &Path, out: &Path, extra: &[&str]) -> Command {
    std::fs::create_dir_all(tmp(dir)).unwrap();
    let mut c = Command::new(env!("CARGO_BIN_EXE_prc-fmu"));
    c.arg("run")
        .arg(system)
        .arg("--out")
        .arg(out)
        .args(extra)
        .env("FMI2_WORKER", worker())
        .env("TMPDIR", tmp(dir))
        .env_remove("RUST_LOG");
    c
}

fn run(dir: &Path, system: &Path, out: &Path, extra: &[&str]) -> Output {
    command(dir, system, out, extra).output().unwrap()
}

/// What the runs left in `tmp(dir)`: the names without their random suffix, sorted
/// (`fmu` for an unpacked archive, `fmi2-worker` for a worker's folder).
fn left_behind(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(tmp(dir))
        .unwrap()
        .map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.rsplit_once('-')
                .map_or(name.clone(), |(p, _)| p.to_string())
        })
        .collect();
    names.sort();
    names
}

/// Check the CSV rows (all complete lines; a cut last line is allowed with `cut_ok`) and
/// return the last time.
fn check_rows(csv: &Path, cut_ok: bool) -> (usize, f64) {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
    assert_eq!(lines[0], "time,ArmPlant.y1,F.y,F.steps\n");
    if let Some(last) = lines.last()
        && !last.ends_with('\n')
    {
        assert!(cut_ok, "the last line is not complete: {last:?}");
        lines.pop();
    }
    let mut prev_y1 = 0.0;
    let mut last_t = f64::NAN;
    for (k, l) in lines[1..].iter().enumerate() {
        let f: Vec<f64> = l
            .trim_end()
            .split(',')
            .map(|x| x.parse().unwrap_or_else(|_| panic!("row {k}: {l:?}")))
            .collect();
        assert_eq!(f.len(), 4, "row {k}: {l:?}");
        assert_eq!(f[0], k as f64 * 0.05, "row {k}: {l:?}");
        assert_eq!(f[3], k as f64, "row {k}: {l:?}");
        assert_eq!(f[2], if k == 0 { 0.0 } else { prev_y1 }, "row {k}: {l:?}");
        prev_y1 = f[1];
        last_t = f[0];
    }
    (lines.len() - 1, last_t)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn an_isolated_crash_is_an_error_naming_the_signal_and_the_time() {
    let _g = serial();
    for (kind, how) in [
        (1, "was killed by SIGSEGV (segmentation fault)"),
        (2, "was killed by SIGABRT (abort)"),
        (3, "exited with status 3"),
    ] {
        let d = tempfile::tempdir().unwrap();
        let params = format!("crash_at_step = 26, crash_kind = {kind}");
        let sys = loop_system(d.path(), 5.0, true, &params);
        let out = d.path().join("r");
        let o = run(d.path(), &sys, &out, &["-v", "--fmu-logging"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!(
                "error: F crashed at t = 1.25: its isolated process {how} during fmi2DoStep"
            )),
            "{err}"
        );
        // Every row until the crash: t = 0 … 1.25.
        assert_eq!(check_rows(&out.with_extension("csv"), false), (26, 1.25));
        assert!(out.with_extension("png").is_file());
        // The other component was terminated and freed, the crashed one was not called.
        assert!(
            err.contains("[ArmPlant] info: terminated at t = 1.3"),
            "{err}"
        );
        assert!(err.contains("[ArmPlant] info: fmi2FreeInstance"), "{err}");
        assert!(!err.contains("[F] info: terminated"), "{err}");
        // The crashed worker's folder is removed by the master.
        assert_eq!(left_behind(d.path()), [] as [&str; 0]);
    }
}

#[test]
fn isolated_results_equal_the_in_process_ones_bit_for_bit() {
    let _g = serial();
    let d = tempfile::tempdir().unwrap();
    let sys = loop_system(d.path(), 20.0, false, "");
    let a = run(d.path(), &sys, &d.path().join("local"), &[]);
    assert!(a.status.success(), "{}", stderr(&a));
    let b = run(d.path(), &sys, &d.path().join("isolated"), &["--isolate"]);
    assert!(b.status.success(), "{}", stderr(&b));
    let ca = std::fs::read(d.path().join("local.csv")).unwrap();
    assert_eq!(ca, std::fs::read(d.path().join("isolated.csv")).unwrap());
    assert_eq!(check_rows(&d.path().join("local.csv"), false), (401, 20.0));
    assert_eq!(left_behind(d.path()), [] as [&str; 0]);
}

#[test]
fn the_same_crash_not_isolated_kills_the_master_and_loses_rows() {
    let _g = serial();
    for (kind, signal, code) in [
        (1, Some(SIGSEGV), None),
        (2, Some(SIGABRT), None),
        (3, None, Some(3)),
    ] {
        let d = tempfile::tempdir().unwrap();
        let params = format!("crash_at_step = 26, crash_kind = {kind}");
        let sys = loop_system(d.path(), 5.0, false, &params);
        let out = d.path().join("r");
        let o = run(d.path(), &sys, &out, &[]);
        let err = stderr(&o);
        assert_eq!(
            (o.status.signal(), o.status.code()),
            (signal, code),
            "{err}"
        );
        // What is lost: no error message, no termination of the other FMU, no PNG, the
        // rows not yet handed to the CSV writer (up to a quarter second: here all), and
        // the removal of both unpacked archives.
        assert!(!err.contains("crashed"), "{err}");
        assert!(!out.with_extension("png").exists());
        let (rows, _) = check_rows(&out.with_extension("csv"), true);
        assert!(rows < 26, "{rows}");
        assert_eq!(left_behind(d.path()), ["fmu", "fmu"]);
    }
}

#[test]
fn a_missing_worker_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let sys = loop_system(d.path(), 1.0, true, "");
    let o = command(d.path(), &sys, &d.path().join("r"), &[])
        .env("FMI2_WORKER", d.path().join("nope"))
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot isolate the FMU: FMI2_WORKER="),
        "{err}"
    );
    assert_eq!(left_behind(d.path()), [] as [&str; 0]);
}

/// The direct children of `pid` (its worker processes).
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

/// Wait until the CSV has at least `rows` complete rows; return its last time then.
fn wait_rows(child: &mut Child, csv: &Path, rows: usize) -> f64 {
    let until = Instant::now() + Duration::from_secs(60);
    loop {
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        let text = std::fs::read_to_string(csv).unwrap_or_default();
        let complete = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
        if complete.lines().count() > rows {
            let last = complete.lines().last().unwrap();
            return last.split(',').next().unwrap().parse().unwrap();
        }
        assert!(Instant::now() < until, "no rows after 60 s");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(pid: i64, sig: &str) {
    let s = Command::new("kill")
        .args([sig, "--", &pid.to_string()])
        .status()
        .unwrap();
    assert!(s.success());
}

/// SIGINT to the process group (what Ctrl-C in a terminal does) or SIGTERM to the
/// master: exit 130, the message names the time, the CSV is complete up to it, the plot
/// is written, no FMU error, the isolated worker is gone and nothing is left behind.
fn interrupted(sig: &str, to_group: bool) {
    let _g = serial();
    let d = tempfile::tempdir().unwrap();
    let sys = loop_system(d.path(), 1e5, true, "");
    let out = d.path().join("r");
    let mut cmd = command(d.path(), &sys, &out, &[]);
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    if to_group {
        cmd.process_group(0);
    }
    let mut child = cmd.spawn().unwrap();
    let pid = child.id();
    wait_rows(&mut child, &out.with_extension("csv"), 2000);
    let workers = children(pid);
    assert_eq!(workers.len(), 1, "{workers:?}");
    signal(
        if to_group {
            -i64::from(pid)
        } else {
            i64::from(pid)
        },
        sig,
    );
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    let t: f64 = err
        .split("interrupted at t = ")
        .nth(1)
        .and_then(|r| r.split(':').next())
        .unwrap_or_else(|| panic!("{err}"))
        .parse()
        .unwrap();
    let (rows, last) = check_rows(&out.with_extension("csv"), false);
    assert_eq!(last, t, "{err}");
    assert!(rows > 2000);
    assert!(out.with_extension("png").is_file());
    assert!(!err.contains("error") && !err.contains("warning"), "{err}");
    assert!(gone(workers[0], Duration::from_secs(2)));
    assert_eq!(left_behind(d.path()), [] as [&str; 0]);
}

#[test]
fn sigint_to_the_group_stops_cleanly_with_every_row() {
    interrupted("-INT", true);
}

#[test]
fn sigterm_stops_cleanly_with_every_row() {
    interrupted("-TERM", false);
}

/// SIGKILL: no handler runs. Every complete line of the CSV is intact, at most about a
/// second of the run is missing, and the isolated worker dies with the master, removing
/// its unpacked archive; the master's own (of the component in its process) stays.
#[test]
fn sigkill_keeps_every_complete_line_and_kills_the_worker() {
    let _g = serial();
    for isolate in [false, true] {
        let d = tempfile::tempdir().unwrap();
        let sys = loop_system(d.path(), 1e5, isolate, "");
        let out = d.path().join("r");
        let csv = out.with_extension("csv");
        let mut cmd = command(d.path(), &sys, &out, &[]);
        let mut child = cmd
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let pid = child.id();
        let t1 = wait_rows(&mut child, &csv, 1000);
        let w1 = Instant::now();
        std::thread::sleep(Duration::from_millis(500));
        let t2 = wait_rows(&mut child, &csv, 1000);
        let speed = (t2 - t1) / w1.elapsed().as_secs_f64();
        let workers = children(pid);
        std::thread::sleep(Duration::from_millis(1500));
        let w_kill = w1.elapsed().as_secs_f64();
        child.kill().unwrap();
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(9));
        let (_, last) = check_rows(&csv, true);
        // The run went on at about `speed` until the kill; allow 1 s of it missing, and
        // a factor of 2 for the speed varying on a shared machine.
        let expected = t1 + speed * w_kill;
        assert!(
            last >= t1 + 0.5 * speed * (w_kill - 1.0),
            "last row t = {last}, expected about {expected} (speed {speed} s/s)"
        );
        if isolate {
            assert_eq!(workers.len(), 1);
            assert!(
                gone(workers[0], Duration::from_secs(2)),
                "the worker outlived the master"
            );
            // The worker's folder is gone; what is left is the master's own unpacked
            // ArmPlant (the isolated component's archive is unpacked by its worker only).
            assert_eq!(left_behind(d.path()), ["fmu"]);
        } else {
            assert_eq!(left_behind(d.path()), ["fmu", "fmu"]);
        }
    }
}
