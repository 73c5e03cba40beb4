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
use crate::values::Values;
use crate::variables::{Causality, ModelInfo, VarType, Variable};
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

/// Tag of a model type, so a pointer from another prc-fmu library is recognised: the
/// magic mixed with the address of the model's static table ([`Model::info`]), which
/// differs between libraries (and between two loaded copies of one, whose instances must
/// not be mixed either). One xor, because [`resolve`] checks it on every call.
fn type_tag<M: Model>(magic: u64) -> u64 {
    magic ^ (std::ptr::from_ref(M::info()) as usize as u64)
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
    /// The Real inputs and outputs that every step checks.
    real_io: RealIo,
}

/// What the per-step calls need of the variable table, derived from it once per instance
/// (the table stays the authority: every refusal goes through the full checks, which
/// name the variable):
/// - the value references of the Real inputs and of the Real outputs, in table order:
///   `fmi2DoStep` checks all of them, so they are listed rather than found by scanning
///   the whole table (dozens of parameters) on every step;
/// - per value reference, whether it is a Real (what `fmi2GetReal` checks per value);
/// - per value reference, the closed interval of values `fmi2SetReal` accepts after
///   initialization (inputs: finite and within min/max; tunable parameters: within
///   min/max; anything else, or no Real: empty, NaN bounds), so a set in state
///   StepComplete is one comparison pair per value ([`RealIo::accepts_after_init`]).
struct RealIo {
    inputs: Box<[u32]>,
    outputs: Box<[u32]>,
    is_real: Box<[bool]>,
    set_after_init: Box<[(f64, f64)]>,
}

impl RealIo {
    fn of(info: &ModelInfo) -> RealIo {
        let with = |c: Causality| {
            info.variables
                .iter()
                .filter(|v| v.causality == c && v.ty == VarType::Real)
                .map(|v| v.vr)
                .collect()
        };
        let set_after_init = info
            .variables
            .iter()
            .map(|v| {
                if v.ty != VarType::Real || !v.settable_after_init() {
                    return (f64::NAN, f64::NAN);
                }
                let lo = v.min.unwrap_or(f64::NEG_INFINITY);
                let hi = v.max.unwrap_or(f64::INFINITY);
                if v.causality == Causality::Input {
                    // Inputs must also be finite: −MAX ≤ x ≤ MAX is exactly that.
                    (lo.max(-f64::MAX), hi.min(f64::MAX))
                } else {
                    (lo, hi)
                }
            })
            .collect();
        RealIo {
            inputs: with(Causality::Input),
            outputs: with(Causality::Output),
            is_real: info
                .variables
                .iter()
                .map(|v| v.ty == VarType::Real)
                .collect(),
            set_after_init,
        }
    }

    /// Whether every Real in `vrs` may take the value beside it in state StepComplete,
    /// exactly when the full checks of `fmi2SetReal` would accept it (NaN fails both
    /// comparisons; an unknown value reference is refused).
    #[inline]
    fn accepts_after_init(&self, vrs: &[u32], xs: &[f64]) -> bool {
        vrs.iter().zip(xs).all(|(&vr, &x)| {
            self.set_after_init
                .get(vr as usize)
                .is_some_and(|&(lo, hi)| x >= lo && x <= hi)
        })
    }

    /// Whether every value reference in `vrs` is a Real variable.
    #[inline]
    fn all_real(&self, vrs: &[u32]) -> bool {
        vrs.iter()
            .all(|&vr| self.is_real.get(vr as usize).copied().unwrap_or(false))
    }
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

    /// The first Real output that is NaN or infinite, if any.
    #[inline]
    fn non_finite_output(&self) -> Option<(&'static Variable, f64)> {
        first_non_finite::<M>(&self.values, &self.real_io.outputs)
    }

    /// The first Real input that is NaN or infinite, if any.
    #[inline]
    fn non_finite_input(&self) -> Option<(&'static Variable, f64)> {
        first_non_finite::<M>(&self.values, &self.real_io.inputs)
    }

    /// Bring calculated values up to date before they are read in initialization mode.
    #[inline]
    fn ensure_initialized(&mut self, fname: &str) -> fmi2Status {
        if self.state == State::InitializationMode && self.dirty {
            self.initialize_for_read(fname)
        } else {
            fmi2Status::fmi2OK
        }
    }

    /// [`Self::ensure_initialized`] when the model is stale: the initialization itself.
    #[cold]
    fn initialize_for_read(&mut self, fname: &str) -> fmi2Status {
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
        if let Some((v, x)) = self.non_finite_output() {
            self.logger.error(&format!(
                "{fname}: initialization failed: the initial output '{}' is {x} (parameters or inputs out of a usable range)",
                v.name
            ));
            return fmi2Status::fmi2Error;
        }
        self.dirty = false;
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
        return illegal_call(&inst.logger, fname, mask, inst.state);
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

/// Refuse a call that `mask` does not allow in `state` (the message names both).
#[cold]
fn illegal_call(logger: &Logger, fname: &str, mask: Mask, state: State) -> fmi2Status {
    let allowed: Vec<&str> = mask.states().map(State::name).collect();
    logger.error(&format!(
        "{fname}: illegal call sequence: the FMU is in state {state}, {fname} is allowed only in {}",
        if allowed.is_empty() {
            "no state of this FMU".to_string()
        } else {
            allowed.join(", ")
        }
    ));
    fmi2Status::fmi2Error
}

/// The first of the Real variables `vrs` that is NaN or infinite, if any.
#[inline]
fn first_non_finite<M: Model>(values: &Values, vrs: &[u32]) -> Option<(&'static Variable, f64)> {
    let &vr = vrs.iter().find(|&&vr| !values.r(vr).is_finite())?;
    Some((&M::info().variables[vr as usize], values.r(vr)))
}

fn fail(logger: &Logger, message: String) -> fmi2Status {
    logger.error(&message);
    fmi2Status::fmi2Error
}

/// `nvr > 0` arrays must not be NULL.
#[inline]
fn check_arrays<T, U>(
    logger: &Logger,
    fname: &str,
    vr: *const T,
    nvr: usize,
    value: *const U,
) -> bool {
    if nvr > 0 && (vr.is_null() || value.is_null()) {
        null_array(logger, fname, vr.is_null(), nvr);
        return false;
    }
    true
}

/// Log the NULL array of a refused call (`vr` itself, or else `value`).
#[cold]
fn null_array(logger: &Logger, fname: &str, vr_is_null: bool, nvr: usize) {
    let which = if vr_is_null { "vr" } else { "value" };
    logger.error(&format!("{fname}: {which} is NULL but nvr = {nvr}"));
}

/// # Safety
/// `p` must be NULL or a valid zero-terminated string.
unsafe fn opt_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: caller's contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// Look up `vr` as a variable of type `ty`.
#[inline]
fn lookup<M: Model>(
    logger: &Logger,
    fname: &str,
    vr: u32,
    ty: VarType,
) -> Option<&'static Variable> {
    match M::info().variable(vr) {
        Some(v) if v.ty == ty => Some(v),
        _ => bad_reference::<M>(logger, fname, vr, ty),
    }
}

/// Log why `vr` is not a variable of type `ty`.
#[cold]
fn bad_reference<M: Model>(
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
