//! What an isolated instance leaves in the temporary folder: nothing, whether the master
//! drops it, its worker crashes, or the master itself is killed (then the worker, which
//! dies with the master, removes the unpacked archive). The FMU is the Feedthrough
//! description with the hostile test library as its binary: enough to open and
//! instantiate it in the `fmi2-worker` of this build.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use fmi2_host::archive::ArchiveLimits;
use fmi2_host::isolated::{Death, Instance, SpawnOptions};
use fmi2_host::{CallError, Logger};
use fmi2_testkit::process::gone;

mod support;
use support::{E, MD, Sandbox, hostile_so, zip_bytes};

fn fmu(sb: &Sandbox) -> PathBuf {
    let so = std::fs::read(hostile_so()).expect("the hostile library");
    sb.write(
        "Feedthrough.fmu",
        &zip_bytes(&[
            ("modelDescription.xml", E::File(MD.as_bytes())),
            ("binaries/linux64/Feedthrough.so", E::File(&so)),
        ]),
    )
}

fn spawn(fmu: &Path, name: &str, temp_parent: &Path) -> Instance {
    let opts = SpawnOptions {
        worker: Some(PathBuf::from(env!("CARGO_BIN_EXE_fmi2-worker"))),
        limits: ArchiveLimits {
            temp_parent: Some(temp_parent.to_path_buf()),
            ..ArchiveLimits::default()
        },
        ..SpawnOptions::default()
    };
    match Instance::spawn(fmu, name, false, false, Logger::new(), &opts) {
        Ok(i) => i,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn a_dropped_instance_leaves_nothing() {
    let sb = Sandbox::new();
    let inst = spawn(&fmu(&sb), "plain", &sb.temp_parent());
    // The master's folder holds the worker's extraction while the instance lives.
    let left = sb.leftovers();
    assert_eq!(left.len(), 1, "{left:?}");
    assert!(
        left[0]
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with("fmi2-worker-"))
    );
    drop(inst);
    assert!(sb.leftovers().is_empty(), "{:?}", sb.leftovers());
}

#[test]
fn a_killed_worker_leaves_nothing() {
    let sb = Sandbox::new();
    let mut inst = spawn(&fmu(&sb), "plain", &sb.temp_parent());
    let pid = inst.pid();
    // SIGKILL: the worker cannot remove anything; the master does.
    let st = Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status();
    assert!(st.expect("kill").success());
    assert!(gone(pid, Duration::from_secs(5)));
    let mut x = [0.0];
    assert_eq!(
        inst.get_real(&[0], &mut x),
        Err(CallError::Crashed("fmi2GetReal", Death::Signal(9)))
    );
    drop(inst);
    assert!(sb.leftovers().is_empty(), "{:?}", sb.leftovers());
}

/// Set when this test binary runs as the master of a `killed_master` test: the FMU's
/// instance name, the FMU, the temporary folder's parent and the file to write the
/// worker's pid to, one a line (a file: the test harness may capture the master's output).
const MASTER_ENV: &str = "FMI2_HOST_TEST_MASTER";

/// The master: start the worker, say so, then wait to be killed — in `fmi2DoStep` for the
/// instance `hang` (whose step never ends), else asleep.
fn master(args: &str) -> ! {
    let [name, fmu, parent, pid_file] = args.lines().collect::<Vec<_>>()[..] else {
        panic!("{MASTER_ENV}: {args:?}")
    };
    let mut inst = spawn(Path::new(fmu), name, Path::new(parent));
    let part = format!("{pid_file}.part");
    std::fs::write(&part, inst.pid().to_string()).expect("write the pid");
    std::fs::rename(&part, pid_file).expect("rename the pid file");
    if name == "hang" {
        let r = inst.do_step(0.0, 1.0, true);
        panic!("the hanging step returned {r:?}");
    }
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// Run this test binary's `test` as the master of an instance `name`, SIGKILL it once
/// its worker runs, and check that the worker died with it and removed the archive.
fn killed_master(test: &str, name: &str) {
    if let Ok(args) = std::env::var(MASTER_ENV) {
        master(&args);
    }
    let sb = Sandbox::new();
    let fmu = fmu(&sb);
    let pid_file = sb.dir.path().join("worker.pid");
    let mut master = Command::new(std::env::current_exe().expect("this test binary"))
        .args(["--exact", test, "--test-threads=1"])
        .env(
            MASTER_ENV,
            format!(
                "{name}\n{}\n{}\n{}",
                fmu.display(),
                sb.temp_parent().display(),
                pid_file.display()
            ),
        )
        .stdout(Stdio::null())
        .spawn()
        .expect("the master");
    let until = Instant::now() + Duration::from_secs(30);
    let worker: u32 = loop {
        if let Ok(p) = std::fs::read_to_string(&pid_file) {
            break p.parse().expect("a pid");
        }
        let ended = master.try_wait().expect("the master's status");
        if ended.is_some() || Instant::now() > until {
            let _ = master.kill();
            let _ = master.wait();
            panic!("the master did not start a worker ({ended:?})");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(sb.leftovers().len(), 1, "{:?}", sb.leftovers());
    if name == "hang" {
        // Until the worker is in the endless step (the master's request is sent).
        std::thread::sleep(Duration::from_millis(200));
    }
    // SIGKILL: the master removes nothing, its worker must.
    master.kill().expect("kill the master");
    master.wait().expect("reap the master");
    assert!(
        gone(worker, Duration::from_secs(5)),
        "the worker outlived the master"
    );
    assert!(sb.leftovers().is_empty(), "left: {:?}", sb.leftovers());
}

#[test]
fn the_worker_of_a_killed_master_removes_the_unpacked_archive() {
    killed_master(
        "the_worker_of_a_killed_master_removes_the_unpacked_archive",
        "plain",
    );
}

#[test]
fn a_worker_stuck_in_the_fmu_also_dies_with_the_master_and_removes_it() {
    killed_master(
        "a_worker_stuck_in_the_fmu_also_dies_with_the_master_and_removes_it",
        "hang",
    );
}
