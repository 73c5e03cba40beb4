//! A safe handle on one FMU instance (after rust-fmi's split: [`common`] holds the
//! functions of both interface types, [`co_simulation`] those of co-simulation).
//!
//! What makes it safe against a hostile FMU: every status is read as a C `int` and an
//! undefined one is an error ([`CallError::Invalid`]), strings the FMU returns are checked
//! for NULL and copied before the next call, array lengths are checked before the call,
//! no call is made after an `fmi2Fatal`, and [`Drop`] frees the FMU states and the
//! instance only where FMI 2.0 allows it. The get/set functions work on caller slices and
//! allocate nothing (Strings excepted: they are copied).

use std::ffi::{CString, c_char};
use std::sync::Arc;

use fmi2_types::ffi::*;

use crate::library::{Functions, Library};
use crate::logger::Logger;

pub mod co_simulation;
pub mod common;

pub use co_simulation::StepStatus;

/// Why a call did not succeed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CallError {
    /// `fmi2Discard` (outside `fmi2DoStep`, where it is a [`StepStatus`]).
    #[error("{0} returned fmi2Discard")]
    Discard(&'static str),
    /// `fmi2Error`.
    #[error("{0} returned fmi2Error")]
    Error(&'static str),
    /// `fmi2Fatal`: the instance (and, per FMI 2.0, every instance of the FMU) is unusable.
    #[error("{0} returned fmi2Fatal")]
    Fatal(&'static str),
    /// `fmi2Pending` outside `fmi2DoStep`.
    #[error("{0} returned fmi2Pending")]
    Pending(&'static str),
    /// A status outside the six FMI 2.0 defines.
    #[error("{0} returned {1}, which is not an FMI 2.0 status")]
    Invalid(&'static str, i32),
    /// The FMU does not export the function.
    #[error("the FMU does not export {0}")]
    NotExported(&'static str),
    /// Not called: the arguments do not fit (e.g. slices of different lengths, a string
    /// with a NUL byte) or the instance had returned fmi2Fatal before.
    #[error("{0} not called: {1}")]
    Refused(&'static str, &'static str),
    /// The worker process of an isolated instance died during the call (or before it).
    #[error("the FMU's worker process {1} during {0}")]
    Crashed(&'static str, crate::isolated::Death),
}

impl CallError {
    /// The function that failed.
    pub fn function(&self) -> &'static str {
        match *self {
            CallError::Discard(f)
            | CallError::Error(f)
            | CallError::Fatal(f)
            | CallError::Pending(f)
            | CallError::Invalid(f, _)
            | CallError::NotExported(f)
            | CallError::Refused(f, _)
            | CallError::Crashed(f, _) => f,
        }
    }

    /// The status name (`fmi2Error`, …), or what happened instead of a status.
    pub fn status_name(&self) -> &'static str {
        match self {
            CallError::Discard(_) => "fmi2Discard",
            CallError::Error(_) => "fmi2Error",
            CallError::Fatal(_) => "fmi2Fatal",
            CallError::Pending(_) => "fmi2Pending",
            CallError::Invalid(..) => "an invalid status",
            CallError::NotExported(_) => "not exported",
            CallError::Refused(..) => "not called",
            CallError::Crashed(..) => "a crash",
        }
    }
}

/// The result of a call: `Ok(fmi2OK or fmi2Warning)` or why not.
pub type CallResult<T = fmi2Status> = Result<T, CallError>;

/// Why `fmi2Instantiate` gave no instance.
#[derive(Debug, thiserror::Error)]
pub enum InstantiateError {
    /// An argument contains a NUL byte.
    #[error("fmi2Instantiate not called: {0} contains a NUL byte")]
    Nul(&'static str),
    /// The FMU returned NULL.
    #[error("fmi2Instantiate returned NULL{}", .message.as_deref().map(|m| format!(": {m}")).unwrap_or_default())]
    Null {
        /// The last message the FMU logged, if any.
        message: Option<String>,
    },
}

/// How to instantiate.
#[derive(Clone, Debug)]
pub struct InstantiateOptions<'a> {
    /// `instanceName`.
    pub name: &'a str,
    /// `fmuGUID` (from the model description).
    pub guid: &'a str,
    /// `fmuResourceLocation` (a `file:` URI), or NULL.
    pub resource_uri: Option<&'a str>,
    /// `visible`.
    pub visible: bool,
    /// `loggingOn`.
    pub logging_on: bool,
}

/// One live `fmi2Component` of a co-simulation FMU, with its own [`Logger`].
pub struct Instance {
    c: fmi2Component,
    fns: Functions,
    name: String,
    /// An `fmi2Fatal` was returned: no further call is made, not even fmi2FreeInstance.
    fatal: bool,
    /// FMU states handed out and not freed yet (freed before the instance).
    states: Vec<fmi2FMUstate>,
    /// Scratch for `fmi2GetString`'s pointers (reused, so repeated gets do not allocate).
    str_ptrs: Vec<*const c_char>,
    // Dropped after the instance is freed (declaration order): the FMU may log until
    // fmi2FreeInstance returns, and its code lives in the library.
    logger: Logger,
    _lib: Arc<Library>,
}

// SAFETY: FMI 2.0 allows an instance to be used from any thread, one at a time; `&mut
// self` on every call enforces one at a time. The raw pointers are owned by the instance.
unsafe impl Send for Instance {}

impl Instance {
    /// `fmi2Instantiate(name, fmi2CoSimulation, guid, resources, callbacks, visible,
    /// loggingOn)` with `logger` receiving the instance's messages.
    pub fn instantiate(
        lib: Arc<Library>,
        opts: &InstantiateOptions<'_>,
        logger: Logger,
    ) -> Result<Instance, InstantiateError> {
        let name = CString::new(opts.name).map_err(|_| InstantiateError::Nul("the name"))?;
        let guid = CString::new(opts.guid).map_err(|_| InstantiateError::Nul("the GUID"))?;
        let res = opts
            .resource_uri
            .map(CString::new)
            .transpose()
            .map_err(|_| InstantiateError::Nul("the resource URI"))?;
        let callbacks = logger.callbacks();
        let fns = *lib.functions();
        // SAFETY: zero-terminated strings and callbacks valid for the call; FMI 2.0 lets
        // the FMU keep the callbacks struct's pointer only... it must copy the struct (the
        // standard says the functions, not the struct, must stay valid); the logger they
        // point to lives as long as the instance.
        let c = unsafe {
            (fns.fmi2Instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                res.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &callbacks,
                fmi2Boolean::from(opts.visible),
                fmi2Boolean::from(opts.logging_on),
            )
        };
        if c.is_null() {
            return Err(InstantiateError::Null {
                message: logger.last_problem().map(|r| r.message),
            });
        }
        Ok(Instance {
            c,
            fns,
            name: opts.name.to_string(),
            fatal: false,
            states: Vec::new(),
            str_ptrs: Vec::new(),
            logger,
            _lib: lib,
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the instance logged.
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// Whether the instance returned `fmi2Fatal` (no function is called any more).
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    /// The raw component pointer (for the raw layer's tests).
    pub fn component(&self) -> fmi2Component {
        self.c
    }

    /// Refuse a call after fmi2Fatal.
    #[inline]
    fn live(&self, f: &'static str) -> CallResult<()> {
        if self.fatal {
            Err(CallError::Refused(
                f,
                "the instance returned fmi2Fatal before",
            ))
        } else {
            Ok(())
        }
    }

    /// Turn a status into a result; remember fmi2Fatal.
    #[inline]
    fn check(&mut self, f: &'static str, s: fmi2Status) -> CallResult {
        let (result, fatal) = status_result(f, s);
        self.fatal |= fatal;
        result
    }
}

/// How both instance kinds (in process and isolated) read a status: the result of call
/// `f`, and whether the instance must never be called again (fmi2Fatal, or a status
/// FMI 2.0 does not define, after which nothing about it can be trusted).
#[inline]
pub(crate) fn status_result(f: &'static str, s: fmi2Status) -> (CallResult, bool) {
    match s {
        fmi2Status::fmi2OK | fmi2Status::fmi2Warning => (Ok(s), false),
        fmi2Status::fmi2Discard => (Err(CallError::Discard(f)), false),
        fmi2Status::fmi2Error => (Err(CallError::Error(f)), false),
        fmi2Status::fmi2Fatal => (Err(CallError::Fatal(f)), true),
        fmi2Status::fmi2Pending => (Err(CallError::Pending(f)), false),
        other => (Err(CallError::Invalid(f, other.0)), true),
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.fatal {
            // FMI 2.0: after fmi2Fatal no function may be called; leak rather than crash.
            return;
        }
        if let Some(free_state) = self.fns.fmi2FreeFMUstate {
            for mut s in std::mem::take(&mut self.states) {
                // SAFETY: `s` was returned by this instance and not freed yet.
                unsafe { free_state(self.c, &mut s) };
            }
        }
        // SAFETY: `c` came from fmi2Instantiate and is freed once; fmi2FreeInstance is
        // allowed in every state but after fmi2Fatal.
        unsafe { (self.fns.fmi2FreeInstance)(self.c) };
    }
}
