//! Test support for FMI 2.0 co-simulation slaves.
//!
//! * [`Recorder`]: a real C variadic logger (compiled from `logger.c`) that records every
//!   message an FMU sends, so tests can assert on statuses, categories and texts.
//! * [`Fmi2Library`]: every exported function of a built FMU shared library, resolved
//!   with `libloading`, to drive the binary exactly as a host would.

#![allow(non_snake_case)]

use std::ffi::{CStr, c_char, c_int, c_void};
use std::path::Path;
use std::sync::{Arc, Mutex};

pub mod alloc;

pub use fmi2_slave::ffi::*;

/// One message received by the logger.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRecord {
    /// Instance name passed by the FMU.
    pub instance: String,
    /// Status code (0 OK … 4 Fatal).
    pub status: i32,
    /// Log category.
    pub category: String,
    /// The formatted message.
    pub message: String,
}

type Sink = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

#[repr(C)]
struct Env {
    sink: Sink,
    user: *const Mutex<Vec<LogRecord>>,
}

unsafe extern "C" {
    fn fmi2_testkit_logger(
        env: fmi2ComponentEnvironment,
        instance: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        format: fmi2String,
        ...
    );
}

/// # Safety
/// Called only by `logger.c` with the `user` pointer of a live [`Recorder`] and valid
/// (or NULL) strings.
unsafe extern "C" fn sink(
    user: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            // SAFETY: non-null strings from the C logger are zero-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: `user` is the Recorder's `Arc<Mutex<..>>` payload, alive while the Recorder is.
    let records = unsafe { &*user.cast::<Mutex<Vec<LogRecord>>>() };
    let rec = LogRecord {
        instance: text(instance),
        status,
        category: text(category),
        message: text(message),
    };
    if let Ok(mut r) = records.lock() {
        r.push(rec);
    }
}

/// Records everything the FMU logs. Keep it alive longer than the instances using it.
pub struct Recorder {
    env: Box<Env>,
    records: Arc<Mutex<Vec<LogRecord>>>,
}

// SAFETY: the env only points into the Arc'd, Mutex-protected record list.
unsafe impl Send for Recorder {}
// SAFETY: as above; all access to the records goes through the Mutex.
unsafe impl Sync for Recorder {}

impl Default for Recorder {
    fn default() -> Self {
        Self::new()
    }
}

impl Recorder {
    /// A recorder with no messages.
    pub fn new() -> Self {
        let records = Arc::new(Mutex::new(Vec::new()));
        let env = Box::new(Env {
            sink,
            user: Arc::as_ptr(&records),
        });
        Recorder { env, records }
    }

    /// Callbacks to pass to `fmi2Instantiate` (memory functions NULL, as allowed).
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: Some(fmi2_testkit_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: (&*self.env as *const Env).cast_mut().cast(),
        }
    }

    /// Remove and return the recorded messages.
    pub fn take(&self) -> Vec<LogRecord> {
        std::mem::take(&mut *self.records.lock().unwrap())
    }

    /// A copy of the recorded messages.
    pub fn records(&self) -> Vec<LogRecord> {
        self.records.lock().unwrap().clone()
    }

    /// Whether some message contains `needle`.
    pub fn contains(&self, needle: &str) -> bool {
        self.records
            .lock()
            .unwrap()
            .iter()
            .any(|r| r.message.contains(needle))
    }

    /// All messages joined by newlines (for assertion messages).
    pub fn dump(&self) -> String {
        self.records
            .lock()
            .unwrap()
            .iter()
            .map(|r| format!("[{}|{}|{}] {}", r.instance, r.status, r.category, r.message))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

macro_rules! library {
    ($($field:ident : $ty:ty = $sym:literal,)*) => {
        /// Every FMI 2.0 common and co-simulation export of a loaded shared library.
        #[allow(non_snake_case)]
        pub struct Fmi2Library {
            _lib: libloading::Library,
            $(
                #[doc = concat!("`", $sym, "`")]
                pub $field: $ty,
            )*
        }

        impl Fmi2Library {
            /// Load `path` and resolve every function; a missing export is an error.
            pub fn load(path: &Path) -> Result<Fmi2Library, String> {
                // SAFETY: loading a library runs its initializers; ours have none beyond
                // Rust's runtime setup.
                let lib = unsafe { libloading::Library::new(path) }
                    .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
                $(
                    // SAFETY: the symbol is declared with the FMI 2.0 type it must have.
                    let $field: $ty = *unsafe { lib.get::<$ty>(concat!($sym, "\0").as_bytes()) }
                        .map_err(|e| format!("{} does not export {}: {e}", path.display(), $sym))?;
                )*
                Ok(Fmi2Library { _lib: lib, $($field,)* })
            }
        }
    };
}

library! {
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    fmi2GetVersion: fmi2GetVersionTYPE = "fmi2GetVersion",
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    fmi2Instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    fmi2FreeInstance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    fmi2SetupExperiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    fmi2EnterInitializationMode: fmi2ComponentOnlyTYPE = "fmi2EnterInitializationMode",
    fmi2ExitInitializationMode: fmi2ComponentOnlyTYPE = "fmi2ExitInitializationMode",
    fmi2Terminate: fmi2ComponentOnlyTYPE = "fmi2Terminate",
    fmi2Reset: fmi2ComponentOnlyTYPE = "fmi2Reset",
    fmi2GetReal: fmi2GetRealTYPE = "fmi2GetReal",
    fmi2GetInteger: fmi2GetIntegerTYPE = "fmi2GetInteger",
    fmi2GetBoolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    fmi2GetString: fmi2GetStringTYPE = "fmi2GetString",
    fmi2SetReal: fmi2SetRealTYPE = "fmi2SetReal",
    fmi2SetInteger: fmi2SetIntegerTYPE = "fmi2SetInteger",
    fmi2SetBoolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    fmi2SetString: fmi2SetStringTYPE = "fmi2SetString",
    fmi2GetFMUstate: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    fmi2SetFMUstate: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    fmi2DoStep: fmi2DoStepTYPE = "fmi2DoStep",
    fmi2CancelStep: fmi2ComponentOnlyTYPE = "fmi2CancelStep",
    fmi2GetStatus: fmi2GetStatusTYPE = "fmi2GetStatus",
    fmi2GetRealStatus: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    fmi2GetStringStatus: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
}

pub mod slave;
