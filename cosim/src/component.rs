//! The instance of a component: the FMU in this process, or in a worker process
//! (`isolate = true`, `--isolate`), where a crash of the FMU is an error of the
//! component instead of the end of the master. Both have the same calls and results.

use std::path::PathBuf;

use anyhow::{Context, Result};
use fmi2_host::instance::co_simulation::StatusKind;
use fmi2_host::{CallResult, Fmu, FmuError, Instance, Logger, OpenOptions, StepStatus, isolated};

use crate::system::System;
use crate::unpacking::Unpacking;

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
/// component, each with a logger from `logger`.
///
/// The opening (unzip — or the folder `unpacked` holds for the file —, modelDescription,
/// dlopen) of the distinct files and the start of the isolated workers run in parallel,
/// on at most as many threads as there are cores; the local instances are then made in
/// file order. Errors are those of a run in file order: the first component that fails
/// is reported (files after it may have been opened meanwhile; they are closed again).
pub fn instantiate(
    sys: &System,
    logging_on: bool,
    logger: fn() -> Logger,
    unpacked: Option<&Unpacking>,
) -> Result<(Opened, Vec<Handle>)> {
    // What to open: each distinct local file once (at its first component), each
    // isolated component on its own.
    let mut files: Vec<usize> = Vec::new();
    let mut file_of = Vec::with_capacity(sys.components.len());
    for (ci, c) in sys.components.iter().enumerate() {
        file_of.push(if c.isolate {
            None
        } else {
            match files.iter().position(|&f| sys.components[f].fmu == c.fmu) {
                Some(i) => Some(i),
                None => {
                    files.push(ci);
                    Some(files.len() - 1)
                }
            }
        });
    }
    // Isolated workers are started from this thread, not a short-lived one: where the
    // kernel has no pidfds (Linux before 5.3) a worker dies with the thread that started
    // it (PR_SET_PDEATHSIG); elsewhere it lives as long as this process.
    let (opened, workers) = parallel_map(
        &files,
        |&ci| {
            let c = &sys.components[ci];
            let opts = OpenOptions {
                preload: c.preload.clone(),
                ..OpenOptions::default()
            };
            match unpacked.and_then(|u| u.take(&c.fmu)) {
                Some(dir) => dir
                    .map_err(FmuError::from)
                    .and_then(|dir| Fmu::from_dir(dir, &opts)),
                None => Fmu::open(&c.fmu, &opts),
            }
            .with_context(|| format!("{}: cannot load {}", c.name, c.fmu.display()))
        },
        || {
            sys.components
                .iter()
                .filter(|c| c.isolate)
                .map(|c| {
                    isolated::Instance::spawn(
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
                    .map(Box::new)
                    .with_context(|| instantiate_failed(c))
                })
                .collect::<Vec<_>>()
        },
    );
    let (mut opened, mut workers) = (opened.into_iter(), workers.into_iter());
    // In file order: take each component's opening, fail at the first error.
    let mut fmus: Opened = Vec::new();
    let mut handles = Vec::new();
    for (ci, c) in sys.components.iter().enumerate() {
        let i = match file_of[ci] {
            None => {
                let inst = workers.next().expect("one worker per isolated component")?;
                handles.push(Handle::Isolated(inst));
                continue;
            }
            Some(i) if i < fmus.len() => i,
            Some(i) => {
                let fmu = opened.next().expect("one opening per file")?;
                fmus.push((c.fmu.clone(), fmu));
                i
            }
        };
        let inst = fmus[i]
            .1
            .instantiate(&c.name, false, logging_on, logger())
            .with_context(|| instantiate_failed(c))?;
        handles.push(Handle::Local(inst));
    }
    Ok((fmus, handles))
}

fn instantiate_failed(c: &crate::system::Component) -> String {
    format!("{}: fmi2Instantiate failed for {}", c.name, c.fmu.display())
}

/// `f` of every item, in order, on at most as many threads as there are cores, and
/// `meanwhile` on the caller's thread (which then takes its share of the items).
fn parallel_map<T: Sync, R: Send, M>(
    items: &[T],
    f: impl Fn(&T) -> R + Sync,
    meanwhile: impl FnOnce() -> M,
) -> (Vec<R>, M) {
    let threads = crate::cores().min(items.len());
    if threads <= 1 {
        let m = meanwhile();
        return (items.iter().map(f).collect(), m);
    }
    let per = items.len().div_ceil(threads);
    let f = &f;
    std::thread::scope(|s| {
        let mut chunks = items.chunks(per);
        let mine = chunks.next().unwrap_or(&[]);
        let others: Vec<_> = chunks
            .map(|chunk| s.spawn(move || chunk.iter().map(f).collect::<Vec<R>>()))
            .collect();
        let m = meanwhile();
        let mut out: Vec<R> = mine.iter().map(f).collect();
        for h in others {
            match h.join() {
                Ok(r) => out.extend(r),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        (out, m)
    })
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
