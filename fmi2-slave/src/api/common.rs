//! The common functions of FMI 2.0 (§2.1): life cycle, experiment set-up,
//! initialization and the typed variable getters and setters.

use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

use super::{
    INSTANCE_MAGIC, Instance, RealIo, check_arrays, fail, lookup, opt_str, resolve, type_tag,
    with_instance,
};
use crate::ffi::*;
use crate::fsm::{Mask, State};
use crate::logger::{Category, Logger};
use crate::values::Values;
use crate::variables::{Causality, VarType, Variable};
use crate::{Context, InstantiateContext, Model, Resources, guid, resource};

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Pointer arguments must be NULL or valid as FMI 2.0 §2.1.5 describes.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return ptr::null_mut();
        }
        // SAFETY: non-null, points to the host's callback struct (FMI contract); copied.
        let callbacks = unsafe { *functions };
        if callbacks.logger.is_none() {
            return ptr::null_mut();
        }
        // SAFETY: NULL or a zero-terminated string (FMI contract).
        let resources = match unsafe { opt_str(resource_location) } {
            None => Resources::None,
            Some(s) => match resource::resource_dir(&s.to_string_lossy()) {
                Ok(dir) => Resources::Dir(dir),
                Err(e) => Resources::Invalid(e),
            },
        };
        // The table may come from the resources: chosen before the first M::info().
        let prepared = M::prepare(&resources);
        let info = M::info();
        // SAFETY: NULL or a zero-terminated string (FMI contract).
        let name = unsafe { opt_str(instance_name) }.map(|s| s.to_string_lossy().into_owned());
        let logger = Logger::new(
            callbacks.logger,
            callbacks.componentEnvironment,
            name.as_deref().unwrap_or(""),
            logging_on != FMI2_FALSE,
        );
        let name = match name {
            Some(n) if !n.is_empty() => n,
            _ => {
                logger.error("fmi2Instantiate: instanceName must be a non-empty string");
                return ptr::null_mut();
            }
        };
        if let Err(e) = prepared {
            logger.error(&format!("fmi2Instantiate: {e}"));
            return ptr::null_mut();
        }
        if fmu_type != FMI2_CO_SIMULATION {
            logger.error(&format!(
                "fmi2Instantiate: {} supports Co-Simulation only (fmuType = {fmu_type} requested, fmi2CoSimulation = 1)",
                info.model_identifier
            ));
            return ptr::null_mut();
        }
        let own_guid = guid::guid(info);
        // SAFETY: NULL or a zero-terminated string (FMI contract).
        let given = unsafe { opt_str(fmu_guid) }.map(|s| s.to_string_lossy().into_owned());
        if given.as_deref() != Some(own_guid.as_str()) {
            logger.error(&format!(
                "fmi2Instantiate: fmuGUID {} does not match this binary's GUID {own_guid} (modelDescription.xml and binary of different versions?)",
                given.map_or("NULL".to_string(), |g| format!("'{g}'"))
            ));
            return ptr::null_mut();
        }
        let ctx = InstantiateContext {
            instance_name: &name,
            resources: &resources,
            logger: &logger,
        };
        let model = match M::new(&ctx) {
            Ok(m) => m,
            Err(e) => {
                logger.error(&format!("fmi2Instantiate: {e}"));
                return ptr::null_mut();
            }
        };
        logger.event(|| {
            format!(
                "fmi2Instantiate: {} instance '{name}' created",
                info.model_identifier
            )
        });
        let inst = Box::new(Instance {
            tag: type_tag::<M>(INSTANCE_MAGIC),
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            dirty: true,
            values: Values::from_start(info),
            model,
            logger,
            instance_name: name,
            resources,
            guid: own_guid,
            returned_strings: Vec::new(),
            real_io: RealIo::of(info),
        });
        Box::into_raw(inst).cast()
    }));
    result.unwrap_or(ptr::null_mut())
}

