//! The co-simulation functions: the step, its cancellation, input/output derivatives and
//! the status queries.

use fmi2_types::ffi::*;

use super::common::status_string;
use super::{CallError, CallResult, Instance};

/// How a `fmi2DoStep` ended when it did not fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning` (the step was taken; the FMU logged why).
    Warning,
    /// `fmi2Discard`: the step was not (fully) taken; ask `fmi2GetRealStatus(
    /// fmi2LastSuccessfulTime)` how far it got.
    Discard,
    /// `fmi2Pending`: an asynchronous step is still running.
    Pending,
}

/// The `fmi2StatusKind` to query.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    /// `fmi2DoStepStatus`.
    DoStepStatus,
    /// `fmi2PendingStatus`.
    PendingStatus,
    /// `fmi2LastSuccessfulTime`.
    LastSuccessfulTime,
    /// `fmi2Terminated`.
    Terminated,
}

impl StatusKind {
    fn raw(self) -> fmi2StatusKind {
        match self {
            StatusKind::DoStepStatus => FMI2_DO_STEP_STATUS,
            StatusKind::PendingStatus => FMI2_PENDING_STATUS,
            StatusKind::LastSuccessfulTime => FMI2_LAST_SUCCESSFUL_TIME,
            StatusKind::Terminated => FMI2_TERMINATED,
        }
    }
}

impl Instance {
    /// `fmi2DoStep(currentCommunicationPoint, communicationStepSize,
    /// noSetFMUStatePriorToCurrentPoint)`. Discard and Pending are values, not errors.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64, no_set_state_prior: bool) -> CallResult<StepStatus> {
        const F: &str = "fmi2DoStep";
        self.live(F)?;
        // SAFETY: `c` is live.
        let s =
            unsafe { (self.fns.fmi2DoStep)(self.c, t, h, fmi2Boolean::from(no_set_state_prior)) };
        match s {
            fmi2Status::fmi2OK => Ok(StepStatus::Ok),
            fmi2Status::fmi2Warning => Ok(StepStatus::Warning),
            fmi2Status::fmi2Discard => Ok(StepStatus::Discard),
            fmi2Status::fmi2Pending => Ok(StepStatus::Pending),
            other => self.check(F, other).map(|_| StepStatus::Ok),
        }
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&mut self) -> CallResult {
        const F: &str = "fmi2CancelStep";
        self.live(F)?;
        let f = self.fns.fmi2CancelStep.ok_or(CallError::NotExported(F))?;
        // SAFETY: `c` is live.
        let s = unsafe { f(self.c) };
        self.check(F, s)
    }

    /// `fmi2SetRealInputDerivatives(vr, order, value)`.
    pub fn set_real_input_derivatives(
        &mut self,
        vr: &[fmi2ValueReference],
        order: &[fmi2Integer],
        values: &[f64],
    ) -> CallResult {
        let f = self.fns.fmi2SetRealInputDerivatives;
        self.derivatives_call(
            "fmi2SetRealInputDerivatives",
            f,
            vr,
            order,
            values.len(),
            |f, c| {
                // SAFETY: all arrays hold vr.len() elements (checked); `c` is live.
                unsafe { f(c, vr.as_ptr(), vr.len(), order.as_ptr(), values.as_ptr()) }
            },
        )
    }

    /// `fmi2GetRealOutputDerivatives(vr, order, value)`.
    pub fn get_real_output_derivatives(
        &mut self,
        vr: &[fmi2ValueReference],
        order: &[fmi2Integer],
        out: &mut [f64],
    ) -> CallResult {
        let f = self.fns.fmi2GetRealOutputDerivatives;
        let n = out.len();
        self.derivatives_call("fmi2GetRealOutputDerivatives", f, vr, order, n, |f, c| {
            // SAFETY: all arrays hold vr.len() elements (checked); `c` is live.
            unsafe { f(c, vr.as_ptr(), vr.len(), order.as_ptr(), out.as_mut_ptr()) }
        })
    }

    /// What both derivative calls check before calling `f` through `call`: the instance
    /// is live, the function exported, and `order` and the `n` values as long as `vr`.
    fn derivatives_call<F: Copy>(
        &mut self,
        name: &'static str,
        f: Option<F>,
        vr: &[fmi2ValueReference],
        order: &[fmi2Integer],
        n: usize,
        call: impl FnOnce(F, fmi2Component) -> fmi2Status,
    ) -> CallResult {
        self.live(name)?;
        let f = f.ok_or(CallError::NotExported(name))?;
        if order.len() != vr.len() || n != vr.len() {
            return Err(CallError::Refused(name, "slices differ in length"));
        }
        let s = call(f, self.c);
        self.check(name, s)
    }

    /// One `fmi2Get*Status(kind, &value)` call: `init` is the value before the FMU writes.
    fn status_query<T>(
        &mut self,
        name: &'static str,
        f: Option<unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status>,
        kind: StatusKind,
        init: T,
    ) -> CallResult<T> {
        self.live(name)?;
        let f = f.ok_or(CallError::NotExported(name))?;
        let mut v = init;
        // SAFETY: `c` is live and `v` a valid out-pointer of the function's value type.
        let s = unsafe { f(self.c, kind.raw(), &mut v) };
        self.check(name, s)?;
        Ok(v)
    }

    /// `fmi2GetStatus(kind)`: the status value it reports (any integer is kept as is).
    pub fn get_status(&mut self, kind: StatusKind) -> CallResult<fmi2Status> {
        let f = self.fns.fmi2GetStatus;
        self.status_query("fmi2GetStatus", f, kind, fmi2Status(-1))
    }

    /// `fmi2GetRealStatus(kind)` (e.g. the last successful time after a discard).
    pub fn get_real_status(&mut self, kind: StatusKind) -> CallResult<f64> {
        let f = self.fns.fmi2GetRealStatus;
        self.status_query("fmi2GetRealStatus", f, kind, f64::NAN)
    }

    /// `fmi2GetIntegerStatus(kind)`.
    pub fn get_integer_status(&mut self, kind: StatusKind) -> CallResult<i32> {
        let f = self.fns.fmi2GetIntegerStatus;
        self.status_query("fmi2GetIntegerStatus", f, kind, 0)
    }

    /// `fmi2GetBooleanStatus(kind)` (e.g. whether the slave wants to terminate).
    pub fn get_boolean_status(&mut self, kind: StatusKind) -> CallResult<bool> {
        let f = self.fns.fmi2GetBooleanStatus;
        self.status_query("fmi2GetBooleanStatus", f, kind, 0)
            .map(|v| v != 0)
    }

    /// `fmi2GetStringStatus(kind)` (a NULL string is `None`).
    pub fn get_string_status(&mut self, kind: StatusKind) -> CallResult<Option<String>> {
        let f = self.fns.fmi2GetStringStatus;
        self.status_query("fmi2GetStringStatus", f, kind, std::ptr::null())
            .map(status_string)
    }
}
