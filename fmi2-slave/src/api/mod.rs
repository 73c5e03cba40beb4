//! The generic implementation of every FMI 2.0 common and co-simulation function.
//! `export_fmi2_cs!` forwards each exported C symbol to the function of the same name
//! here. Each function resolves the instance (NULL and foreign pointers are refused),
//! checks the state mask, runs its body under `catch_unwind` and logs every refusal
//! naming the function.
//!
//! This module holds the instance and the guard every function runs under; the functions
//! are grouped as in the standard: [`common`] (life cycle and variable access),
//! [`co_simulation`] (steps and status queries), [`state`] (FMU state) and
//! [`unsupported`] (the optional functions these FMUs do not provide).

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ffi::*;
use crate::fsm::{Mask, State};
use crate::logger::Logger;
use crate::state_io::fnv1a64;
use crate::values::Values;
use crate::variables::{Causality, VarType, Variable};
use crate::{Context, InstantiateContext, Model, Resources};

pub mod co_simulation;
pub mod common;
pub mod state;
pub mod unsupported;

pub use co_simulation::*;
pub use common::*;
pub use state::*;
pub use unsupported::*;
const INSTANCE_MAGIC: u64 = 0x5052_4346_4d55_3249; // "PRCFMU2I"
const SNAPSHOT_MAGIC: u64 = 0x5052_4346_4d55_3253; // "PRCFMU2S"

/// Tag of a model type, so a pointer from another prc-fmu library is recognised.
fn type_tag<M: Model>(magic: u64) -> u64 {
    magic ^ fnv1a64(M::info().model_identifier.as_bytes())
}

/// One FMU instance.
///
/// `repr(C)` with the tag first: [`resolve`] reads the tag through a pointer that may be
/// an instance of another model (a host mixing up libraries), so it must sit at the same
/// offset in every `Instance<M>`.
#[repr(C)]
pub struct Instance<M: Model> {
    tag: u64,
    state: State,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// Parameters changed since the last `Model::initialize`.
    dirty: bool,
    values: Values,
    model: M,
    logger: Logger,
    instance_name: String,
    resources: Resources,
    guid: String,
    /// Strings handed out by the last `fmi2GetString`; valid until the next call.
    returned_strings: Vec<CString>,
}

impl<M: Model> Instance<M> {
    fn fresh(&mut self) -> Result<(), String> {
        let ctx = InstantiateContext {
            instance_name: &self.instance_name,
            resources: &self.resources,
            logger: &self.logger,
        };
        self.model = M::new(&ctx)?;
        self.values = Values::from_start(M::info());
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.dirty = true;
        self.returned_strings.clear();
        Ok(())
    }

    /// Bring calculated values up to date before they are read in initialization mode.
    fn ensure_initialized(&mut self, fname: &str) -> fmi2Status {
        if self.state == State::InitializationMode && self.dirty {
            let ctx = Context {
                logger: &self.logger,
                start_time: self.start_time,
                stop_time: self.stop_time,
            };
            if let Err(e) = self.model.initialize(&mut self.values, &ctx) {
                self.logger
                    .error(&format!("{fname}: initialization failed: {e}"));
                return fmi2Status::fmi2Error;
            }
            // The same check as at fmi2ExitInitializationMode; the model stays stale
            // (dirty), so nothing of this attempt is kept or serialized.
            if let Some((v, x)) = non_finite_output::<M>(&self.values) {
                self.logger.error(&format!(
                    "{fname}: initialization failed: the initial output '{}' is {x} (parameters or inputs out of a usable range)",
                    v.name
                ));
                return fmi2Status::fmi2Error;
            }
            self.dirty = false;
        }
        fmi2Status::fmi2OK
    }
}

/// Resolve `c` to an instance of `M`, refusing NULL and pointers that are not live
/// instances of this model.
///
/// # Safety
/// `c` must be NULL or a pointer returned by `instantiate::<M>` and not yet freed (the
/// tag check catches some, not all, violations of this).
unsafe fn resolve<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: by the caller's contract `c` points to a live `Instance<M>`; reading the tag
    // first rejects pointers of other prc-fmu models and freed instances (tag cleared).
    let inst = unsafe { &mut *c.cast::<Instance<M>>() };
    (inst.tag == type_tag::<M>(INSTANCE_MAGIC)).then_some(inst)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Run `body` on the instance behind `c` if `fname` is legal in its state.
///
/// # Safety
/// See [`resolve`].
unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    fname: &str,
    mask: Mask,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { resolve::<M>(c) }) else {
        return fmi2Status::fmi2Error;
    };
    if !mask.contains(inst.state) {
        let allowed: Vec<&str> = mask.states().map(State::name).collect();
        inst.logger.error(&format!(
            "{fname}: illegal call sequence: the FMU is in state {}, {fname} is allowed only in {}",
            inst.state,
            if allowed.is_empty() {
                "no state of this FMU".to_string()
            } else {
                allowed.join(", ")
            }
        ));
        return fmi2Status::fmi2Error;
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(status) => status,
        Err(payload) => {
            // SAFETY: same pointer as above; the panicking borrow has ended.
            if let Some(inst) = unsafe { resolve::<M>(c) } {
                inst.state = State::Error;
                inst.logger.error(&format!(
                    "{fname}: internal error (panic: {}); the instance is in state Error, call fmi2Reset or fmi2FreeInstance",
                    panic_message(&*payload)
                ));
            }
            fmi2Status::fmi2Error
        }
    }
}

/// The first Real output that is NaN or infinite, if any.
fn non_finite_output<M: Model>(values: &Values) -> Option<(&'static Variable, f64)> {
    M::info()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|v| (v, values.r(v.vr)))
        .find(|(_, x)| !x.is_finite())
}

fn fail(logger: &Logger, message: String) -> fmi2Status {
    logger.error(&message);
    fmi2Status::fmi2Error
}

/// `nvr > 0` arrays must not be NULL.
fn check_arrays<T, U>(
    logger: &Logger,
    fname: &str,
    vr: *const T,
    nvr: usize,
    value: *const U,
) -> bool {
    if nvr > 0 && vr.is_null() {
        logger.error(&format!("{fname}: vr is NULL but nvr = {nvr}"));
        return false;
    }
    if nvr > 0 && value.is_null() {
        logger.error(&format!("{fname}: value is NULL but nvr = {nvr}"));
        return false;
    }
    true
}

/// # Safety
/// `p` must be NULL or a valid zero-terminated string.
unsafe fn opt_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: caller's contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// Look up `vr` as a variable of type `ty`.
fn lookup<M: Model>(
    logger: &Logger,
    fname: &str,
    vr: u32,
    ty: VarType,
) -> Option<&'static Variable> {
    match M::info().variable(vr) {
        None => {
            logger.error(&format!(
                "{fname}: unknown value reference {vr} ({} has value references 0..{})",
                M::info().model_identifier,
                M::info().variables.len().saturating_sub(1)
            ));
            None
        }
        Some(v) if v.ty != ty => {
            logger.error(&format!(
                "{fname}: value reference {vr} is '{}' of type {}, not {}",
                v.name,
                v.ty.xml_name(),
                ty.xml_name()
            ));
            None
        }
        Some(v) => Some(v),
    }
}
