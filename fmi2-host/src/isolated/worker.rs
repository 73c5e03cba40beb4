//! The worker process's side: open, instantiate, then answer requests until stdin closes.

use std::fs::File;
use std::io::BufReader;
use std::os::fd::FromRawFd;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use fmi2_types::ffi::fmi2Status;

use super::wire::{self, Fields, Frame, Malformed};
use super::{FOLDER_ENV, FOLDER_PREFIX};
use crate::archive::ArchiveLimits;
use crate::fmu::{Fmu, OpenOptions};
use crate::instance::co_simulation::StatusKind;
use crate::instance::{CallError, CallResult, Instance, StepStatus};
use crate::logger::{LogRecord, Logger};

type Out = Arc<Mutex<File>>;

/// Take the protocol's output off fd 1 (a duplicate keeps it) and point fd 1 at stderr,
/// so an FMU that prints cannot corrupt the frames.
fn protocol_output() -> std::io::Result<File> {
    // SAFETY: dup/dup2 on the process's own standard descriptors; no memory is involved.
    let fd = unsafe { libc::dup(1) };
    if fd < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: as above; fd 2 and fd 1 are open.
    if unsafe { libc::dup2(2, 1) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: `fd` is a fresh descriptor owned by nobody else.
    Ok(unsafe { File::from_raw_fd(fd) })
}

/// Remove the folder the master made for this worker (`$FMI2_WORKER_FOLDER`, where the
/// archive is unpacked): a master that was killed cannot. The main thread may still be
/// unpacking into it, so a removal that fails is tried again; once the folder is gone
/// nothing can be created in it (the extraction makes only folders below it).
fn remove_folder(folder: Option<&Path>) {
    let Some(folder) = folder else { return };
    // Only a folder a master made: the variable could name anything.
    let name = folder.file_name().and_then(|n| n.to_str());
    if !name.is_some_and(|n| n.starts_with(FOLDER_PREFIX)) {
        return;
    }
    for _ in 0..100 {
        match std::fs::remove_dir_all(folder) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                std::thread::sleep(Duration::from_millis(1));
            }
            _ => return,
        }
    }
}

/// Die with the master, and take the unpacked archive along: a thread of its own waits
/// on a pidfd for the master to exit (Linux 5.3), then removes the folder and kills this
/// process — also while the main thread is stuck in the FMU's code. Without pidfds the
/// death of the master's thread that started us sends SIGKILL (`PR_SET_PDEATHSIG`) and
/// the folder stays. If the master is already gone (it passes its pid in
/// `FMI2_WORKER_PARENT`), remove the folder and exit now.
fn die_with_parent(folder: Option<&Path>) {
    let master = std::env::var("FMI2_WORKER_PARENT")
        .ok()
        .and_then(|p| p.parse::<u32>().ok());
    #[cfg(target_os = "linux")]
    if !master.is_some_and(|pid| watch_master(pid, folder)) {
        // SAFETY: prctl with PR_SET_PDEATHSIG and a signal number has no memory effects.
        unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) };
    }
    // After the watch began: a master that dies later is seen by the watcher.
    if let Some(p) = master
        && std::os::unix::process::parent_id() != p
    {
        remove_folder(folder);
        std::process::exit(70);
    }
}

