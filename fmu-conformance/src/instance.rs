//! One live `fmi2Component` of an [`Fmu`] under test, with status-returning wrappers of
//! every FMI call the suites make.

use super::*;

/// One live `fmi2Component` with its own logger. Freed on drop.
pub struct Instance<'a> {
    /// The FMU it belongs to.
    pub fmu: &'a Fmu,
    /// The component.
    pub c: fmi2Component,
    /// Everything it logged.
    pub rec: Recorder,
    pub(crate) freed: bool,
}

// SAFETY: FMI 2.0 lets an instance be used from any thread, one thread at a time; the
// recorder is Send + Sync and the library handles are plain function pointers.
unsafe impl Send for Instance<'_> {}

/// A value of any FMI type, for the generic setters of the suites.
pub use fmi2_host::Value;

impl Instance<'_> {
    /// The library.
    pub fn lib(&self) -> &Fmi2Library {
        &self.fmu.lib
    }

    /// Whether a logged message contains `needle`.
    pub fn logged(&self, needle: &str) -> bool {
        self.rec.contains(needle)
    }

    /// Whether one logged message contains every needle.
    pub fn logged_all(&self, needles: &[&str]) -> bool {
        self.rec
            .records()
            .iter()
            .any(|r| needles.iter().all(|n| r.message.contains(n)))
    }

    /// The log, for assertion messages.
    pub fn dump(&self) -> String {
        self.rec.dump()
    }

    /// `fmi2SetupExperiment`.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: live component.
        unsafe {
            (self.lib().fmi2SetupExperiment)(
                self.c,
                FMI2_FALSE,
                0.0,
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter(&self) -> fmi2Status {
        // SAFETY: live component.
        unsafe { (self.lib().fmi2EnterInitializationMode)(self.c) }
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit(&self) -> fmi2Status {
        // SAFETY: live component.
        unsafe { (self.lib().fmi2ExitInitializationMode)(self.c) }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: live component.
        unsafe { (self.lib().fmi2Terminate)(self.c) }
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: live component.
        unsafe { (self.lib().fmi2Reset)(self.c) }
    }

    /// Setup, enter and exit initialization; `Err` names the failing call.
    pub fn init(&self, start: f64, stop: Option<f64>) -> Result<(), String> {
        for (name, s) in [
            ("fmi2SetupExperiment", self.setup(start, stop)),
            ("fmi2EnterInitializationMode", self.enter()),
            ("fmi2ExitInitializationMode", self.exit()),
        ] {
            if s != OK {
                return Err(format!("{name} returned {s:?}: {}", self.dump()));
            }
        }
        Ok(())
    }

    /// `fmi2DoStep`.
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live component.
        unsafe { (self.lib().fmi2DoStep)(self.c, t, h, FMI2_TRUE) }
    }

    /// `fmi2SetReal`.
    pub fn set_real(&self, vr: &[u32], x: &[f64]) -> fmi2Status {
        assert_eq!(vr.len(), x.len());
        // SAFETY: arrays of vr.len() elements.
        unsafe { (self.lib().fmi2SetReal)(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&self, vr: &[u32], x: &[i32]) -> fmi2Status {
        assert_eq!(vr.len(), x.len());
        // SAFETY: arrays of vr.len() elements.
        unsafe { (self.lib().fmi2SetInteger)(self.c, vr.as_ptr(), vr.len(), x.as_ptr()) }
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&self, vr: &[u32], x: &[bool]) -> fmi2Status {
        assert_eq!(vr.len(), x.len());
        let b: Vec<fmi2Boolean> = x.iter().map(|&b| i32::from(b)).collect();
        // SAFETY: arrays of vr.len() elements.
        unsafe { (self.lib().fmi2SetBoolean)(self.c, vr.as_ptr(), vr.len(), b.as_ptr()) }
    }

    /// `fmi2SetString`.
    pub fn set_string(&self, vr: &[u32], x: &[&str]) -> fmi2Status {
        assert_eq!(vr.len(), x.len());
        let owned: Vec<CString> = x.iter().map(|s| CString::new(*s).unwrap()).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: arrays of vr.len() elements; the strings outlive the call.
        unsafe { (self.lib().fmi2SetString)(self.c, vr.as_ptr(), vr.len(), ptrs.as_ptr()) }
    }

    /// Set one variable by name with the setter of its type.
    pub fn set(&self, name: &str, value: Value) -> fmi2Status {
        let vr = [self.fmu.md.vr(name)];
        match value {
            Value::Real(x) => self.set_real(&vr, &[x]),
            Value::Integer(x) => self.set_integer(&vr, &[x]),
            Value::Boolean(x) => self.set_boolean(&vr, &[x]),
            Value::String(x) => self.set_string(&vr, &[&x]),
        }
    }

    /// Set a Real by name, panicking with the log if refused.
    pub fn set_r(&self, name: &str, x: f64) {
        let s = self.set(name, Value::Real(x));
        assert_eq!(s, OK, "setting {name} = {x}: {}", self.dump());
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vr: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vr.len()];
        // SAFETY: arrays of vr.len() elements.
        let s =
            unsafe { (self.lib().fmi2GetReal)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vr: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![i32::MIN; vr.len()];
        // SAFETY: arrays of vr.len() elements.
        let s =
            unsafe { (self.lib().fmi2GetInteger)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vr: &[u32]) -> (fmi2Status, Vec<bool>) {
        let mut out = vec![-1; vr.len()];
        // SAFETY: arrays of vr.len() elements.
        let s =
            unsafe { (self.lib().fmi2GetBoolean)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out.into_iter().map(|b| b != 0).collect())
    }

    /// `fmi2GetString` (copied out at once: the pointers live until the next call).
    pub fn get_string(&self, vr: &[u32]) -> (fmi2Status, Vec<String>) {
        let mut out: Vec<fmi2String> = vec![ptr::null(); vr.len()];
        // SAFETY: arrays of vr.len() elements.
        let s =
            unsafe { (self.lib().fmi2GetString)(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        let strings = out
            .iter()
            .map(|&p| {
                if p.is_null() {
                    String::from("<NULL>")
                } else {
                    // SAFETY: non-null pointers returned by the FMU are valid C strings
                    // until the next fmi2GetString on this instance.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect();
        (s, strings)
    }

    /// One Real by name, panicking with the log on a non-OK status.
    pub fn get_r(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(&[self.fmu.md.vr(name)]);
        assert_eq!(s, OK, "fmi2GetReal({name}): {}", self.dump());
        v[0]
    }

    /// `fmi2GetFMUstate` into `state` (NULL: a new state; else overwritten).
    pub fn get_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: live component, writable pointer.
        unsafe { (self.lib().fmi2GetFMUstate)(self.c, state) }
    }

    /// A new FMU state, panicking on failure.
    pub fn new_state(&self) -> fmi2FMUstate {
        let mut s = ptr::null_mut();
        assert_eq!(self.get_state(&mut s), OK, "{}", self.dump());
        s
    }

    /// `fmi2SetFMUstate`.
    ///
    /// The state pointer goes to the FMU unchecked on purpose: the suites pass NULL,
    /// foreign and live states, and refusing the first two is the FMU's job.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&self, state: fmi2FMUstate) -> fmi2Status {
        // SAFETY: live component; the state is one of this library or NULL.
        unsafe { (self.lib().fmi2SetFMUstate)(self.c, state) }
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: live component, writable pointer.
        unsafe { (self.lib().fmi2FreeFMUstate)(self.c, state) }
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    ///
    /// The state pointer goes to the FMU unchecked on purpose: the suites pass NULL,
    /// foreign and live states, and refusing the first two is the FMU's job.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&self, state: fmi2FMUstate) -> Result<Vec<u8>, fmi2Status> {
        let mut size = 0usize;
        // SAFETY: live component, writable size.
        let s = unsafe { (self.lib().fmi2SerializedFMUstateSize)(self.c, state, &mut size) };
        if s != OK {
            return Err(s);
        }
        let mut buf = vec![0u8; size];
        // SAFETY: buffer of `size` bytes.
        let s = unsafe {
            (self.lib().fmi2SerializeFMUstate)(self.c, state, buf.as_mut_ptr().cast(), size)
        };
        if s != OK {
            return Err(s);
        }
        Ok(buf)
    }

    /// `fmi2DeSerializeFMUstate`.
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut state = ptr::null_mut();
        // SAFETY: `bytes` readable for its length, `state` writable.
        let s = unsafe {
            (self.lib().fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr().cast::<c_char>(),
                bytes.len(),
                &mut state,
            )
        };
        (s, state)
    }

    /// `fmi2FreeInstance` now.
    pub fn free(mut self) {
        self.free_now();
    }

    fn free_now(&mut self) {
        if !self.freed {
            self.freed = true;
            // SAFETY: live component, freed exactly once.
            unsafe { (self.fmu.lib.fmi2FreeInstance)(self.c) };
        }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        self.free_now();
    }
}
