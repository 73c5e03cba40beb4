//! A minimal host-side handle on one FMU instance, over the exported functions of either
//! a loaded shared library ([`Fns::from_library`]) or an FMU crate's rlib linked into the
//! test or benchmark ([`rlib_fns!`](crate::rlib_fns)), for benchmarks and allocation
//! counts that must go through the real `fmi2*` exports.

use std::ffi::CString;

use crate::{Fmi2Library, Recorder};
use fmi2_host::ffi::*;

/// The exports a co-simulation host needs per step, plus instantiation.
#[derive(Clone, Copy)]
pub struct Fns {
    /// `fmi2Instantiate`
    pub instantiate: fmi2InstantiateTYPE,
    /// `fmi2FreeInstance`
    pub free_instance: fmi2FreeInstanceTYPE,
    /// `fmi2SetupExperiment`
    pub setup_experiment: fmi2SetupExperimentTYPE,
    /// `fmi2EnterInitializationMode`
    pub enter_initialization_mode: fmi2ComponentOnlyTYPE,
    /// `fmi2ExitInitializationMode`
    pub exit_initialization_mode: fmi2ComponentOnlyTYPE,
    /// `fmi2DoStep`
    pub do_step: fmi2DoStepTYPE,
    /// `fmi2GetReal`
    pub get_real: fmi2GetRealTYPE,
    /// `fmi2SetReal`
    pub set_real: fmi2SetRealTYPE,
    /// `fmi2GetInteger`
    pub get_integer: fmi2GetIntegerTYPE,
    /// `fmi2SetInteger`
    pub set_integer: fmi2SetIntegerTYPE,
    /// `fmi2SetBoolean`
    pub set_boolean: fmi2SetBooleanTYPE,
}

impl Fns {
    /// The functions of a loaded shared library (keep `lib` alive while they are used).
    pub fn from_library(lib: &Fmi2Library) -> Fns {
        Fns {
            instantiate: lib.fmi2Instantiate,
            free_instance: lib.fmi2FreeInstance,
            setup_experiment: lib.fmi2SetupExperiment,
            enter_initialization_mode: lib.fmi2EnterInitializationMode,
            exit_initialization_mode: lib.fmi2ExitInitializationMode,
            do_step: lib.fmi2DoStep,
            get_real: lib.fmi2GetReal,
            set_real: lib.fmi2SetReal,
            get_integer: lib.fmi2GetInteger,
            set_integer: lib.fmi2SetInteger,
            set_boolean: lib.fmi2SetBoolean,
        }
    }
}

/// [`Fns`] of the `fmi2*` symbols linked into this binary, i.e. the exports of the one
/// FMU crate whose rlib it links (name it, e.g. `use armplant as _;`, so it is linked).
/// Expand it in a test or benchmark, never in a library.
#[macro_export]
macro_rules! rlib_fns {
    () => {{
        use $crate::{
            fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Integer, fmi2Real, fmi2Status,
            fmi2String, fmi2Type, fmi2ValueReference,
        };
        #[allow(non_snake_case)]
        unsafe extern "C" {
            fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                res: fmi2String,
                cb: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging: fmi2Boolean,
            ) -> fmi2Component;
            fn fmi2FreeInstance(c: fmi2Component);
            fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status;
            fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status;
            fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status;
            fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status;
            fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status;
            fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status;
            fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status;
            fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status;
            fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status;
        }
        $crate::slave::Fns {
            instantiate: fmi2Instantiate,
            free_instance: fmi2FreeInstance,
            setup_experiment: fmi2SetupExperiment,
            enter_initialization_mode: fmi2EnterInitializationMode,
            exit_initialization_mode: fmi2ExitInitializationMode,
            do_step: fmi2DoStep,
            get_real: fmi2GetReal,
            set_real: fmi2SetReal,
            get_integer: fmi2GetInteger,
            set_integer: fmi2SetInteger,
            set_boolean: fmi2SetBoolean,
        }
    }};
}

/// One co-simulation instance driven through [`Fns`]; freed on drop. Every call asserts
/// `fmi2OK` (this is test and benchmark support).
pub struct Slave<'a> {
    fns: Fns,
    c: fmi2Component,
    t0: f64,
    steps: u64,
    _logger: &'a Recorder,
}

fn ok(what: &str, s: fmi2Status, rec: &Recorder) {
    assert!(
        s == fmi2Status::fmi2OK,
        "{what} returned {s:?}:\n{}",
        rec.dump()
    );
}