/// Start the thread that waits for process `master` to exit; false if there is no pidfd
/// (or no thread) for it.
#[cfg(target_os = "linux")]
fn watch_master(master: u32, folder: Option<&Path>) -> bool {
    use std::os::fd::{AsRawFd, OwnedFd};
    let Ok(pid) = libc::pid_t::try_from(master) else {
        return false;
    };
    // SAFETY: pidfd_open(pid, 0) takes no pointers; it returns a new close-on-exec
    // descriptor (so the FMU's child processes do not inherit it) or -1.
    let fd = unsafe { libc::syscall(libc::SYS_pidfd_open, pid, 0) };
    let Ok(fd) = i32::try_from(fd) else {
        return false;
    };
    if fd < 0 {
        return false;
    }
    // SAFETY: `fd` is a fresh descriptor owned by nobody else.
    let fd = unsafe { OwnedFd::from_raw_fd(fd) };
    let folder = folder.map(Path::to_path_buf);
    std::thread::Builder::new()
        .name("fmi2-worker-watch".into())
        .spawn(move || {
            let mut p = libc::pollfd {
                fd: fd.as_raw_fd(),
                events: libc::POLLIN,
                revents: 0,
            };
            // A pidfd is readable once its process has exited.
            loop {
                // SAFETY: one pollfd on this stack, for a descriptor this thread owns.
                if unsafe { libc::poll(&mut p, 1, -1) } > 0 {
                    break;
                }
                if std::io::Error::last_os_error().kind() != std::io::ErrorKind::Interrupted {
                    return; // cannot happen for a valid pollfd; then only stdin's EOF ends us
                }
            }
            remove_folder(folder.as_deref());
            // SAFETY: kill(2) of this process; no memory is involved.
            unsafe { libc::kill(libc::getpid(), libc::SIGKILL) };
        })
        .is_ok()
}

fn send(out: &Out, f: &mut Frame) -> std::io::Result<()> {
    let mut o = out.lock().unwrap_or_else(|e| e.into_inner());
    f.send(&mut *o)
}

/// The worker's main: serve one instance on stdin/stdout. Returns the exit status (0 when
/// stdin closed, 1 when the first request failed or the master broke the protocol).
///
/// The folder the master made for the archive is removed by the worker before it
/// returns (stdin also closes when the master dies, and then nobody else would) and when
/// it sees the master exit, and by the master after the worker is gone (a crash).
pub fn serve() -> i32 {
    let folder = std::env::var_os(FOLDER_ENV).map(PathBuf::from);
    die_with_parent(folder.as_deref());
    let code = serve_requests();
    remove_folder(folder.as_deref());
    code
}

fn serve_requests() -> i32 {
    let out: Out = match protocol_output() {
        Ok(f) => Arc::new(Mutex::new(f)),
        Err(e) => {
            eprintln!("fmi2-worker: {e}");
            return 1;
        }
    };
    let mut input = BufReader::with_capacity(1 << 16, std::io::stdin().lock());
    let mut buf = Vec::new();
    let mut reply = Frame::default();
    match wire::recv(&mut input, &mut buf) {
        Ok(true) => {}
        _ => return 1,
    }
    let (fmu, mut inst) = match instantiate(&buf, &out) {
        Ok(x) => x,
        Err(msg) => {
            reply.begin(wire::TAG_RESULT).u8(wire::OUT_FAILED).str(&msg);
            let _ = send(&out, &mut reply);
            return 1;
        }
    };
    reply.begin(wire::TAG_RESULT).u8(wire::OUT_STATUS).i32(0);
    if send(&out, &mut reply).is_err() {
        return 1;
    }
    let mut s = Scratch::default();
    let code = loop {
        match wire::recv(&mut input, &mut buf) {
            Ok(true) => {}
            Ok(false) => break 0,
            Err(_) => break 1,
        }
        if serve_one(&buf, &mut inst, &mut s, &mut reply).is_err() {
            eprintln!("fmi2-worker: malformed request");
            break 1;
        }
        if send(&out, &mut reply).is_err() {
            break 0;
        }
    };
    // fmi2FreeInstance (unless fmi2Fatal), then unload the library.
    drop(inst);
    drop(fmu);
    code
}