/// `fmi2FreeInstance`: legal in every state.
///
/// # Safety
/// `c` must be NULL or a live instance of this library.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: caller's contract.
        if let Some(inst) = unsafe { resolve::<M>(c) } {
            inst.logger.trace(|| "fmi2FreeInstance".to_string());
            inst.tag = 0;
            // SAFETY: `c` came from `Box::into_raw` in `instantiate` and is freed once here;
            // the tag was cleared so a second free of the same pointer is refused while the
            // allocator has not reused the memory.
            drop(unsafe { Box::from_raw(c.cast::<Instance<M>>()) });
        }
    }));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// Pointers must be NULL or valid (FMI contract).
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetDebugLogging";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::SET_DEBUG_LOGGING, |inst| {
            if n_categories > 0 && categories.is_null() {
                return fail(
                    &inst.logger,
                    format!("{f}: categories is NULL but nCategories = {n_categories}"),
                );
            }
            let mut parsed = Vec::with_capacity(n_categories);
            for i in 0..n_categories {
                // SAFETY: `categories` holds `n_categories` entries (FMI contract).
                let p = *categories.add(i);
                let Some(name) = opt_str(p) else {
                    return fail(&inst.logger, format!("{f}: categories[{i}] is NULL"));
                };
                let name = name.to_string_lossy();
                match Category::from_name(&name) {
                    Some(cat) => parsed.push(cat),
                    None => {
                        let known: Vec<&str> = Category::ALL.iter().map(|c| c.name()).collect();
                        return fail(
                            &inst.logger,
                            format!(
                                "{f}: unknown log category '{name}' (known: {})",
                                known.join(", ")
                            ),
                        );
                    }
                }
            }
            inst.logger
                .set_debug_logging(logging_on != FMI2_FALSE, &parsed);
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetupExperiment";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::SETUP_EXPERIMENT, |inst| {
            if !start_time.is_finite() {
                return fail(
                    &inst.logger,
                    format!("{f}: startTime must be finite, got {start_time}"),
                );
            }
            let stop = if stop_time_defined != FMI2_FALSE {
                if !(stop_time.is_finite() && stop_time >= start_time) {
                    return fail(
                        &inst.logger,
                        format!(
                            "{f}: stopTime = {stop_time} must be finite and >= startTime = {start_time}"
                        ),
                    );
                }
                Some(stop_time)
            } else {
                None
            };
            inst.start_time = start_time;
            inst.time = start_time;
            inst.stop_time = stop;
            inst.dirty = true;
            inst.logger
                .trace(|| format!("{f}: startTime = {start_time}, stopTime = {stop:?}"));
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2EnterInitializationMode",
            Mask::ENTER_INITIALIZATION_MODE,
            |inst| {
                inst.state = State::InitializationMode;
                inst.time = inst.start_time;
                inst.logger
                    .event(|| "entered initialization mode".to_string());
                fmi2Status::fmi2OK
            },
        )
    }
}

