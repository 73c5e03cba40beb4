//! `export_fmi2_cs!`: the exported C symbols, each a one-line forward to [`crate::api`],
//! each checked against its FMI 2.0 function type at compile time.
//!
//! The 34 forwards differ only in name, signature and target, so one rule
//! ([`__fmi2_export`]) writes each; the families that share a signature (value accessors,
//! status queries, calls on the component alone) are listed by name only.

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
            /// Frees what the library kept for its life ([`kept`](mod@$crate::kept)) when
            /// the dynamic loader unloads it (`dlclose`, process exit).
            #[cfg(target_os = "linux")]
            #[used]
            // SAFETY: `.fini_array` holds pointers to functions without arguments that
            // the loader calls once at unload, after which no export is called; that is
            // the contract of `free_at_unload`.
            #[unsafe(link_section = ".fini_array")]
            static __FMI2_FREE_AT_UNLOAD: unsafe extern "C" fn() = $crate::kept::free_at_unload;

            const _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
            const _: fmi2GetVersionTYPE = fmi2GetVersion;

            $crate::__fmi2_export! { $model;
                fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE = set_debug_logging(
                    c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status;
                fmi2Instantiate: fmi2InstantiateTYPE = instantiate(
                    name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String,
                    cb: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean
                ) -> fmi2Component;
                fmi2FreeInstance: fmi2FreeInstanceTYPE = free_instance(c: fmi2Component) -> ();
                fmi2SetupExperiment: fmi2SetupExperimentTYPE = setup_experiment(
                    c: fmi2Component, tol_defined: fmi2Boolean, tol: fmi2Real, start: fmi2Real,
                    stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status;
                fmi2GetFMUstate: fmi2GetFMUstateTYPE = get_fmu_state(
                    c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
                fmi2SetFMUstate: fmi2SetFMUstateTYPE = set_fmu_state(
                    c: fmi2Component, s: fmi2FMUstate) -> fmi2Status;
                fmi2FreeFMUstate: fmi2FreeFMUstateTYPE = free_fmu_state(
                    c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status;
                fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE =
                    serialized_fmu_state_size(c: fmi2Component, s: fmi2FMUstate, size: *mut usize
                ) -> fmi2Status;
                fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE = serialize_fmu_state(
                    c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize
                ) -> fmi2Status;
                fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE = de_serialize_fmu_state(
                    c: fmi2Component, bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate
                ) -> fmi2Status;
                fmi2DoStep: fmi2DoStepTYPE = do_step(
                    c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status;
            }
            // Unsupported: the layer needs only the component to refuse them.
            $crate::__fmi2_export! { $model;
                fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE =
                    get_directional_derivative(c: fmi2Component, _u: *const fmi2ValueReference,
                    _nu: usize, _k: *const fmi2ValueReference, _nk: usize, _dk: *const fmi2Real,
                    _du: *mut fmi2Real) -> fmi2Status => (c);
                fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE =
                    set_real_input_derivatives(c: fmi2Component, _vr: *const fmi2ValueReference,
                    _nvr: usize, _order: *const fmi2Integer, _value: *const fmi2Real
                ) -> fmi2Status => (c);
                fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE =
                    get_real_output_derivatives(c: fmi2Component, _vr: *const fmi2ValueReference,
                    _nvr: usize, _order: *const fmi2Integer, _value: *mut fmi2Real
                ) -> fmi2Status => (c);
            }
            $crate::__fmi2_export! { $model; component_only:
                fmi2EnterInitializationMode = enter_initialization_mode,
                fmi2ExitInitializationMode = exit_initialization_mode,
                fmi2Terminate = terminate,
                fmi2Reset = reset,
                fmi2CancelStep = cancel_step,
            }
            $crate::__fmi2_export! { $model; values:
                fmi2GetReal: fmi2GetRealTYPE = get_real(*mut fmi2Real),
                fmi2GetInteger: fmi2GetIntegerTYPE = get_integer(*mut fmi2Integer),
                fmi2GetBoolean: fmi2GetBooleanTYPE = get_boolean(*mut fmi2Boolean),
                fmi2GetString: fmi2GetStringTYPE = get_string(*mut fmi2String),
                fmi2SetReal: fmi2SetRealTYPE = set_real(*const fmi2Real),
                fmi2SetInteger: fmi2SetIntegerTYPE = set_integer(*const fmi2Integer),
                fmi2SetBoolean: fmi2SetBooleanTYPE = set_boolean(*const fmi2Boolean),
                fmi2SetString: fmi2SetStringTYPE = set_string(*const fmi2String),
            }
            $crate::__fmi2_export! { $model; status_queries:
                fmi2GetStatus: fmi2GetStatusTYPE = get_status(fmi2Status),
                fmi2GetRealStatus: fmi2GetRealStatusTYPE = get_real_status(fmi2Real),
                fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE = get_integer_status(fmi2Integer),
                fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE = get_boolean_status(fmi2Boolean),
                fmi2GetStringStatus: fmi2GetStringStatusTYPE = get_string_status(fmi2String),
            }
        }
        pub use __fmi2_exports::*;
    };
}

/// One exported function of [`export_fmi2_cs`] per entry: `Cname: CTYPE = api_fn(args) ->
/// ret`, forwarding every argument (or only those after `=>`), and a compile-time check that
/// the export has exactly the FMI 2.0 signature `CTYPE`. The `component_only`, `values`
/// and `status_queries` forms spell the signature their family shares once.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_export {
    ($model:ty; $($cname:ident: $ctype:ident = $api:ident($($arg:ident: $t:ty),* $(,)?) -> $ret:ty;)*) => {
        $($crate::__fmi2_export! { $model; $cname: $ctype = $api($($arg: $t),*) -> $ret => ($($arg),*); })*
    };
    ($model:ty; $($cname:ident: $ctype:ident = $api:ident($($arg:ident: $t:ty),* $(,)?) -> $ret:ty => ($($pass:ident),*);)*) => {$(
        #[doc = concat!("FMI 2.0 `", stringify!($cname), "`.")]
        ///
        /// # Safety
        /// FMI 2.0 calling conventions: valid pointers or NULL.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $cname($($arg: $t),*) -> $ret {
            // SAFETY: forwarded FMI contract.
            unsafe { $crate::api::$api::<$model>($($pass),*) }
        }
        const _: $ctype = $cname;
    )*};
    ($model:ty; component_only: $($cname:ident = $api:ident),* $(,)?) => {
        $crate::__fmi2_export! { $model; $($cname: fmi2ComponentOnlyTYPE = $api(c: fmi2Component) -> fmi2Status;)* }
    };
    ($model:ty; values: $($cname:ident: $ctype:ident = $api:ident($buf:ty)),* $(,)?) => {
        $crate::__fmi2_export! { $model; $($cname: $ctype = $api(
            c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: $buf) -> fmi2Status;)* }
    };
    ($model:ty; status_queries: $($cname:ident: $ctype:ident = $api:ident($t:ty)),* $(,)?) => {
        $crate::__fmi2_export! { $model; $($cname: $ctype = $api(
            c: fmi2Component, kind: fmi2StatusKind, value: *mut $t) -> fmi2Status;)* }
    };
}
