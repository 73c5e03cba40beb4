//! The master's side: an instance whose FMU runs in a worker process.

use std::io::BufReader;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use fmi2_types::ffi::fmi2Status;

use super::Death;
use super::wire::{self, Fields, Frame};
use crate::archive::ArchiveLimits;
use crate::instance::co_simulation::StatusKind;
use crate::instance::common::same_len;
use crate::instance::{CallError, CallResult, StepStatus, status_result};
use crate::logger::{LogRecord, Logger};

/// Why no isolated instance was made.
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// The worker binary was not found.
    #[error("cannot isolate the FMU: {0}")]
    NoWorker(String),
    /// The worker could not be started or its pipes failed.
    #[error("cannot start the worker {0}: {1}")]
    Start(PathBuf, std::io::Error),
    /// Opening the FMU or fmi2Instantiate failed in the worker.
    #[error("{0}")]
    Open(String),
    /// The worker died before it answered.
    #[error("the worker process {0} while opening the FMU")]
    Died(Death),
}

/// How to open the FMU in the worker.
#[derive(Clone, Debug, Default)]
pub struct SpawnOptions {
    /// The worker binary (default: [`super::find_worker`]).
    pub worker: Option<PathBuf>,
    /// Libraries the worker loads with RTLD_GLOBAL before the FMU.
    pub preload: Vec<PathBuf>,
    /// Bounds on the archive (the worker unpacks it; `temp_parent` is replaced by a
    /// folder this instance owns and removes, also after a crash).
    pub limits: ArchiveLimits,
}

/// An FMU instance in a worker process, with the methods of [`crate::Instance`] that a
/// master calls. A crashed worker turns the call into [`CallError::Crashed`]; after that
/// (and after fmi2Fatal) every call is refused.
pub struct Instance {
    name: String,
    child: Child,
    tx: Option<ChildStdin>,
    rx: BufReader<ChildStdout>,
    req: Frame,
    buf: Vec<u8>,
    fatal: bool,
    death: Option<Death>,
    logger: Logger,
    // Removed after the worker is gone (field order: dropped last).
    _temp: tempfile::TempDir,
}

/// Reasons the host layer gives for refusing a call (matched to keep `&'static str`).
const REASONS: &[&str] = &[
    "the FMU returned a NULL string",
    "a string contains a NUL byte",
    "a category contains a NUL byte",
    "value references and values differ in length",
    "the instance returned fmi2Fatal before",
    "the FMU returned a NULL state",
];

impl Instance {
    /// Start a worker, open `fmu` in it and instantiate `name`; `logger` receives the
    /// instance's messages (relayed by the worker as they happen).
    pub fn spawn(
        fmu: &Path,
        name: &str,
        visible: bool,
        logging_on: bool,
        logger: Logger,
        opts: &SpawnOptions,
    ) -> Result<Instance, SpawnError> {
        let worker = match &opts.worker {
            Some(w) => w.clone(),
            None => super::find_worker()?,
        };
        let temp_parent = opts
            .limits
            .temp_parent
            .clone()
            .unwrap_or_else(std::env::temp_dir);
        let temp = tempfile::Builder::new()
            .prefix(super::FOLDER_PREFIX)
            .tempdir_in(&temp_parent)
            .map_err(|e| SpawnError::Start(temp_parent.clone(), e))?;
        let mut child = Command::new(&worker)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .env("FMI2_WORKER_PARENT", std::process::id().to_string())
            .env(super::FOLDER_ENV, temp.path())
            // Its own process group: a terminal's Ctrl-C goes to the master only.
            .process_group(0)
            .spawn()
            .map_err(|e| SpawnError::Start(worker.clone(), e))?;
        let (Some(tx), Some(rx)) = (child.stdin.take(), child.stdout.take()) else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(SpawnError::Start(
                worker,
                std::io::Error::other("no pipes to the worker"),
            ));
        };
        let mut inst = Instance {
            name: name.to_string(),
            child,
            tx: Some(tx),
            rx: BufReader::with_capacity(1 << 16, rx),
            req: Frame::default(),
            buf: Vec::new(),
            fatal: false,
            death: None,
            logger,
            _temp: temp,
        };
        let abs = std::path::absolute(fmu).unwrap_or_else(|_| fmu.to_path_buf());
        inst.req
            .begin(wire::OP_INSTANTIATE)
            .str(&abs.to_string_lossy())
            .u32(opts.preload.len() as u32);
        for p in &opts.preload {
            let p = std::path::absolute(p).unwrap_or_else(|_| p.clone());
            inst.req.str(&p.to_string_lossy());
        }
        let dir = inst._temp.path().to_string_lossy().into_owned();
        inst.req
            .u64(opts.limits.max_entries as u64)
            .u64(opts.limits.max_entry_size)
            .u64(opts.limits.max_total_size)
            .str(&dir)
            .str(name)
            .u8(u8::from(visible))
            .u8(u8::from(logging_on));
        match inst.roundtrip("fmi2Instantiate") {
            Ok(()) => {}
            Err(CallError::Crashed(_, d)) => return Err(SpawnError::Died(d)),
            Err(e) => return Err(SpawnError::Open(e.to_string())),
        }
        let mut r = Fields::new(&inst.buf[1..]);
        match r.u8() {
            Ok(wire::OUT_STATUS) => Ok(inst),
            Ok(wire::OUT_FAILED) => Err(SpawnError::Open(
                r.str().unwrap_or("(no message)").to_string(),
            )),
            _ => Err(SpawnError::Died(Death::Garbled)),
        }
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the instance logged (relayed from the worker).
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// Whether the instance returned `fmi2Fatal` or its worker died (no call is made).
    pub fn is_fatal(&self) -> bool {
        self.fatal || self.death.is_some()
    }