/// `fmi2ExitInitializationMode`: validates the parameters and runs the model's
/// initialization (the whole design, for the controller).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2ExitInitializationMode";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::EXIT_INITIALIZATION_MODE, |inst| {
            // Always (re)initialize: inputs set in initialization mode (the plant's d, the
            // controller's external reference) shape the initial state too.
            let ctx = Context {
                logger: &inst.logger,
                start_time: inst.start_time,
                stop_time: inst.stop_time,
            };
            if let Err(e) = inst.model.initialize(&mut inst.values, &ctx) {
                inst.state = State::Error;
                return fail(&inst.logger, format!("{f}: {e}"));
            }
            if let Some((v, x)) = inst.non_finite_output() {
                inst.state = State::Error;
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: the initial output '{}' is {x} (parameters or inputs out of a usable range); the instance is in state Error",
                        v.name
                    ),
                );
            }
            inst.dirty = false;
            inst.state = State::StepComplete;
            inst.logger
                .event(|| format!("initialization done at t = {}", inst.time));
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, "fmi2Terminate", Mask::TERMINATE, |inst| {
            inst.state = State::Terminated;
            inst.logger
                .event(|| format!("terminated at t = {}", inst.time));
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2Reset`: back to the state right after `fmi2Instantiate`.
///
/// # Safety
/// `c` as for every function.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2Reset";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::RESET, |inst| match inst.fresh() {
            Ok(()) => {
                inst.logger
                    .event(|| "reset to the instantiated state".to_string());
                fmi2Status::fmi2OK
            }
            Err(e) => {
                inst.state = State::Error;
                fail(&inst.logger, format!("{f}: {e}"))
            }
        })
    }
}

macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $cname:literal, $ty:expr, $cty:ty, |$inst:ident, $vr:ident| $get:expr) => {
        getter!($(#[$doc])* $name, $cname, $ty, $cty, |$inst, $vr| $get, fast: |_i, _v| false);
    };
    // `fast`: whether every value reference is known to be of the type, so the values are
    // copied without the per-value lookup (which then only serves the error message).
    ($(#[$doc:meta])* $name:ident, $cname:literal, $ty:expr, $cty:ty, |$inst:ident, $vr:ident| $get:expr, fast: |$fi:ident, $fv:ident| $fast:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` must hold `nvr` elements (or be NULL, which is refused).
        pub unsafe fn $name<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $cty,
        ) -> fmi2Status {
            let f = $cname;
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(c, f, Mask::GET, |$inst| {
                    if !check_arrays(&$inst.logger, f, vr, nvr, value) {
                        return fmi2Status::fmi2Error;
                    }
                    if nvr == 0 {
                        return fmi2Status::fmi2OK;
                    }
                    let status = $inst.ensure_initialized(f);
                    if status != fmi2Status::fmi2OK {
                        return status;
                    }
                    // SAFETY: non-null (checked) and `nvr` long (FMI contract).
                    let vrs = std::slice::from_raw_parts(vr, nvr);
                    let ($fi, $fv) = (&*$inst, vrs);
                    if $fast {
                        for (i, &$vr) in vrs.iter().enumerate() {
                            let x = $get;
                            // SAFETY: `value` is non-null and `nvr` long (FMI contract).
                            *value.add(i) = x;
                        }
                        return fmi2Status::fmi2OK;
                    }
                    for (i, &$vr) in vrs.iter().enumerate() {
                        if lookup::<M>(&$inst.logger, f, $vr, $ty).is_none() {
                            return fmi2Status::fmi2Error;
                        }
                        let x = $get;
                        // SAFETY: `value` is non-null and `nvr` long (FMI contract).
                        *value.add(i) = x;
                    }
                    fmi2Status::fmi2OK
                })
            }
        }
    };
}

getter!(
    /// `fmi2GetReal`.
    get_real, "fmi2GetReal", VarType::Real, fmi2Real, |inst, vr| inst.values.r(vr),
    fast: |inst, vrs| inst.real_io.all_real(vrs)
);
getter!(
    /// `fmi2GetInteger`.
    get_integer, "fmi2GetInteger", VarType::Integer, fmi2Integer, |inst, vr| inst.values.i(vr)
);
getter!(
    /// `fmi2GetBoolean`.
    get_boolean, "fmi2GetBoolean", VarType::Boolean, fmi2Boolean, |inst, vr| {
        if inst.values.b(vr) { FMI2_TRUE } else { FMI2_FALSE }
    }
);

/// The value references of `fmi2GetString` / `fmi2SetString` after the NULL checks;
/// `Err` is the status to return at once (an error, or OK when `nvr = 0`).
///
/// # Safety
/// `vr` NULL or `nvr` long.
unsafe fn string_references<'a>(
    logger: &Logger,
    f: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> Result<&'a [fmi2ValueReference], fmi2Status> {
    if !check_arrays(logger, f, vr, nvr, value) {
        return Err(fmi2Status::fmi2Error);
    }
    if nvr == 0 {
        return Err(fmi2Status::fmi2OK);
    }
    // SAFETY: non-null (checked) and `nvr` long (FMI contract).
    Ok(unsafe { std::slice::from_raw_parts(vr, nvr) })
}