impl<'a> Slave<'a> {
    /// `fmi2Instantiate` (co-simulation, not visible, logging off) with `rec`'s logger.
    pub fn instantiate(
        fns: Fns,
        name: &str,
        guid: &str,
        resource_uri: Option<&str>,
        rec: &'a Recorder,
    ) -> Slave<'a> {
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let res = resource_uri.map(|r| CString::new(r).unwrap());
        let cb = rec.callbacks();
        // SAFETY: valid zero-terminated strings and callbacks; the callbacks' environment
        // (the recorder) outlives the instance (`'a`).
        let c = unsafe {
            (fns.instantiate)(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                res.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                &cb,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed:\n{}", rec.dump());
        Slave {
            fns,
            c,
            t0: 0.0,
            steps: 0,
            _logger: rec,
        }
    }

    /// `fmi2SetReal`.
    pub fn set_reals(&mut self, vr: &[u32], v: &[f64]) {
        assert_eq!(vr.len(), v.len());
        // SAFETY: both arrays hold `vr.len()` elements; `c` is live.
        let s = unsafe { (self.fns.set_real)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) };
        ok("fmi2SetReal", s, self._logger);
    }

    /// `fmi2GetReal` into `out`.
    pub fn get_reals(&mut self, vr: &[u32], out: &mut [f64]) {
        assert_eq!(vr.len(), out.len());
        // SAFETY: both arrays hold `vr.len()` elements; `c` is live.
        let s = unsafe { (self.fns.get_real)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        ok("fmi2GetReal", s, self._logger);
    }

    /// `fmi2SetInteger`.
    pub fn set_integers(&mut self, vr: &[u32], v: &[i32]) {
        assert_eq!(vr.len(), v.len());
        // SAFETY: both arrays hold `vr.len()` elements; `c` is live.
        let s = unsafe { (self.fns.set_integer)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) };
        ok("fmi2SetInteger", s, self._logger);
    }

    /// `fmi2GetInteger` of one variable.
    pub fn get_integer(&mut self, vr: u32) -> i32 {
        let mut v = 0;
        // SAFETY: one element each; `c` is live.
        let s = unsafe { (self.fns.get_integer)(self.c, &vr, 1, &mut v) };
        ok("fmi2GetInteger", s, self._logger);
        v
    }

    /// `fmi2SetBoolean`.
    pub fn set_booleans(&mut self, vr: &[u32], v: &[bool]) {
        assert_eq!(vr.len(), v.len());
        let v: Vec<fmi2Boolean> = v.iter().map(|&b| fmi2Boolean::from(b)).collect();
        // SAFETY: both arrays hold `vr.len()` elements; `c` is live.
        let s = unsafe { (self.fns.set_boolean)(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) };
        ok("fmi2SetBoolean", s, self._logger);
    }

    /// `fmi2SetupExperiment(start, no stop time)`, enter and exit initialization mode.
    pub fn initialize(&mut self, start: f64) {
        let s = self.try_initialize(start);
        ok("fmi2ExitInitializationMode", s, self._logger);
    }

    /// Like [`Slave::initialize`] but returns the status of `fmi2ExitInitializationMode`
    /// instead of asserting it (for parameter validation tests; the message is in the
    /// recorder).
    pub fn try_initialize(&mut self, start: f64) -> fmi2Status {
        // SAFETY: `c` is live.
        let s = unsafe {
            let s = (self.fns.setup_experiment)(self.c, FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0);
            ok("fmi2SetupExperiment", s, self._logger);
            ok(
                "fmi2EnterInitializationMode",
                (self.fns.enter_initialization_mode)(self.c),
                self._logger,
            );
            (self.fns.exit_initialization_mode)(self.c)
        };
        self.t0 = start;
        self.steps = 0;
        s
    }

    /// `fmi2DoStep(t, h)` from the current communication point t = start + k·h.
    #[inline]
    pub fn do_step(&mut self, h: f64) {
        let t = self.t0 + self.steps as f64 * h;
        // SAFETY: `c` is live.
        let s = unsafe { (self.fns.do_step)(self.c, t, h, FMI2_TRUE) };
        ok("fmi2DoStep", s, self._logger);
        self.steps += 1;
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` was returned by fmi2Instantiate and is freed once.
        unsafe { (self.fns.free_instance)(self.c) }
    }
}
