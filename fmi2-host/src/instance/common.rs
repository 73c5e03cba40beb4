//! The functions common to both interface types: experiment set-up, the mode changes,
//! get/set of the four types, debug logging and the FMU state.

use std::ffi::{CString, c_char};

use fmi2_types::ffi::*;

use super::{CallError, CallResult, Instance};
use crate::library::owned;

/// An FMU state of one instance (`fmi2FMUstate`), from [`Instance::get_fmu_state`] or
/// [`Instance::deserialize_fmu_state`]. Freed with [`Instance::free_fmu_state`] or when the
/// instance is dropped.
#[derive(Debug)]
pub struct FmuState(pub(crate) fmi2FMUstate);

/// Check that a value-reference slice and a value slice have the same length (both
/// instance kinds refuse a mismatch before any call).
#[inline]
pub(crate) fn same_len(f: &'static str, a: usize, b: usize) -> CallResult<()> {
    if a == b {
        Ok(())
    } else {
        Err(CallError::Refused(
            f,
            "value references and values differ in length",
        ))
    }
}

macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $field:ident, $cname:literal, $t:ty) => {
        $(#[$doc])*
        #[inline]
        pub fn $name(&mut self, vr: &[fmi2ValueReference], out: &mut [$t]) -> CallResult {
            self.live($cname)?;
            same_len($cname, vr.len(), out.len())?;
            // SAFETY: both slices hold vr.len() elements; `c` is live.
            let s = unsafe { (self.fns.$field)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
            self.check($cname, s)
        }
    };
}

macro_rules! setter {
    ($(#[$doc:meta])* $name:ident, $field:ident, $cname:literal, $t:ty) => {
        $(#[$doc])*
        #[inline]
        pub fn $name(&mut self, vr: &[fmi2ValueReference], values: &[$t]) -> CallResult {
            self.live($cname)?;
            same_len($cname, vr.len(), values.len())?;
            // SAFETY: both slices hold vr.len() elements; `c` is live.
            let s = unsafe { (self.fns.$field)(self.c, vr.as_ptr(), vr.len(), values.as_ptr()) };
            self.check($cname, s)
        }
    };
}

impl Instance {
    /// `fmi2SetDebugLogging(loggingOn, categories)`.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> CallResult {
        const F: &str = "fmi2SetDebugLogging";
        self.live(F)?;
        let f = self
            .fns
            .fmi2SetDebugLogging
            .ok_or(CallError::NotExported(F))?;
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c))
            .collect::<Result<_, _>>()
            .map_err(|_| CallError::Refused(F, "a category contains a NUL byte"))?;
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds `len` valid strings for the call.
        let s = unsafe { f(self.c, fmi2Boolean::from(on), ptrs.len(), ptrs.as_ptr()) };
        self.check(F, s)
    }

    /// `fmi2SetupExperiment(toleranceDefined, tolerance, startTime, stopTimeDefined,
    /// stopTime)`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> CallResult {
        const F: &str = "fmi2SetupExperiment";
        self.live(F)?;
        // SAFETY: `c` is live.
        let s = unsafe {
            (self.fns.fmi2SetupExperiment)(
                self.c,
                fmi2Boolean::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                fmi2Boolean::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        };
        self.check(F, s)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> CallResult {
        const F: &str = "fmi2EnterInitializationMode";
        self.live(F)?;
        // SAFETY: `c` is live.
        let s = unsafe { (self.fns.fmi2EnterInitializationMode)(self.c) };
        self.check(F, s)
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        const F: &str = "fmi2ExitInitializationMode";
        self.live(F)?;
        // SAFETY: `c` is live.
        let s = unsafe { (self.fns.fmi2ExitInitializationMode)(self.c) };
        self.check(F, s)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        const F: &str = "fmi2Terminate";
        self.live(F)?;
        // SAFETY: `c` is live.
        let s = unsafe { (self.fns.fmi2Terminate)(self.c) };
        self.check(F, s)
    }

    /// `fmi2Reset`.
    pub fn reset(&mut self) -> CallResult {
        const F: &str = "fmi2Reset";
        self.live(F)?;
        let f = self.fns.fmi2Reset.ok_or(CallError::NotExported(F))?;
        // SAFETY: `c` is live.
        let s = unsafe { f(self.c) };
        self.check(F, s)
    }

    getter!(
        /// `fmi2GetReal` into `out` (as long as `vr`).
        get_real, fmi2GetReal, "fmi2GetReal", fmi2Real
    );
    getter!(
        /// `fmi2GetInteger` into `out` (also for enumerations).
        get_integer, fmi2GetInteger, "fmi2GetInteger", fmi2Integer
    );
    getter!(
        /// `fmi2GetBoolean` into `out` (0 false, anything else true).
        get_boolean, fmi2GetBoolean, "fmi2GetBoolean", fmi2Boolean
    );
    setter!(
        /// `fmi2SetReal`.
        set_real, fmi2SetReal, "fmi2SetReal", fmi2Real
    );
    setter!(
        /// `fmi2SetInteger` (also for enumerations).
        set_integer, fmi2SetInteger, "fmi2SetInteger", fmi2Integer
    );
    setter!(
        /// `fmi2SetBoolean` (pass 0 or 1).
        set_boolean, fmi2SetBoolean, "fmi2SetBoolean", fmi2Boolean
    );

    /// `fmi2GetString`, copied into `out` (as long as `vr`); a NULL string from the FMU
    /// is an error. Reuses `out`'s buffers and an internal pointer buffer.
    pub fn get_string(&mut self, vr: &[fmi2ValueReference], out: &mut [String]) -> CallResult {
        const F: &str = "fmi2GetString";
        self.live(F)?;
        same_len(F, vr.len(), out.len())?;
        self.str_ptrs.clear();
        self.str_ptrs.resize(vr.len(), std::ptr::null());
        // SAFETY: both arrays hold vr.len() elements; `c` is live.
        let s = unsafe {
            (self.fns.fmi2GetString)(self.c, vr.as_ptr(), vr.len(), self.str_ptrs.as_mut_ptr())
        };
        let st = self.check(F, s)?;
        for (o, &p) in out.iter_mut().zip(&self.str_ptrs) {
            if p.is_null() {
                return Err(CallError::Refused(F, "the FMU returned a NULL string"));
            }
            o.clear();
            // SAFETY: non-NULL, zero-terminated and valid until the next call (FMI 2.0).
            o.push_str(&unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy());
        }
        Ok(st)
    }

    /// `fmi2SetString` (the strings are copied into C strings for the call).
    pub fn set_string(&mut self, vr: &[fmi2ValueReference], values: &[&str]) -> CallResult {
        const F: &str = "fmi2SetString";
        self.live(F)?;
        same_len(F, vr.len(), values.len())?;
        let owned: Vec<CString> = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<Result<_, _>>()
            .map_err(|_| CallError::Refused(F, "a string contains a NUL byte"))?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both arrays hold vr.len() elements, the strings live for the call.
        let s = unsafe { (self.fns.fmi2SetString)(self.c, vr.as_ptr(), vr.len(), ptrs.as_ptr()) };
        self.check(F, s)
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_fmu_state(&mut self) -> CallResult<FmuState> {
        const F: &str = "fmi2GetFMUstate";
        self.live(F)?;
        let f = self.fns.fmi2GetFMUstate.ok_or(CallError::NotExported(F))?;
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `st` is a valid out-pointer (NULL asks for a new state).
        let s = unsafe { f(self.c, &mut st) };
        self.check(F, s)?;
        if st.is_null() {
            return Err(CallError::Refused(F, "the FMU returned a NULL state"));
        }
        self.states.push(st);
        Ok(FmuState(st))
    }

    /// `fmi2GetFMUstate` into an existing state (overwriting it).
    pub fn update_fmu_state(&mut self, state: &mut FmuState) -> CallResult {
        const F: &str = "fmi2GetFMUstate";
        self.live(F)?;
        let f = self.fns.fmi2GetFMUstate.ok_or(CallError::NotExported(F))?;
        let before = state.0;
        // SAFETY: `state` belongs to this instance.
        let s = unsafe { f(self.c, &mut state.0) };
        if state.0 != before {
            // The FMU replaced the pointer: track the new one.
            self.states.retain(|&p| p != before);
            if !state.0.is_null() {
                self.states.push(state.0);
            }
        }
        self.check(F, s)
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> CallResult {
        const F: &str = "fmi2SetFMUstate";
        self.live(F)?;
        let f = self.fns.fmi2SetFMUstate.ok_or(CallError::NotExported(F))?;
        if !self.states.contains(&state.0) {
            return Err(CallError::Refused(
                F,
                "the state belongs to another instance",
            ));
        }
        // SAFETY: `state` is a live state of this instance.
        let s = unsafe { f(self.c, state.0) };
        self.check(F, s)
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_fmu_state(&mut self, state: FmuState) -> CallResult {
        const F: &str = "fmi2FreeFMUstate";
        self.live(F)?;
        let f = self.fns.fmi2FreeFMUstate.ok_or(CallError::NotExported(F))?;
        let Some(i) = self.states.iter().position(|&p| p == state.0) else {
            return Err(CallError::Refused(
                F,
                "the state belongs to another instance",
            ));
        };
        self.states.swap_remove(i);
        let mut p = state.0;
        // SAFETY: a live state of this instance, freed once.
        let s = unsafe { f(self.c, &mut p) };
        self.check(F, s)
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> CallResult<Vec<u8>> {
        const F: &str = "fmi2SerializeFMUstate";
        self.live(F)?;
        let size_f = self
            .fns
            .fmi2SerializedFMUstateSize
            .ok_or(CallError::NotExported("fmi2SerializedFMUstateSize"))?;
        let ser = self
            .fns
            .fmi2SerializeFMUstate
            .ok_or(CallError::NotExported(F))?;
        if !self.states.contains(&state.0) {
            return Err(CallError::Refused(
                F,
                "the state belongs to another instance",
            ));
        }
        let mut n = 0usize;
        // SAFETY: valid out-pointer; a live state.
        let s = unsafe { size_f(self.c, state.0, &mut n) };
        self.check("fmi2SerializedFMUstateSize", s)?;
        // Bound what a hostile size can make the host allocate.
        if n > (1 << 31) {
            return Err(CallError::Refused(F, "the FMU asks for more than 2 GiB"));
        }
        let mut buf = vec![0u8; n];
        // SAFETY: `buf` holds `n` bytes.
        let s = unsafe { ser(self.c, state.0, buf.as_mut_ptr().cast(), n) };
        self.check(F, s)?;
        Ok(buf)
    }

    /// `fmi2DeSerializeFMUstate` into a new state.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> CallResult<FmuState> {
        const F: &str = "fmi2DeSerializeFMUstate";
        self.live(F)?;
        let f = self
            .fns
            .fmi2DeSerializeFMUstate
            .ok_or(CallError::NotExported(F))?;
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` holds `len` bytes; `st` is a valid out-pointer.
        let s = unsafe { f(self.c, bytes.as_ptr().cast(), bytes.len(), &mut st) };
        self.check(F, s)?;
        if st.is_null() {
            return Err(CallError::Refused(F, "the FMU returned a NULL state"));
        }
        self.states.push(st);
        Ok(FmuState(st))
    }

    /// `fmi2GetDirectionalDerivative(unknowns, knowns, dvKnown, dvUnknown)`.
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> CallResult {
        const F: &str = "fmi2GetDirectionalDerivative";
        self.live(F)?;
        let f = self
            .fns
            .fmi2GetDirectionalDerivative
            .ok_or(CallError::NotExported(F))?;
        same_len(F, knowns.len(), dv_known.len())?;
        same_len(F, unknowns.len(), dv_unknown.len())?;
        // SAFETY: every array has the length passed with it.
        let s = unsafe {
            f(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        self.check(F, s)
    }
}

/// Copy a status string the FMU returned (used by the co-simulation status functions).
pub(crate) fn status_string(p: fmi2String) -> Option<String> {
    owned(p)
}