/// `fmi2GetString`: the returned pointers stay valid until the next `fmi2GetString` on
/// this instance (or its reset/free).
///
/// # Safety
/// `vr` and `value` must hold `nvr` elements.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = "fmi2GetString";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET, |inst| {
            let vrs = match string_references(&inst.logger, f, vr, nvr, value) {
                Ok(vrs) => vrs,
                Err(status) => return status,
            };
            let status = inst.ensure_initialized(f);
            if status != fmi2Status::fmi2OK {
                return status;
            }
            let mut out = Vec::with_capacity(nvr);
            for &r in vrs {
                if lookup::<M>(&inst.logger, f, r, VarType::String).is_none() {
                    return fmi2Status::fmi2Error;
                }
                out.push(crate::logger::to_cstring(inst.values.s(r)));
            }
            inst.returned_strings = out;
            for (i, s) in inst.returned_strings.iter().enumerate() {
                // SAFETY: `value` is non-null and `nvr` long; the CStrings live in the
                // instance until the next call.
                *value.add(i) = s.as_ptr();
            }
            fmi2Status::fmi2OK
        })
    }
}

/// Check that `var` may be set now; `Err` is the message.
#[inline]
fn check_settable(var: &Variable, state: State, fname: &str) -> Result<(), String> {
    let ok = match state {
        State::Instantiated | State::InitializationMode => var.settable_before_init(),
        State::StepComplete => var.settable_after_init(),
        _ => false,
    };
    if ok {
        return Ok(());
    }
    Err(not_settable(var, state, fname))
}

/// Why `var` cannot be set in `state` (off the per-call path).
#[cold]
fn not_settable(var: &Variable, state: State, fname: &str) -> String {
    match var.causality {
        Causality::Output => format!(
            "{fname}: '{}' is an output; outputs cannot be set",
            var.name
        ),
        Causality::CalculatedParameter | Causality::Local => {
            format!(
                "{fname}: '{}' is computed by the FMU and cannot be set",
                var.name
            )
        }
        Causality::Parameter => format!(
            "{fname}: parameter '{}' is fixed; set it before fmi2ExitInitializationMode (or fmi2Reset first)",
            var.name
        ),
        Causality::Input | Causality::Independent => {
            format!("{fname}: '{}' cannot be set in state {state}", var.name)
        }
    }
}