    /// How the worker died, if it did.
    pub fn death(&self) -> Option<Death> {
        self.death
    }

    /// The worker's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Send the request in `req` and read frames until its result (log frames go to the
    /// logger); the result's body is left in `buf`.
    fn roundtrip(&mut self, f: &'static str) -> CallResult<()> {
        if let Some(d) = self.death {
            return Err(CallError::Crashed(f, d));
        }
        if self.fatal {
            return Err(CallError::Refused(
                f,
                "the instance returned fmi2Fatal before",
            ));
        }
        let sent = match &mut self.tx {
            Some(tx) => self.req.send(tx),
            None => Err(std::io::Error::other("closed")),
        };
        if sent.is_err() {
            return Err(self.died(f, false));
        }
        loop {
            match wire::recv(&mut self.rx, &mut self.buf) {
                Ok(true) => {}
                Ok(false) => return Err(self.died(f, false)),
                Err(_) => return Err(self.died(f, true)),
            }
            match self.buf[0] {
                wire::TAG_RESULT => return Ok(()),
                wire::TAG_LOG => match log_record(&self.buf[1..]) {
                    Ok(rec) => self.logger.push(rec),
                    Err(_) => return Err(self.died(f, true)),
                },
                _ => return Err(self.died(f, true)),
            }
        }
    }

    /// The worker is gone (or garbled): reap it and remember how it ended.
    fn died(&mut self, f: &'static str, garbled: bool) -> CallError {
        self.tx = None;
        let d = if garbled {
            let _ = self.child.kill();
            let _ = self.child.wait();
            Death::Garbled
        } else {
            death_of(reap(&mut self.child, Duration::from_secs(2)))
        };
        self.death = Some(d);
        CallError::Crashed(f, d)
    }

