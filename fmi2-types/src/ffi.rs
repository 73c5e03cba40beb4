//! The C types of the FMI 2.0 API (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), defined
//! here once for both sides (no bindgen): the export layer checks every exported function
//! against the `*TYPE` aliases below at compile time, and the host layer resolves the
//! symbols of a loaded FMU with the same aliases.
#![allow(non_camel_case_types, non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// Opaque pointer to an FMU instance.
pub type fmi2Component = *mut c_void;
/// Opaque pointer to the environment, passed back to the callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// Opaque pointer to a saved FMU state.
pub type fmi2FMUstate = *mut c_void;
/// Value reference of a variable.
pub type fmi2ValueReference = c_uint;
/// Real value.
pub type fmi2Real = f64;
/// Integer value.
pub type fmi2Integer = c_int;
/// Boolean value (0 = false, otherwise true).
pub type fmi2Boolean = c_int;
/// Character.
pub type fmi2Char = c_char;
/// Zero-terminated string.
pub type fmi2String = *const fmi2Char;
/// Byte of a serialized FMU state.
pub type fmi2Byte = c_char;

/// `fmi2True`.
pub const FMI2_TRUE: fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: fmi2Boolean = 0;

/// `fmi2Status`, as the C `int` it is on the wire.
///
/// A transparent integer rather than a Rust enum: a foreign FMU (or host) may return any
/// `int`, and reading an out-of-range value into a Rust enum would be undefined
/// behaviour. The associated constants keep the C names, so `fmi2Status::fmi2OK` reads as
/// in C and works in patterns; [`fmi2Status::name`] gives the text of any value.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct fmi2Status(pub c_int);

#[allow(non_upper_case_globals)]
impl fmi2Status {
    /// All well.
    pub const fmi2OK: fmi2Status = fmi2Status(0);
    /// Things are not quite right; the logger was called.
    pub const fmi2Warning: fmi2Status = fmi2Status(1);
    /// The step was discarded.
    pub const fmi2Discard: fmi2Status = fmi2Status(2);
    /// The instance cannot continue (until reset or a state restore).
    pub const fmi2Error: fmi2Status = fmi2Status(3);
    /// All instances are corrupted.
    pub const fmi2Fatal: fmi2Status = fmi2Status(4);
    /// Asynchronous step still running.
    pub const fmi2Pending: fmi2Status = fmi2Status(5);

    /// The C name of a defined status, or `None` for any other integer.
    pub const fn known_name(self) -> Option<&'static str> {
        Some(match self.0 {
            0 => "fmi2OK",
            1 => "fmi2Warning",
            2 => "fmi2Discard",
            3 => "fmi2Error",
            4 => "fmi2Fatal",
            5 => "fmi2Pending",
            _ => return None,
        })
    }

    /// The C name, or `"invalid status"` for an integer outside 0..=5.
    pub const fn name(self) -> &'static str {
        match self.known_name() {
            Some(n) => n,
            None => "invalid status",
        }
    }

    /// Whether this is one of the six statuses FMI 2.0 defines.
    pub const fn is_valid(self) -> bool {
        self.known_name().is_some()
    }
}

impl std::fmt::Display for fmi2Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.known_name() {
            Some(n) => f.write_str(n),
            None => write!(f, "invalid status {}", self.0),
        }
    }
}

/// `fmi2Type`, as an integer: a C caller may pass any value.
pub type fmi2Type = c_int;
/// `fmi2ModelExchange`.
pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
/// `fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: fmi2Type = 1;

/// `fmi2StatusKind`, as an integer: a C caller may pass any value.
pub type fmi2StatusKind = c_int;
/// `fmi2DoStepStatus`.
pub const FMI2_DO_STEP_STATUS: fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub const FMI2_PENDING_STATUS: fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub const FMI2_TERMINATED: fmi2StatusKind = 3;