fn instantiate(b: &[u8], out: &Out) -> Result<(Fmu, Instance), String> {
    let bad = |_: Malformed| "malformed instantiate request".to_string();
    let mut r = Fields::new(b);
    if r.u8().map_err(bad)? != wire::OP_INSTANTIATE {
        return Err("the first request must be instantiate".into());
    }
    let path = PathBuf::from(r.str().map_err(bad)?);
    let n = r.count(4).map_err(bad)?;
    let mut preload = Vec::with_capacity(n);
    for _ in 0..n {
        preload.push(PathBuf::from(r.str().map_err(bad)?));
    }
    let max_entries = r.u64().map_err(bad)? as usize;
    let max_entry_size = r.u64().map_err(bad)?;
    let max_total_size = r.u64().map_err(bad)?;
    let temp = r.str().map_err(bad)?;
    let name = r.str().map_err(bad)?.to_string();
    let visible = r.u8().map_err(bad)? != 0;
    let logging_on = r.u8().map_err(bad)? != 0;
    let opts = OpenOptions {
        preload,
        limits: ArchiveLimits {
            max_entries,
            max_entry_size,
            max_total_size,
            temp_parent: (!temp.is_empty()).then(|| PathBuf::from(temp)),
        },
    };
    let fmu = Fmu::open(&path, &opts).map_err(|e| e.to_string())?;
    let out = Arc::clone(out);
    // Every message goes to the master at once (a crash right after it keeps it).
    let forward = move |rec: &LogRecord| {
        let mut f = Frame::default();
        f.begin(wire::TAG_LOG)
            .i32(rec.status.0)
            .str(&rec.instance)
            .str(&rec.category)
            .str(&rec.message);
        let _ = send(&out, &mut f);
    };
    let logger = Logger::with_forward(1, Some(Box::new(forward)));
    let inst = fmu
        .instantiate(&name, visible, logging_on, logger)
        .map_err(|e| e.to_string())?;
    Ok((fmu, inst))
}

/// Buffers reused across requests.
#[derive(Default)]
struct Scratch {
    vrs: Vec<u32>,
    r: Vec<f64>,
    i: Vec<i32>,
    s: Vec<String>,
}

/// Write a call's outcome (and nothing else yet) into `reply`.
fn outcome(reply: &mut Frame, r: CallResult<i32>) {
    reply.begin(wire::TAG_RESULT);
    match r {
        Ok(s) => reply.u8(wire::OUT_STATUS).i32(s),
        Err(e) => match e {
            CallError::Discard(_) => reply.u8(wire::OUT_STATUS).i32(2),
            CallError::Error(_) => reply.u8(wire::OUT_STATUS).i32(3),
            CallError::Fatal(_) => reply.u8(wire::OUT_STATUS).i32(4),
            CallError::Pending(_) => reply.u8(wire::OUT_STATUS).i32(5),
            CallError::Invalid(_, s) => reply.u8(wire::OUT_STATUS).i32(s),
            CallError::NotExported(_) => reply.u8(wire::OUT_NOT_EXPORTED),
            CallError::Refused(_, why) => reply.u8(wire::OUT_REFUSED).str(why),
            CallError::Crashed(..) => reply.u8(wire::OUT_REFUSED).str("nested worker"),
        },
    };
}

fn st(r: CallResult) -> CallResult<i32> {
    r.map(|s: fmi2Status| s.0)
}