/// The setters are atomic: every value is checked first, and nothing is stored if one is
/// refused.
macro_rules! setter {
    ($(#[$doc:meta])* $name:ident, $cname:literal, $ty:expr, $cty:ty, |$var:ident, $x:ident| $check:expr, |$vals:ident, $vr:ident, $y:ident| $store:expr) => {
        setter!($(#[$doc])* $name, $cname, $ty, $cty, |$var, $x| $check, |$vals, $vr, $y| $store, fast: |_i, _v, _x| false);
    };
    // `fast`: whether every value is known to pass the checks below, so they are skipped
    // (a `false` runs them all, and they say why a value is refused).
    ($(#[$doc:meta])* $name:ident, $cname:literal, $ty:expr, $cty:ty, |$var:ident, $x:ident| $check:expr, |$vals:ident, $vr:ident, $y:ident| $store:expr, fast: |$fi:ident, $fv:ident, $fx:ident| $fast:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` must hold `nvr` elements (or be NULL, which is refused).
        pub unsafe fn $name<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $cty,
        ) -> fmi2Status {
            let f = $cname;
            // SAFETY: forwarded contract.
            unsafe {
                with_instance::<M>(c, f, Mask::SET, |inst| {
                    if !check_arrays(&inst.logger, f, vr, nvr, value) {
                        return fmi2Status::fmi2Error;
                    }
                    if nvr == 0 {
                        return fmi2Status::fmi2OK;
                    }
                    // SAFETY: non-null (checked) and `nvr` long (FMI contract).
                    let vrs = std::slice::from_raw_parts(vr, nvr);
                    // SAFETY: as above.
                    let xs = std::slice::from_raw_parts(value, nvr);
                    let ($fi, $fv, $fx) = (&*inst, vrs, xs);
                    if !$fast {
                        for (&r, &$x) in vrs.iter().zip(xs) {
                            let Some($var) = lookup::<M>(&inst.logger, f, r, $ty) else {
                                return fmi2Status::fmi2Error;
                            };
                            if let Err(e) = check_settable($var, inst.state, f) {
                                return fail(&inst.logger, e);
                            }
                            let checked: Result<(), String> = $check;
                            if let Err(e) = checked {
                                return fail(&inst.logger, format!("{f}: {e}"));
                            }
                        }
                    }
                    let $vals = &mut inst.values;
                    for (&$vr, &$y) in vrs.iter().zip(xs) {
                        $store;
                    }
                    inst.dirty = true;
                    fmi2Status::fmi2OK
                })
            }
        }
    };
}

#[inline]
fn check_real(var: &Variable, x: f64) -> Result<(), String> {
    if var.causality == Causality::Input && !x.is_finite() {
        return Err(format!("input '{}' must be finite, got {x}", var.name));
    }
    var.check_range(x)
}

setter!(
    /// `fmi2SetReal`.
    set_real, "fmi2SetReal", VarType::Real, fmi2Real,
    |var, x| check_real(var, x),
    |vals, vr, x| vals.real[vr as usize] = x,
    fast: |inst, vrs, xs| inst.state == State::StepComplete && inst.real_io.accepts_after_init(vrs, xs)
);
setter!(
    /// `fmi2SetInteger`.
    set_integer, "fmi2SetInteger", VarType::Integer, fmi2Integer,
    |var, x| var.check_range(f64::from(x)),
    |vals, vr, x| vals.integer[vr as usize] = x
);
setter!(
    /// `fmi2SetBoolean`.
    set_boolean, "fmi2SetBoolean", VarType::Boolean, fmi2Boolean,
    |var, x| { let _ = (var, x); Ok(()) },
    |vals, vr, x| vals.boolean[vr as usize] = x != FMI2_FALSE
);

/// `fmi2SetString`: the strings are copied.
///
/// # Safety
/// `vr` and `value` must hold `nvr` elements, each string zero-terminated or NULL.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetString";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::SET, |inst| {
            let vrs = match string_references(&inst.logger, f, vr, nvr, value) {
                Ok(vrs) => vrs,
                Err(status) => return status,
            };
            // SAFETY: non-null (checked) and `nvr` long (FMI contract).
            let ptrs = std::slice::from_raw_parts(value, nvr);
            let mut copies = Vec::with_capacity(nvr);
            for (i, (&r, &p)) in vrs.iter().zip(ptrs).enumerate() {
                let Some(var) = lookup::<M>(&inst.logger, f, r, VarType::String) else {
                    return fmi2Status::fmi2Error;
                };
                if let Err(e) = check_settable(var, inst.state, f) {
                    return fail(&inst.logger, e);
                }
                let Some(s) = opt_str(p) else {
                    return fail(
                        &inst.logger,
                        format!("{f}: value[{i}] for '{}' is NULL", var.name),
                    );
                };
                let Ok(s) = s.to_str() else {
                    return fail(
                        &inst.logger,
                        format!("{f}: value[{i}] for '{}' is not UTF-8", var.name),
                    );
                };
                copies.push((r, s.to_string()));
            }
            for (r, s) in copies {
                inst.values.string[r as usize] = s;
            }
            inst.dirty = true;
            fmi2Status::fmi2OK
        })
    }
}
