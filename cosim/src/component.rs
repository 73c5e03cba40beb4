//! The instance of a component: the FMU in this process, or in a worker process
//! (`isolate = true`, `--isolate`), where a crash of the FMU is an error of the
//! component instead of the end of the master. Both have the same calls and results.

use std::path::PathBuf;

use anyhow::{Context, Result};
use fmi2_host::instance::co_simulation::StatusKind;
use fmi2_host::{CallResult, Fmu, Instance, Logger, OpenOptions, StepStatus, isolated};

use crate::system::System;

/// The FMUs opened in this process, one per file (drop them after the instances).
pub type Opened = Vec<(PathBuf, Fmu)>;

/// Unloads FMUs and removes their unpacked files on a thread of its own, so the caller
/// writes the plot and the report meanwhile: deleting the few megabytes of freshly
/// extracted libraries takes 5–10 ms of the kernel's time. Dropping it waits until that
/// is done, so nothing is left behind.
pub struct Unload(Option<std::thread::JoinHandle<()>>);

impl Unload {
    /// Start unloading `fmus` (their instances must be freed already). Where no thread
    /// can be started they are unloaded here and now.
    pub fn start(fmus: Opened) -> Unload {
        if fmus.is_empty() {
            return Unload(None);
        }
        // On failure `spawn` drops the closure, and with it the FMUs, right here.
        let thread = std::thread::Builder::new()
            .name("fmu-unload".into())
            .spawn(move || drop(fmus));
        Unload(thread.ok())
    }
}

impl Drop for Unload {
    fn drop(&mut self) {
        if let Some(t) = self.0.take() {
            // A panic while unloading has nothing left to report to.
            let _ = t.join();
        }
    }
}

impl std::fmt::Debug for Unload {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Unload(running)"
        } else {
            "Unload(done)"
        })
    }
}

/// Open the FMUs (one unpacked archive, parsed description and loaded binary per file;
/// none for isolated components, whose worker opens its own) and instantiate every
/// component, in order, each with a logger from `logger`.
pub fn instantiate(
    sys: &System,
    logging_on: bool,
    logger: fn() -> Logger,
) -> Result<(Opened, Vec<Handle>)> {
    let mut fmus: Opened = Vec::new();
    let mut handles = Vec::new();
    for c in &sys.components {
        let context = || format!("{}: fmi2Instantiate failed for {}", c.name, c.fmu.display());
        if c.isolate {
            let inst = isolated::Instance::spawn(
                &c.fmu,
                &c.name,
                false,
                logging_on,
                logger(),
                &isolated::SpawnOptions {
                    preload: c.preload.clone(),
                    ..isolated::SpawnOptions::default()
                },
            )
            .with_context(context)?;
            handles.push(Handle::Isolated(Box::new(inst)));
            continue;
        }
        let i = match fmus.iter().position(|(p, _)| *p == c.fmu) {
            Some(i) => i,
            None => {
                let opts = OpenOptions {
                    preload: c.preload.clone(),
                    ..OpenOptions::default()
                };
                let fmu = Fmu::open(&c.fmu, &opts)
                    .with_context(|| format!("{}: cannot load {}", c.name, c.fmu.display()))?;
                fmus.push((c.fmu.clone(), fmu));
                fmus.len() - 1
            }
        };
        let inst = fmus[i]
            .1
            .instantiate(&c.name, false, logging_on, logger())
            .with_context(context)?;
        handles.push(Handle::Local(inst));
    }
    Ok((fmus, handles))
}

/// One component's instance.
// The local instance is the hot path and there is one per component: not boxed.
#[allow(clippy::large_enum_variant)]
pub enum Handle {
    /// Loaded into the master's process.
    Local(Instance),
    /// In a worker process.
    Isolated(Box<isolated::Instance>),
}

macro_rules! delegate {
    ($($(#[$doc:meta])* fn $name:ident(&mut self $(, $a:ident: $t:ty)*) -> $r:ty;)*) => {
        $(
            $(#[$doc])*
            #[inline]
            pub fn $name(&mut self $(, $a: $t)*) -> $r {
                match self {
                    Handle::Local(i) => i.$name($($a),*),
                    Handle::Isolated(i) => i.$name($($a),*),
                }
            }
        )*
    };
}

impl Handle {
    delegate! {
        /// `fmi2SetupExperiment`.
        fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> CallResult;
        /// `fmi2EnterInitializationMode`.
        fn enter_initialization_mode(&mut self) -> CallResult;
        /// `fmi2ExitInitializationMode`.
        fn exit_initialization_mode(&mut self) -> CallResult;
        /// `fmi2Terminate`.
        fn terminate(&mut self) -> CallResult;
        /// `fmi2GetReal`.
        fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> CallResult;
        /// `fmi2GetInteger`.
        fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> CallResult;
        /// `fmi2GetBoolean`.
        fn get_boolean(&mut self, vr: &[u32], out: &mut [i32]) -> CallResult;
        /// `fmi2GetString`.
        fn get_string(&mut self, vr: &[u32], out: &mut [String]) -> CallResult;
        /// `fmi2SetReal`.
        fn set_real(&mut self, vr: &[u32], values: &[f64]) -> CallResult;
        /// `fmi2SetInteger`.
        fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> CallResult;
        /// `fmi2SetBoolean`.
        fn set_boolean(&mut self, vr: &[u32], values: &[i32]) -> CallResult;
        /// `fmi2SetString`.
        fn set_string(&mut self, vr: &[u32], values: &[&str]) -> CallResult;
        /// `fmi2DoStep`.
        fn do_step(&mut self, t: f64, h: f64, no_set_state_prior: bool) -> CallResult<StepStatus>;
        /// `fmi2GetRealStatus`.
        fn get_real_status(&mut self, kind: StatusKind) -> CallResult<f64>;
    }

    /// The instance's messages.
    pub fn logger(&self) -> &Logger {
        match self {
            Handle::Local(i) => i.logger(),
            Handle::Isolated(i) => i.logger(),
        }
    }

    /// Whether no call may be made any more (fmi2Fatal, or the worker died).
    pub fn is_fatal(&self) -> bool {
        match self {
            Handle::Local(i) => i.is_fatal(),
            Handle::Isolated(i) => i.is_fatal(),
        }
    }
}