fn serve_one(
    b: &[u8],
    inst: &mut Instance,
    s: &mut Scratch,
    reply: &mut Frame,
) -> Result<(), Malformed> {
    let mut r = Fields::new(b);
    let op = r.u8()?;
    match op {
        wire::OP_SETUP => {
            let tol = (r.u8()? != 0, r.f64()?);
            let start = r.f64()?;
            let stop = (r.u8()? != 0, r.f64()?);
            let res =
                inst.setup_experiment(tol.0.then_some(tol.1), start, stop.0.then_some(stop.1));
            outcome(reply, st(res));
        }
        wire::OP_ENTER_INIT => outcome(reply, st(inst.enter_initialization_mode())),
        wire::OP_EXIT_INIT => outcome(reply, st(inst.exit_initialization_mode())),
        wire::OP_TERMINATE => outcome(reply, st(inst.terminate())),
        wire::OP_RESET => outcome(reply, st(inst.reset())),
        wire::OP_GET_REAL => {
            r.vrs(&mut s.vrs)?;
            s.r.resize(s.vrs.len(), 0.0);
            let res = st(inst.get_real(&s.vrs, &mut s.r));
            let ok = res.is_ok();
            outcome(reply, res);
            if ok {
                for &x in &s.r {
                    reply.f64(x);
                }
            }
        }
        wire::OP_GET_INTEGER | wire::OP_GET_BOOLEAN => {
            r.vrs(&mut s.vrs)?;
            s.i.resize(s.vrs.len(), 0);
            let res = if op == wire::OP_GET_INTEGER {
                inst.get_integer(&s.vrs, &mut s.i)
            } else {
                inst.get_boolean(&s.vrs, &mut s.i)
            };
            let res = st(res);
            let ok = res.is_ok();
            outcome(reply, res);
            if ok {
                for &x in &s.i {
                    reply.i32(x);
                }
            }
        }
        wire::OP_GET_STRING => {
            r.vrs(&mut s.vrs)?;
            s.s.resize(s.vrs.len(), String::new());
            let res = st(inst.get_string(&s.vrs, &mut s.s));
            let ok = res.is_ok();
            outcome(reply, res);
            if ok {
                for x in &s.s {
                    reply.str(x);
                }
            }
        }
        wire::OP_SET_REAL => {
            r.vrs(&mut s.vrs)?;
            s.r.clear();
            for _ in 0..s.vrs.len() {
                s.r.push(r.f64()?);
            }
            outcome(reply, st(inst.set_real(&s.vrs, &s.r)));
        }
        wire::OP_SET_INTEGER | wire::OP_SET_BOOLEAN => {
            r.vrs(&mut s.vrs)?;
            s.i.clear();
            for _ in 0..s.vrs.len() {
                s.i.push(r.i32()?);
            }
            let res = if op == wire::OP_SET_INTEGER {
                inst.set_integer(&s.vrs, &s.i)
            } else {
                inst.set_boolean(&s.vrs, &s.i)
            };
            outcome(reply, st(res));
        }
        wire::OP_SET_STRING => {
            r.vrs(&mut s.vrs)?;
            let mut v = Vec::with_capacity(s.vrs.len());
            for _ in 0..s.vrs.len() {
                v.push(r.str()?);
            }
            outcome(reply, st(inst.set_string(&s.vrs, &v)));
        }
        wire::OP_DO_STEP => {
            let (t, h, prior) = (r.f64()?, r.f64()?, r.u8()? != 0);
            let res = inst.do_step(t, h, prior).map(|s| match s {
                StepStatus::Ok => 0,
                StepStatus::Warning => 1,
                StepStatus::Discard => 2,
                StepStatus::Pending => 5,
            });
            outcome(reply, res);
        }
        wire::OP_GET_REAL_STATUS => {
            let kind = match r.u8()? {
                0 => StatusKind::DoStepStatus,
                1 => StatusKind::PendingStatus,
                2 => StatusKind::LastSuccessfulTime,
                3 => StatusKind::Terminated,
                _ => return Err(Malformed),
            };
            match inst.get_real_status(kind) {
                Ok(x) => {
                    outcome(reply, Ok(0));
                    reply.f64(x);
                }
                Err(e) => outcome(reply, Err(e)),
            }
        }
        _ => return Err(Malformed),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The worker removes the folder `$FMI2_WORKER_FOLDER` names only when it is named as
    /// the master names its workers' folders.
    #[test]
    fn only_a_workers_folder_is_removed() {
        let parent = tempfile::tempdir().unwrap();
        let other = parent.path().join("data");
        let ours = parent.path().join(format!("{FOLDER_PREFIX}abc"));
        for d in [&other, &ours] {
            std::fs::create_dir_all(d.join("binaries")).unwrap();
            std::fs::write(d.join("binaries/x"), b"x").unwrap();
        }
        remove_folder(Some(&other));
        remove_folder(Some(&ours));
        remove_folder(None);
        assert!(other.join("binaries/x").is_file());
        assert!(!ours.exists());
    }
}
