//! The co-simulation functions of FMI 2.0 (§4.2): the step and the status queries.

use super::{fail, with_instance};
use crate::ffi::*;
use crate::fsm::{Mask, State};
use crate::{Context, Model, StepError};

/// Relative tolerance between `currentCommunicationPoint` and the FMU's own time.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// `fmi2DoStep`.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2DoStep";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::DO_STEP, |inst| {
            inst.logger.trace(|| {
                format!("{f}(currentCommunicationPoint = {t}, communicationStepSize = {h})")
            });
            if !(h.is_finite() && h > 0.0) {
                return fail(
                    &inst.logger,
                    format!("{f}: communicationStepSize must be finite and > 0, got {h}"),
                );
            }
            let tol = TIME_TOLERANCE * inst.time.abs().max(1.0);
            if !t.is_finite() || (t - inst.time).abs() > tol {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: currentCommunicationPoint = {t} does not match the FMU time {} (tolerance {tol:e})",
                        inst.time
                    ),
                );
            }
            if let Some(stop) = inst.stop_time
                && t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0)
            {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: a step from {t} by {h} passes the stop time {stop} set by fmi2SetupExperiment"
                    ),
                );
            }
            if let Some((v, x)) = inst.non_finite_input() {
                return fail(&inst.logger, format!("{f}: input '{}' is {x}", v.name));
            }
            let ctx = Context {
                logger: &inst.logger,
                start_time: inst.start_time,
                stop_time: inst.stop_time,
            };
            match inst.model.do_step(&mut inst.values, &ctx, t, h) {
                Ok(()) => match inst.non_finite_output() {
                    // Never a silent garbage output (e.g. an overflow from huge inputs):
                    // the model state is already advanced, so the step failed.
                    Some((v, x)) => {
                        inst.state = State::Error;
                        fail(
                            &inst.logger,
                            format!(
                                "{f}: the step from t = {t} by {h} produced output '{}' = {x}; the instance is in state Error (fmi2Reset or restore an FMU state)",
                                v.name
                            ),
                        )
                    }
                    None => {
                        inst.time = t + h;
                        fmi2Status::fmi2OK
                    }
                },
                Err(StepError::Rejected(e)) => fail(&inst.logger, format!("{f}: {e}")),
                Err(StepError::Failed(e)) => {
                    inst.state = State::Error;
                    fail(&inst.logger, format!("{f}: step from t = {t} failed: {e}"))
                }
            }
        })
    }
}

/// `fmi2CancelStep`: legal only while an asynchronous step runs, which never happens.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, "fmi2CancelStep", Mask::CANCEL_STEP, |_| {
            fmi2Status::fmi2Error
        })
    }
}

fn kind_name(kind: fmi2StatusKind) -> String {
    match kind {
        FMI2_DO_STEP_STATUS => "fmi2DoStepStatus".into(),
        FMI2_PENDING_STATUS => "fmi2PendingStatus".into(),
        FMI2_LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime".into(),
        FMI2_TERMINATED => "fmi2Terminated".into(),
        k => format!("unknown status kind {k}"),
    }
}

/// The one status kind a query defines, with how its value is read from the instance.
type KnownStatus<M, T> = Option<(fmi2StatusKind, fn(&super::Instance<M>) -> T)>;

/// The shared body of the five status queries: the guard and the NULL check, then the
/// one kind the query defines (`known`: the kind and how its value is read from the
/// instance) or the refusal, `{kind} {why}`.
///
/// # Safety
/// `c` as for every function; `value` NULL or writable.
unsafe fn status_query<M: Model, T>(
    c: fmi2Component,
    f: &str,
    kind: fmi2StatusKind,
    value: *mut T,
    known: KnownStatus<M, T>,
    why: &str,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(&inst.logger, format!("{f}: value is NULL"));
            }
            match known {
                Some((k, read)) if k == kind => {
                    // SAFETY: non-null (checked), writable by the caller's contract.
                    *value = read(inst);
                    fmi2Status::fmi2OK
                }
                _ => fail(&inst.logger, format!("{f}: {} {why}", kind_name(kind))),
            }
        })
    }
}

/// `fmi2GetStatus`: only `fmi2DoStepStatus` exists and it is defined only while a step is
/// pending, which never happens here.
///
/// # Safety
/// `value` writable.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let why = "is not available: fmi2DoStep runs synchronously and never returns fmi2Pending";
    // SAFETY: forwarded contract.
    unsafe { status_query::<M, _>(c, "fmi2GetStatus", kind, value, None, why) }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the FMU time.
///
/// # Safety
/// `value` writable.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let time: KnownStatus<M, f64> = Some((FMI2_LAST_SUCCESSFUL_TIME, |inst| inst.time));
    let why = "is not a Real status (only fmi2LastSuccessfulTime)";
    // SAFETY: forwarded contract.
    unsafe { status_query(c, "fmi2GetRealStatus", kind, value, time, why) }
}

/// `fmi2GetIntegerStatus`: FMI 2.0 defines no Integer status.
///
/// # Safety
/// `value` writable.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let why = "is not an Integer status (FMI 2.0 defines none)";
    // SAFETY: forwarded contract.
    unsafe { status_query::<M, _>(c, "fmi2GetIntegerStatus", kind, value, None, why) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is always false (the FMU never asks to stop).
///
/// # Safety
/// `value` writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let never: KnownStatus<M, fmi2Boolean> = Some((FMI2_TERMINATED, |_| FMI2_FALSE));
    let why = "is not a Boolean status (only fmi2Terminated)";
    // SAFETY: forwarded contract.
    unsafe { status_query(c, "fmi2GetBooleanStatus", kind, value, never, why) }
}

/// `fmi2GetStringStatus`: `fmi2PendingStatus` is defined only while a step is pending.
///
/// # Safety
/// `value` writable.
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let why = "is not available: no asynchronous steps";
    // SAFETY: forwarded contract.
    unsafe { status_query::<M, _>(c, "fmi2GetStringStatus", kind, value, None, why) }
}
