//! An FMU instance in a child process: the foreign code cannot crash, corrupt or hang
//! the master's memory; a crash becomes an error naming the signal or exit status.
//!
//! The worker is the `fmi2-worker` binary of this crate ([`worker::serve`]): it opens the
//! FMU ([`crate::Fmu::open`], same preload list and archive limits), instantiates it and
//! serves the FMI calls of one instance over its stdin/stdout in the frames of [`wire`]
//! (one request, then the FMU's log messages as they happen, then the result). The FMU's
//! own writes to stdout go to stderr, so they cannot corrupt the protocol. The worker
//! exits when its stdin closes (the master dropped the instance or died) and, on Linux,
//! kills itself when the master exits, also in the middle of the FMU's code (a thread
//! waits on a pidfd of the master; without pidfds, `PR_SET_PDEATHSIG` kills it when the
//! master's thread that started it dies). It runs in its own process group, so a Ctrl-C
//! in the terminal reaches only the master, which then terminates every instance cleanly.
//!
//! [`Instance`] has the methods of [`crate::Instance`] a master calls, with the same
//! results. The archive is unpacked into a folder the master makes (`fmi2-worker-*`) and
//! removes after the worker is gone, also after a crash; the worker removes it too when
//! it ends or sees the master exit, so a master that is killed leaves nothing behind.

use std::path::{Path, PathBuf};

pub mod client;
pub mod wire;
pub mod worker;

pub use client::{Instance, SpawnError, SpawnOptions};

/// The environment variable naming the worker binary (overrides the search next to the
/// current executable).
pub const WORKER_ENV: &str = "FMI2_WORKER";

/// The worker binary's file name.
pub const WORKER_NAME: &str = "fmi2-worker";

/// The environment variable in which the master gives its worker the folder it made for
/// the archive, so that the worker can remove it when the master is killed (given at
/// spawn, before any request, so a master killed at once is covered too).
const FOLDER_ENV: &str = "FMI2_WORKER_FOLDER";

/// How the names of the folders the master makes for its workers begin; a worker removes
/// only a folder named so.
const FOLDER_PREFIX: &str = "fmi2-worker-";

/// How a worker process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Death {
    /// Killed by this signal number.
    Signal(i32),
    /// Exited with this status.
    Exit(i32),
    /// Sent something that is not a frame of the protocol (it was killed).
    Garbled,
}

impl std::fmt::Display for Death {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Death::Signal(s) => match signal_name(s) {
                Some((name, what)) => write!(f, "was killed by {name} ({what})"),
                None => write!(f, "was killed by signal {s}"),
            },
            Death::Exit(c) => write!(f, "exited with status {c}"),
            Death::Garbled => write!(f, "broke the protocol (it was killed)"),
        }
    }
}

/// The name and meaning of the common fatal signals.
pub fn signal_name(sig: i32) -> Option<(&'static str, &'static str)> {
    Some(match sig {
        libc::SIGSEGV => ("SIGSEGV", "segmentation fault"),
        libc::SIGABRT => ("SIGABRT", "abort"),
        libc::SIGBUS => ("SIGBUS", "bus error"),
        libc::SIGFPE => ("SIGFPE", "arithmetic exception"),
        libc::SIGILL => ("SIGILL", "illegal instruction"),
        libc::SIGTRAP => ("SIGTRAP", "trap"),
        libc::SIGSYS => ("SIGSYS", "bad system call"),
        libc::SIGKILL => ("SIGKILL", "killed"),
        libc::SIGTERM => ("SIGTERM", "terminated"),
        libc::SIGINT => ("SIGINT", "interrupted"),
        libc::SIGHUP => ("SIGHUP", "hangup"),
        libc::SIGPIPE => ("SIGPIPE", "broken pipe"),
        libc::SIGXCPU => ("SIGXCPU", "CPU time limit"),
        _ => return None,
    })
}

/// The worker binary: `$FMI2_WORKER`, else `fmi2-worker` next to the current executable
/// or, for test and bench binaries in `target/<profile>/deps/`, one folder up.
pub fn find_worker() -> Result<PathBuf, SpawnError> {
    if let Some(p) = std::env::var_os(WORKER_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(SpawnError::NoWorker(format!(
                "{WORKER_ENV}={} is not a file",
                p.display()
            )))
        };
    }
    let exe = std::env::current_exe()
        .map_err(|e| SpawnError::NoWorker(format!("cannot locate the current executable: {e}")))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let mut tried = vec![dir.join(WORKER_NAME)];
    if dir.file_name().is_some_and(|n| n == "deps")
        && let Some(up) = dir.parent()
    {
        tried.push(up.join(WORKER_NAME));
    }
    if let Some(p) = tried.iter().find(|p| p.is_file()) {
        return Ok(p.clone());
    }
    Err(SpawnError::NoWorker(format!(
        "{} not found (looked at {}); build it with `cargo build --release -p fmi2-host --bin {WORKER_NAME}` or set {WORKER_ENV}",
        WORKER_NAME,
        tried
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )))
}