/// `fmi2CallbackLogger`: variadic, printf-style. We always pass `"%s", message`.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory`.
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory`.
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// `fmi2StepFinished`.
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// Message sink; required.
    pub logger: fmi2CallbackLogger,
    /// Unused: this FMU allocates with Rust's allocator (`canNotUseMemoryManagementFunctions`).
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Unused, see `allocateMemory`.
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Unused: no asynchronous steps.
    pub stepFinished: fmi2StepFinished,
    /// Passed back to `logger`.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// `fmi2GetTypesPlatformTYPE`.
pub type fmi2GetTypesPlatformTYPE = unsafe extern "C" fn() -> *const c_char;
/// `fmi2GetVersionTYPE`.
pub type fmi2GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
/// `fmi2SetDebugLoggingTYPE`.
pub type fmi2SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
/// `fmi2InstantiateTYPE`.
pub type fmi2InstantiateTYPE = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
/// `fmi2FreeInstanceTYPE`.
pub type fmi2FreeInstanceTYPE = unsafe extern "C" fn(fmi2Component);
/// `fmi2SetupExperimentTYPE`.
pub type fmi2SetupExperimentTYPE = unsafe extern "C" fn(
    fmi2Component,
    fmi2Boolean,
    fmi2Real,
    fmi2Real,
    fmi2Boolean,
    fmi2Real,
) -> fmi2Status;
/// `fmi2EnterInitializationModeTYPE` (also Exit, Terminate, Reset, CancelStep).
pub type fmi2ComponentOnlyTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
/// The eight value accessors share one signature but for the element type and whether the
/// buffer is read or written; one macro spells it once.
macro_rules! value_accessor_types {
    ($($get:ident, $set:ident: $t:ty;)*) => {$(
        #[doc = concat!("`", stringify!($get), "`.")]
        pub type $get = unsafe extern "C" fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *mut $t,
        ) -> fmi2Status;
        #[doc = concat!("`", stringify!($set), "`.")]
        pub type $set = unsafe extern "C" fn(
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const $t,
        ) -> fmi2Status;
    )*};
}
value_accessor_types! {
    fmi2GetRealTYPE, fmi2SetRealTYPE: fmi2Real;
    fmi2GetIntegerTYPE, fmi2SetIntegerTYPE: fmi2Integer;
    fmi2GetBooleanTYPE, fmi2SetBooleanTYPE: fmi2Boolean;
    fmi2GetStringTYPE, fmi2SetStringTYPE: fmi2String;
}
/// `fmi2GetFMUstateTYPE`.
pub type fmi2GetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
/// `fmi2SetFMUstateTYPE`.
pub type fmi2SetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
/// `fmi2FreeFMUstateTYPE`.
pub type fmi2FreeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
/// `fmi2SerializedFMUstateSizeTYPE`.
pub type fmi2SerializedFMUstateSizeTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
/// `fmi2SerializeFMUstateTYPE`.
pub type fmi2SerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
/// `fmi2DeSerializeFMUstateTYPE`.
pub type fmi2DeSerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
/// `fmi2GetDirectionalDerivativeTYPE`.
pub type fmi2GetDirectionalDerivativeTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
    *mut fmi2Real,
) -> fmi2Status;
/// `fmi2SetRealInputDerivativesTYPE`.
pub type fmi2SetRealInputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
/// `fmi2GetRealOutputDerivativesTYPE`.
pub type fmi2GetRealOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *mut fmi2Real,
) -> fmi2Status;
/// `fmi2DoStepTYPE`.
pub type fmi2DoStepTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
/// The five status queries differ only in the type of the value they return.
macro_rules! status_query_types {
    ($($name:ident: $t:ty;)*) => {$(
        #[doc = concat!("`", stringify!($name), "`.")]
        pub type $name = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut $t) -> fmi2Status;
    )*};
}
status_query_types! {
    fmi2GetStatusTYPE: fmi2Status;
    fmi2GetRealStatusTYPE: fmi2Real;
    fmi2GetIntegerStatusTYPE: fmi2Integer;
    fmi2GetBooleanStatusTYPE: fmi2Boolean;
    fmi2GetStringStatusTYPE: fmi2String;
}