    /// The outcome of the result in `buf`, and where the fields after it start.
    fn outcome(&mut self, f: &'static str) -> CallResult<(fmi2Status, usize)> {
        enum O {
            Status(i32),
            NotExported,
            Refused(&'static str),
            Bad,
        }
        let o = {
            let mut r = Fields::new(&self.buf[1..]);
            match r.u8() {
                Ok(wire::OUT_STATUS) => r.i32().map_or(O::Bad, O::Status),
                Ok(wire::OUT_NOT_EXPORTED) => O::NotExported,
                Ok(wire::OUT_REFUSED) => {
                    let why = r.str().unwrap_or("");
                    O::Refused(
                        REASONS
                            .iter()
                            .copied()
                            .find(|r| *r == why)
                            .unwrap_or("the worker's host layer refused the call"),
                    )
                }
                _ => O::Bad,
            }
        };
        match o {
            O::Status(s) => Ok((self.check(f, fmi2Status(s))?, 1 + 1 + 4)),
            O::NotExported => Err(CallError::NotExported(f)),
            O::Refused(why) => Err(CallError::Refused(f, why)),
            O::Bad => Err(self.died(f, true)),
        }
    }

    /// Turn a status into a result, as [`crate::Instance`] does; remember fmi2Fatal.
    fn check(&mut self, f: &'static str, s: fmi2Status) -> CallResult {
        let (result, fatal) = status_result(f, s);
        self.fatal |= fatal;
        result
    }

    fn simple(&mut self, op: u8, f: &'static str) -> CallResult {
        self.req.begin(op);
        self.roundtrip(f)?;
        self.outcome(f).map(|(s, _)| s)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> CallResult {
        const F: &str = "fmi2SetupExperiment";
        self.req
            .begin(wire::OP_SETUP)
            .u8(u8::from(tolerance.is_some()))
            .f64(tolerance.unwrap_or(0.0))
            .f64(start)
            .u8(u8::from(stop.is_some()))
            .f64(stop.unwrap_or(0.0));
        self.roundtrip(F)?;
        self.outcome(F).map(|(s, _)| s)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.simple(wire::OP_ENTER_INIT, "fmi2EnterInitializationMode")
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.simple(wire::OP_EXIT_INIT, "fmi2ExitInitializationMode")
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        self.simple(wire::OP_TERMINATE, "fmi2Terminate")
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> CallResult {
        self.simple(wire::OP_RESET, "fmi2Reset")
    }

    /// `fmi2DoStep`; Discard and Pending are values, as in [`crate::Instance::do_step`].
    pub fn do_step(&mut self, t: f64, h: f64, no_set_state_prior: bool) -> CallResult<StepStatus> {
        const F: &str = "fmi2DoStep";
        self.req
            .begin(wire::OP_DO_STEP)
            .f64(t)
            .f64(h)
            .u8(u8::from(no_set_state_prior));
        self.roundtrip(F)?;
        let mut r = Fields::new(&self.buf[1..]);
        if r.u8().ok() == Some(wire::OUT_STATUS) {
            match r.i32() {
                Ok(2) => return Ok(StepStatus::Discard),
                Ok(5) => return Ok(StepStatus::Pending),
                Ok(1) => return Ok(StepStatus::Warning),
                _ => {}
            }
        }
        self.outcome(F).map(|_| StepStatus::Ok)
    }

    /// `fmi2GetRealStatus(kind)`.
    pub fn get_real_status(&mut self, kind: StatusKind) -> CallResult<f64> {
        const F: &str = "fmi2GetRealStatus";
        let k = match kind {
            StatusKind::DoStepStatus => 0,
            StatusKind::PendingStatus => 1,
            StatusKind::LastSuccessfulTime => 2,
            StatusKind::Terminated => 3,
        };
        self.req.begin(wire::OP_GET_REAL_STATUS).u8(k);
        self.roundtrip(F)?;
        let (_, at) = self.outcome(F)?;
        let x = Fields::new(&self.buf[at..]).f64();
        x.map_err(|_| self.died(F, true))
    }
}

macro_rules! get_num {
    ($($(#[$doc:meta])* $name:ident, $op:expr, $cname:literal, $t:ty, $read:ident;)*) => {$(
        $(#[$doc])*
        pub fn $name(&mut self, vr: &[u32], out: &mut [$t]) -> CallResult {
            const F: &str = $cname;
            same_len(F, vr.len(), out.len())?;
            self.req.begin($op).vrs(vr);
            self.roundtrip(F)?;
            let (st, at) = self.outcome(F)?;
            let mut r = Fields::new(&self.buf[at..]);
            let whole = out.iter_mut().all(|o| match r.$read() {
                Ok(x) => {
                    *o = x;
                    true
                }
                Err(_) => false,
            });
            if !whole {
                return Err(self.died(F, true));
            }
            Ok(st)
        }
    )*};
}

macro_rules! set_num {
    ($($(#[$doc:meta])* $name:ident, $op:expr, $cname:literal, $t:ty, $write:ident;)*) => {$(
        $(#[$doc])*
        pub fn $name(&mut self, vr: &[u32], values: &[$t]) -> CallResult {
            const F: &str = $cname;
            same_len(F, vr.len(), values.len())?;
            self.req.begin($op).vrs(vr);
            for &x in values {
                self.req.$write(x);
            }
            self.roundtrip(F)?;
            self.outcome(F).map(|(s, _)| s)
        }
    )*};
}

impl Instance {
    get_num! {
        /// `fmi2GetReal` into `out` (as long as `vr`).
        get_real, wire::OP_GET_REAL, "fmi2GetReal", f64, f64;
        /// `fmi2GetInteger` into `out`.
        get_integer, wire::OP_GET_INTEGER, "fmi2GetInteger", i32, i32;
        /// `fmi2GetBoolean` into `out` (0 false, anything else true).
        get_boolean, wire::OP_GET_BOOLEAN, "fmi2GetBoolean", i32, i32;
    }
    set_num! {
        /// `fmi2SetReal`.
        set_real, wire::OP_SET_REAL, "fmi2SetReal", f64, f64;
        /// `fmi2SetInteger`.
        set_integer, wire::OP_SET_INTEGER, "fmi2SetInteger", i32, i32;
        /// `fmi2SetBoolean` (pass 0 or 1).
        set_boolean, wire::OP_SET_BOOLEAN, "fmi2SetBoolean", i32, i32;
    }

    /// `fmi2GetString` into `out` (buffers reused).
    pub fn get_string(&mut self, vr: &[u32], out: &mut [String]) -> CallResult {
        const F: &str = "fmi2GetString";
        same_len(F, vr.len(), out.len())?;
        self.req.begin(wire::OP_GET_STRING).vrs(vr);
        self.roundtrip(F)?;
        let (st, at) = self.outcome(F)?;
        let mut r = Fields::new(&self.buf[at..]);
        let whole = out.iter_mut().all(|o| match r.str() {
            Ok(s) => {
                o.clear();
                o.push_str(s);
                true
            }
            Err(_) => false,
        });
        if !whole {
            return Err(self.died(F, true));
        }
        Ok(st)
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vr: &[u32], values: &[&str]) -> CallResult {
        const F: &str = "fmi2SetString";
        same_len(F, vr.len(), values.len())?;
        if values.iter().any(|v| v.contains('\0')) {
            return Err(CallError::Refused(F, "a string contains a NUL byte"));
        }
        self.req.begin(wire::OP_SET_STRING).vrs(vr);
        for v in values {
            self.req.str(v);
        }
        self.roundtrip(F)?;
        self.outcome(F).map(|(s, _)| s)
    }
}

/// The message of a log frame's body.
fn log_record(b: &[u8]) -> Result<LogRecord, wire::Malformed> {
    let mut r = Fields::new(b);
    Ok(LogRecord {
        status: fmi2Status(r.i32()?),
        instance: r.str()?.to_string(),
        category: r.str()?.to_string(),
        message: r.str()?.to_string(),
    })
}

/// Wait up to `grace` for the child to exit, then kill it.
fn reap(child: &mut Child, grace: Duration) -> Option<ExitStatus> {
    let until = Instant::now() + grace;
    loop {
        match child.try_wait() {
            Ok(Some(s)) => return Some(s),
            Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(2)),
            Ok(None) => {
                let _ = child.kill();
                return child.wait().ok();
            }
            Err(_) => return None,
        }
    }
}

fn death_of(s: Option<ExitStatus>) -> Death {
    match s {
        Some(s) => match (s.signal(), s.code()) {
            (Some(sig), _) => Death::Signal(sig),
            (None, Some(c)) => Death::Exit(c),
            (None, None) => Death::Garbled,
        },
        None => Death::Garbled,
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.death.is_some() {
            return;
        }
        // EOF on its stdin: the worker frees the instance (unless fmi2Fatal) and exits.
        self.tx = None;
        // Relay what it still logs while freeing (it never blocks on a full pipe).
        let mut frame = Vec::new();
        while let Ok(true) = wire::recv(&mut self.rx, &mut frame) {
            if frame[0] == wire::TAG_LOG
                && let Ok(rec) = log_record(&frame[1..])
            {
                self.logger.push(rec);
            }
        }
        reap(&mut self.child, Duration::from_secs(5));
    }
}
