//! `export_fmi2_cs!`: the exported C symbols, each a one-line forward to [`crate::api`],
//! each checked against its FMI 2.0 function type at compile time.

/// Export every FMI 2.0 common and co-simulation function for the model type `$model`.
///
/// Use once, at the root of the FMU's cdylib crate.
#[macro_export]
macro_rules! export_fmi2_cs {
    ($model:ty) => {
        #[allow(non_snake_case)]
        mod __fmi2_exports {
            use super::*;
            use ::std::ffi::c_char;
            use $crate::api;
            use $crate::ffi::*;

            /// FMI 2.0 `fmi2GetTypesPlatform`.
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                api::get_types_platform()
            }
            /// FMI 2.0 `fmi2GetVersion`.
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                api::get_version()
            }
            /// FMI 2.0 `fmi2SetDebugLogging`.
            ///
            /// # Safety
            /// FMI 2.0 calling conventions: valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_debug_logging::<$model>(c, on, n, cats) }
            }
            /// FMI 2.0 `fmi2Instantiate`.
            ///
            /// # Safety
            /// FMI 2.0 calling conventions: valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                res: fmi2String,
                cb: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: forwarded FMI contract.
                unsafe { api::instantiate::<$model>(name, ty, guid, res, cb, visible, logging) }
            }
            /// FMI 2.0 `fmi2FreeInstance`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: forwarded FMI contract.
                unsafe { api::free_instance::<$model>(c) }
            }
            /// FMI 2.0 `fmi2SetupExperiment`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe {
                    api::setup_experiment::<$model>(c, tol_defined, tol, start, stop_defined, stop)
                }
            }
            /// FMI 2.0 `fmi2EnterInitializationMode`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::enter_initialization_mode::<$model>(c) }
            }
            /// FMI 2.0 `fmi2ExitInitializationMode`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::exit_initialization_mode::<$model>(c) }
            }
            /// FMI 2.0 `fmi2Terminate`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::terminate::<$model>(c) }
            }
            /// FMI 2.0 `fmi2Reset`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::reset::<$model>(c) }
            }
            /// FMI 2.0 `fmi2GetReal`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_real::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2GetInteger`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_integer::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2GetBoolean`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_boolean::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2GetString`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_string::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2SetReal`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_real::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2SetInteger`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_integer::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2SetBoolean`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_boolean::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2SetString`.
            ///
            /// # Safety
            /// Arrays of `nvr` elements or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_string::<$model>(c, vr, nvr, value) }
            }
            /// FMI 2.0 `fmi2GetFMUstate`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_fmu_state::<$model>(c, s) }
            }
            /// FMI 2.0 `fmi2SetFMUstate`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_fmu_state::<$model>(c, s) }
            }
            /// FMI 2.0 `fmi2FreeFMUstate`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::free_fmu_state::<$model>(c, s) }
            }
            /// FMI 2.0 `fmi2SerializedFMUstateSize`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::serialized_fmu_state_size::<$model>(c, s, size) }
            }
            /// FMI 2.0 `fmi2SerializeFMUstate`.
            ///
            /// # Safety
            /// Valid pointers or NULL; `bytes` holds `size` bytes.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::serialize_fmu_state::<$model>(c, s, bytes, size) }
            }
            /// FMI 2.0 `fmi2DeSerializeFMUstate`.
            ///
            /// # Safety
            /// Valid pointers or NULL; `bytes` holds `size` bytes.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::de_serialize_fmu_state::<$model>(c, bytes, size, s) }
            }
            /// FMI 2.0 `fmi2GetDirectionalDerivative` (not provided: returns fmi2Error).
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _u: *const fmi2ValueReference,
                _nu: usize,
                _k: *const fmi2ValueReference,
                _nk: usize,
                _dk: *const fmi2Real,
                _du: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_directional_derivative::<$model>(c) }
            }
            /// FMI 2.0 `fmi2SetRealInputDerivatives` (not provided: returns fmi2Error).
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::set_real_input_derivatives::<$model>(c) }
            }
            /// FMI 2.0 `fmi2GetRealOutputDerivatives` (not provided: returns fmi2Error).
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_real_output_derivatives::<$model>(c) }
            }
            /// FMI 2.0 `fmi2DoStep`.
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::do_step::<$model>(c, t, h, no_prior) }
            }
            /// FMI 2.0 `fmi2CancelStep` (no asynchronous steps: always illegal).
            ///
            /// # Safety
            /// `c` NULL or a live instance.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::cancel_step::<$model>(c) }
            }
            /// FMI 2.0 `fmi2GetStatus`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_status::<$model>(c, kind, value) }
            }
            /// FMI 2.0 `fmi2GetRealStatus`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_real_status::<$model>(c, kind, value) }
            }
            /// FMI 2.0 `fmi2GetIntegerStatus`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_integer_status::<$model>(c, kind, value) }
            }
            /// FMI 2.0 `fmi2GetBooleanStatus`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_boolean_status::<$model>(c, kind, value) }
            }
            /// FMI 2.0 `fmi2GetStringStatus`.
            ///
            /// # Safety
            /// Valid pointers or NULL.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: forwarded FMI contract.
                unsafe { api::get_string_status::<$model>(c, kind, value) }
            }

            // Every export has exactly the FMI 2.0 signature.
            const _: () = {
                let _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
                let _: fmi2GetVersionTYPE = fmi2GetVersion;
                let _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
                let _: fmi2InstantiateTYPE = fmi2Instantiate;
                let _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
                let _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
                let _: fmi2ComponentOnlyTYPE = fmi2EnterInitializationMode;
                let _: fmi2ComponentOnlyTYPE = fmi2ExitInitializationMode;
                let _: fmi2ComponentOnlyTYPE = fmi2Terminate;
                let _: fmi2ComponentOnlyTYPE = fmi2Reset;
                let _: fmi2GetRealTYPE = fmi2GetReal;
                let _: fmi2GetIntegerTYPE = fmi2GetInteger;
                let _: fmi2GetBooleanTYPE = fmi2GetBoolean;
                let _: fmi2GetStringTYPE = fmi2GetString;
                let _: fmi2SetRealTYPE = fmi2SetReal;
                let _: fmi2SetIntegerTYPE = fmi2SetInteger;
                let _: fmi2SetBooleanTYPE = fmi2SetBoolean;
                let _: fmi2SetStringTYPE = fmi2SetString;
                let _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;
                let _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;
                let _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;
                let _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;
                let _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;
                let _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;
                let _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;
                let _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;
                let _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;
                let _: fmi2DoStepTYPE = fmi2DoStep;
                let _: fmi2ComponentOnlyTYPE = fmi2CancelStep;
                let _: fmi2GetStatusTYPE = fmi2GetStatus;
                let _: fmi2GetRealStatusTYPE = fmi2GetRealStatus;
                let _: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus;
                let _: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus;
                let _: fmi2GetStringStatusTYPE = fmi2GetStringStatus;
            };
        }
        pub use __fmi2_exports::*;
    };
}
