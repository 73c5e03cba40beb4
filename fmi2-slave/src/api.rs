//! The generic implementation of every FMI 2.0 common and co-simulation function.
//! `export_fmi2_cs!` forwards each exported C symbol to the function of the same name
//! here. Each function resolves the instance (NULL and foreign pointers are refused),
//! checks the state mask, runs its body under `catch_unwind` and logs every refusal
//! naming the function.

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;

use crate::ffi::*;
use crate::fsm::{Mask, State};
use crate::logger::{Category, Logger};
use crate::state_io::{self, StateReader, StateWriter, fnv1a64};
use crate::values::Values;
use crate::variables::{Causality, VarType, Variable};
use crate::{Context, InstantiateContext, Model, Resources, StepError, guid, resource};

const INSTANCE_MAGIC: u64 = 0x5052_4346_4d55_3249; // "PRCFMU2I"
const SNAPSHOT_MAGIC: u64 = 0x5052_4346_4d55_3253; // "PRCFMU2S"

/// Tag of a model type, so a pointer from another prc-fmu library is recognised.
fn type_tag<M: Model>(magic: u64) -> u64 {
    magic ^ fnv1a64(M::info().model_identifier.as_bytes())
}

/// One FMU instance.
///
/// `repr(C)` with the tag first: [`resolve`] reads the tag through a pointer that may be
/// an instance of another model (a host mixing up libraries), so it must sit at the same
/// offset in every `Instance<M>`.
#[repr(C)]
pub struct Instance<M: Model> {
    tag: u64,
    state: State,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// Parameters changed since the last `Model::initialize`.
    dirty: bool,
    values: Values,
    model: M,
    logger: Logger,
    instance_name: String,
    resources: Resources,
    guid: String,
    /// Strings handed out by the last `fmi2GetString`; valid until the next call.
    returned_strings: Vec<CString>,
}

/// A saved FMU state (`fmi2FMUstate`): the instance's data, cloned, never memcpy'd.
/// `repr(C)`, tag first, for the same reason as [`Instance`].
#[derive(Clone)]
#[repr(C)]
struct Snapshot<M: Model> {
    tag: u64,
    state: State,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    dirty: bool,
    values: Values,
    model: M,
}

impl<M: Model> Instance<M> {
    fn fresh(&mut self) -> Result<(), String> {
        let ctx = InstantiateContext {
            instance_name: &self.instance_name,
            resources: &self.resources,
            logger: &self.logger,
        };
        self.model = M::new(&ctx)?;
        self.values = Values::from_start(M::info());
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.dirty = true;
        self.returned_strings.clear();
        Ok(())
    }

    /// Bring calculated values up to date before they are read in initialization mode.
    fn ensure_initialized(&mut self, fname: &str) -> fmi2Status {
        if self.state == State::InitializationMode && self.dirty {
            let ctx = Context {
                logger: &self.logger,
                start_time: self.start_time,
                stop_time: self.stop_time,
            };
            if let Err(e) = self.model.initialize(&mut self.values, &ctx) {
                self.logger
                    .error(&format!("{fname}: initialization failed: {e}"));
                return fmi2Status::fmi2Error;
            }
            // The same check as at fmi2ExitInitializationMode; the model stays stale
            // (dirty), so nothing of this attempt is kept or serialized.
            if let Some((v, x)) = non_finite_output::<M>(&self.values) {
                self.logger.error(&format!(
                    "{fname}: initialization failed: the initial output '{}' is {x} (parameters or inputs out of a usable range)",
                    v.name
                ));
                return fmi2Status::fmi2Error;
            }
            self.dirty = false;
        }
        fmi2Status::fmi2OK
    }

    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            tag: type_tag::<M>(SNAPSHOT_MAGIC),
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            dirty: self.dirty,
            values: self.values.clone(),
            model: self.model.clone(),
        }
    }

    fn restore(&mut self, s: &Snapshot<M>) {
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.dirty = s.dirty;
        self.values.clone_from(&s.values);
        self.model.clone_from(&s.model);
    }
}

/// Whether the model's own state in a snapshot can ever be observed. Before
/// initialization with parameters changed since the last `Model::initialize` (always so
/// in Instantiated) the next read or `fmi2ExitInitializationMode` initializes again, and
/// in Error only values are read: in both cases the model state is dead, and it may not
/// even fit the saved parameters (a parameter set to a bad value after a lazy
/// initialization), so it is not serialized and a fresh model is used on restore.
/// In-memory FMU states keep it, which is indistinguishable through the API.
fn model_is_live(state: State, dirty: bool) -> bool {
    match state {
        State::Instantiated | State::InitializationMode => !dirty,
        State::Error => false,
        _ => true,
    }
}

fn serialize_snapshot<M: Model>(s: &Snapshot<M>, guid: &str) -> Vec<u8> {
    let info = M::info();
    let mut w = StateWriter::new();
    w.u8(s.state as u8);
    w.f64(s.time);
    w.f64(s.start_time);
    w.bool(s.stop_time.is_some());
    w.f64(s.stop_time.unwrap_or(0.0));
    w.bool(s.dirty);
    s.values.serialize(info, &mut w);
    let live = model_is_live(s.state, s.dirty);
    w.bool(live);
    if live {
        let mut m = StateWriter::new();
        s.model.serialize(&mut m);
        w.bytes(&m.into_inner());
    }
    state_io::seal(
        info.model_identifier,
        guid,
        M::STATE_VERSION,
        &w.into_inner(),
    )
}

fn deserialize_snapshot<M: Model>(inst: &Instance<M>, data: &[u8]) -> Result<Snapshot<M>, String> {
    let info = M::info();
    let payload = state_io::open(data, info.model_identifier, &inst.guid, M::STATE_VERSION)
        .map_err(|e| e.0)?;
    let mut r = StateReader::new(payload);
    let state_byte = r.u8("FMI state").map_err(|e| e.0)?;
    let state = State::from_u8(state_byte)
        .filter(|s| !matches!(s, State::Fatal | State::StepInProgress))
        .ok_or_else(|| format!("FMU state is corrupted: FMI state code {state_byte}"))?;
    let time = r.f64("time").map_err(|e| e.0)?;
    let start_time = r.f64("start time").map_err(|e| e.0)?;
    let has_stop = r.bool("stop time flag").map_err(|e| e.0)?;
    let stop = r.f64("stop time").map_err(|e| e.0)?;
    let dirty = r.bool("dirty flag").map_err(|e| e.0)?;
    if !time.is_finite() || !start_time.is_finite() || (has_stop && !stop.is_finite()) {
        return Err("FMU state is corrupted: non-finite time".into());
    }
    let mut values = Values::from_start(info);
    values.deserialize(info, &mut r).map_err(|e| e.0)?;
    let live = r.bool("model flag").map_err(|e| e.0)?;
    if live != model_is_live(state, dirty) {
        return Err("FMU state is corrupted: model flag does not match the FMI state".into());
    }
    let model = if live {
        let model_bytes = r.bytes("model state").map_err(|e| e.0)?;
        r.finish("the model state").map_err(|e| e.0)?;
        let mut model = inst.model.clone();
        let ctx = Context {
            logger: &inst.logger,
            start_time,
            stop_time: has_stop.then_some(stop),
        };
        let mut mr = StateReader::new(model_bytes);
        model.deserialize(&mut mr, &values, &ctx).map_err(|e| e.0)?;
        mr.finish("the model state").map_err(|e| e.0)?;
        model
    } else {
        r.finish("the variable values").map_err(|e| e.0)?;
        M::new(&InstantiateContext {
            instance_name: &inst.instance_name,
            resources: &inst.resources,
            logger: &inst.logger,
        })?
    };
    Ok(Snapshot {
        tag: type_tag::<M>(SNAPSHOT_MAGIC),
        state,
        time,
        start_time,
        stop_time: has_stop.then_some(stop),
        dirty,
        values,
        model,
    })
}

/// Resolve `c` to an instance of `M`, refusing NULL and pointers that are not live
/// instances of this model.
///
/// # Safety
/// `c` must be NULL or a pointer returned by `instantiate::<M>` and not yet freed (the
/// tag check catches some, not all, violations of this).
unsafe fn resolve<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: by the caller's contract `c` points to a live `Instance<M>`; reading the tag
    // first rejects pointers of other prc-fmu models and freed instances (tag cleared).
    let inst = unsafe { &mut *c.cast::<Instance<M>>() };
    (inst.tag == type_tag::<M>(INSTANCE_MAGIC)).then_some(inst)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Run `body` on the instance behind `c` if `fname` is legal in its state.
///
/// # Safety
/// See [`resolve`].
unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    fname: &str,
    mask: Mask,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { resolve::<M>(c) }) else {
        return fmi2Status::fmi2Error;
    };
    if !mask.contains(inst.state) {
        let allowed: Vec<&str> = mask.states().map(State::name).collect();
        inst.logger.error(&format!(
            "{fname}: illegal call sequence: the FMU is in state {}, {fname} is allowed only in {}",
            inst.state,
            if allowed.is_empty() {
                "no state of this FMU".to_string()
            } else {
                allowed.join(", ")
            }
        ));
        return fmi2Status::fmi2Error;
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(status) => status,
        Err(payload) => {
            // SAFETY: same pointer as above; the panicking borrow has ended.
            if let Some(inst) = unsafe { resolve::<M>(c) } {
                inst.state = State::Error;
                inst.logger.error(&format!(
                    "{fname}: internal error (panic: {}); the instance is in state Error, call fmi2Reset or fmi2FreeInstance",
                    panic_message(&*payload)
                ));
            }
            fmi2Status::fmi2Error
        }
    }
}

/// The first Real output that is NaN or infinite, if any.
fn non_finite_output<M: Model>(values: &Values) -> Option<(&'static Variable, f64)> {
    M::info()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|v| (v, values.r(v.vr)))
        .find(|(_, x)| !x.is_finite())
}

fn fail(logger: &Logger, message: String) -> fmi2Status {
    logger.error(&message);
    fmi2Status::fmi2Error
}

/// `nvr > 0` arrays must not be NULL.
fn check_arrays<T, U>(
    logger: &Logger,
    fname: &str,
    vr: *const T,
    nvr: usize,
    value: *const U,
) -> bool {
    if nvr > 0 && vr.is_null() {
        logger.error(&format!("{fname}: vr is NULL but nvr = {nvr}"));
        return false;
    }
    if nvr > 0 && value.is_null() {
        logger.error(&format!("{fname}: value is NULL but nvr = {nvr}"));
        return false;
    }
    true
}

/// # Safety
/// `p` must be NULL or a valid zero-terminated string.
unsafe fn opt_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: caller's contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// Look up `vr` as a variable of type `ty`.
fn lookup<M: Model>(
    logger: &Logger,
    fname: &str,
    vr: u32,
    ty: VarType,
) -> Option<&'static Variable> {
    match M::info().variable(vr) {
        None => {
            logger.error(&format!(
                "{fname}: unknown value reference {vr} ({} has value references 0..{})",
                M::info().model_identifier,
                M::info().variables.len().saturating_sub(1)
            ));
            None
        }
        Some(v) if v.ty != ty => {
            logger.error(&format!(
                "{fname}: value reference {vr} is '{}' of type {}, not {}",
                v.name,
                v.ty.xml_name(),
                ty.xml_name()
            ));
            None
        }
        Some(v) => Some(v),
    }
}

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
        // SAFETY: NULL or a zero-terminated string (FMI contract).
        let resources = match unsafe { opt_str(resource_location) } {
            None => Resources::None,
            Some(s) => match resource::resource_dir(&s.to_string_lossy()) {
                Ok(dir) => Resources::Dir(dir),
                Err(e) => Resources::Invalid(e),
            },
        };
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
            if let Some((v, x)) = non_finite_output::<M>(&inst.values) {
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
    get_real, "fmi2GetReal", VarType::Real, fmi2Real, |inst, vr| inst.values.r(vr)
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
            if !check_arrays(&inst.logger, f, vr, nvr, value) {
                return fmi2Status::fmi2Error;
            }
            if nvr == 0 {
                return fmi2Status::fmi2OK;
            }
            let status = inst.ensure_initialized(f);
            if status != fmi2Status::fmi2OK {
                return status;
            }
            // SAFETY: non-null (checked) and `nvr` long (FMI contract).
            let vrs = std::slice::from_raw_parts(vr, nvr);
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
fn check_settable(var: &Variable, state: State, fname: &str) -> Result<(), String> {
    let ok = match state {
        State::Instantiated | State::InitializationMode => var.settable_before_init(),
        State::StepComplete => var.settable_after_init(),
        _ => false,
    };
    if ok {
        return Ok(());
    }
    Err(match var.causality {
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
    })
}

/// The setters are atomic: every value is checked first, and nothing is stored if one is
/// refused.
macro_rules! setter {
    ($(#[$doc:meta])* $name:ident, $cname:literal, $ty:expr, $cty:ty, |$var:ident, $x:ident| $check:expr, |$vals:ident, $vr:ident, $y:ident| $store:expr) => {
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
    |vals, vr, x| vals.real[vr as usize] = x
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
            if !check_arrays(&inst.logger, f, vr, nvr, value) {
                return fmi2Status::fmi2Error;
            }
            if nvr == 0 {
                return fmi2Status::fmi2OK;
            }
            // SAFETY: non-null (checked) and `nvr` long (FMI contract).
            let vrs = std::slice::from_raw_parts(vr, nvr);
            // SAFETY: as above.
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

/// # Safety
/// `state` must be a snapshot pointer of this library.
unsafe fn resolve_snapshot<'a, M: Model>(state: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    if state.is_null() {
        return None;
    }
    // SAFETY: by contract a pointer returned by get_fmu_state/de_serialize_fmu_state.
    let s = unsafe { &mut *state.cast::<Snapshot<M>>() };
    (s.tag == type_tag::<M>(SNAPSHOT_MAGIC)).then_some(s)
}

/// `fmi2GetFMUstate`: a clone of everything; a non-NULL `*FMUstate` is overwritten in
/// place.
///
/// # Safety
/// `fmu_state` must be NULL or point to NULL or to a state of this library.
pub unsafe fn get_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2GetFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| {
            if fmu_state.is_null() {
                return fail(&inst.logger, format!("{f}: FMUstate is NULL"));
            }
            let existing = *fmu_state;
            if existing.is_null() {
                *fmu_state = Box::into_raw(Box::new(inst.snapshot())).cast();
            } else if let Some(s) = resolve_snapshot::<M>(existing) {
                *s = inst.snapshot();
            } else {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: *FMUstate is neither NULL nor an FMU state of {}",
                        M::info().model_identifier
                    ),
                );
            }
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `fmu_state` must be a state of this library.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, fmu_state: fmi2FMUstate) -> fmi2Status {
    let f = "fmi2SetFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| {
            match resolve_snapshot::<M>(fmu_state) {
                Some(s) => {
                    inst.restore(s);
                    fmi2Status::fmi2OK
                }
                None => fail(
                    &inst.logger,
                    format!(
                        "{f}: FMUstate is NULL or not an FMU state of {}",
                        M::info().model_identifier
                    ),
                ),
            }
        })
    }
}

/// `fmi2FreeFMUstate`.
///
/// # Safety
/// `fmu_state` must be NULL or point to NULL or to a state of this library.
pub unsafe fn free_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2FreeFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| {
            if fmu_state.is_null() {
                return fail(&inst.logger, format!("{f}: FMUstate is NULL"));
            }
            let p = *fmu_state;
            if p.is_null() {
                return fmi2Status::fmi2OK;
            }
            match resolve_snapshot::<M>(p) {
                Some(s) => {
                    s.tag = 0;
                    // SAFETY: created by Box::into_raw in this module, freed once (tag cleared).
                    drop(Box::from_raw(p.cast::<Snapshot<M>>()));
                    *fmu_state = ptr::null_mut();
                    fmi2Status::fmi2OK
                }
                None => fail(
                    &inst.logger,
                    format!(
                        "{f}: *FMUstate is not an FMU state of {}",
                        M::info().model_identifier
                    ),
                ),
            }
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `fmu_state` a state of this library, `size` writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = "fmi2SerializedFMUstateSize";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| {
            if size.is_null() {
                return fail(&inst.logger, format!("{f}: size is NULL"));
            }
            let Some(s) = resolve_snapshot::<M>(fmu_state) else {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: FMUstate is NULL or not an FMU state of {}",
                        M::info().model_identifier
                    ),
                );
            };
            *size = serialize_snapshot(s, &inst.guid).len();
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `fmu_state` a state of this library, `bytes` writable for `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = "fmi2SerializeFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| {
            let Some(s) = resolve_snapshot::<M>(fmu_state) else {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: FMUstate is NULL or not an FMU state of {}",
                        M::info().model_identifier
                    ),
                );
            };
            if bytes.is_null() {
                return fail(&inst.logger, format!("{f}: serializedState is NULL"));
            }
            let data = serialize_snapshot(s, &inst.guid);
            if size < data.len() {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: buffer of {size} bytes is too small, fmi2SerializedFMUstateSize says {}",
                        data.len()
                    ),
                );
            }
            // SAFETY: `bytes` is writable for `size >= data.len()` bytes (FMI contract).
            ptr::copy_nonoverlapping(data.as_ptr(), bytes.cast::<u8>(), data.len());
            fmi2Status::fmi2OK
        })
    }
}

/// `fmi2DeSerializeFMUstate`: always allocates a new state; bad bytes are an error.
///
/// # Safety
/// `bytes` readable for `size` bytes, `fmu_state` writable.
pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2DeSerializeFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| {
            if fmu_state.is_null() {
                return fail(&inst.logger, format!("{f}: FMUstate is NULL"));
            }
            if bytes.is_null() && size > 0 {
                return fail(
                    &inst.logger,
                    format!("{f}: serializedState is NULL but size = {size}"),
                );
            }
            let data = if size == 0 {
                &[][..]
            } else {
                std::slice::from_raw_parts(bytes.cast::<u8>(), size)
            };
            match deserialize_snapshot(inst, data) {
                Ok(s) => {
                    *fmu_state = Box::into_raw(Box::new(s)).cast();
                    fmi2Status::fmi2OK
                }
                Err(e) => fail(&inst.logger, format!("{f}: {e}")),
            }
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2GetDirectionalDerivative";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET, |inst| {
            fail(
                &inst.logger,
                format!(
                    "{f}: not supported by {} (providesDirectionalDerivative=\"false\")",
                    M::info().model_identifier
                ),
            )
        })
    }
}

/// `fmi2SetRealInputDerivatives`: not provided (`canInterpolateInputs="false"`).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2SetRealInputDerivatives";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::SET_REAL_INPUT_DERIVATIVES, |inst| {
            fail(
                &inst.logger,
                format!(
                    "{f}: not supported by {}: inputs are held constant over a step (canInterpolateInputs=\"false\")",
                    M::info().model_identifier
                ),
            )
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// `c` as for every function.
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2GetRealOutputDerivatives";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
            fail(
                &inst.logger,
                format!(
                    "{f}: not supported by {} (maxOutputDerivativeOrder=\"0\")",
                    M::info().model_identifier
                ),
            )
        })
    }
}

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
            let info = M::info();
            for v in info.variables {
                if v.causality == Causality::Input
                    && v.ty == VarType::Real
                    && !inst.values.r(v.vr).is_finite()
                {
                    return fail(
                        &inst.logger,
                        format!("{f}: input '{}' is {}", v.name, inst.values.r(v.vr)),
                    );
                }
            }
            let ctx = Context {
                logger: &inst.logger,
                start_time: inst.start_time,
                stop_time: inst.stop_time,
            };
            match inst.model.do_step(&mut inst.values, &ctx, t, h) {
                Ok(()) => match non_finite_output::<M>(&inst.values) {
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
    let f = "fmi2GetStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(&inst.logger, format!("{f}: value is NULL"));
            }
            fail(
                &inst.logger,
                format!(
                    "{f}: {} is not available: fmi2DoStep runs synchronously and never returns fmi2Pending",
                    kind_name(kind)
                ),
            )
        })
    }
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
    let f = "fmi2GetRealStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(&inst.logger, format!("{f}: value is NULL"));
            }
            if kind != FMI2_LAST_SUCCESSFUL_TIME {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: {} is not a Real status (only fmi2LastSuccessfulTime)",
                        kind_name(kind)
                    ),
                );
            }
            *value = inst.time;
            fmi2Status::fmi2OK
        })
    }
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
    let f = "fmi2GetIntegerStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_STATUS, |inst| {
            let _ = value;
            fail(
                &inst.logger,
                format!(
                    "{f}: {} is not an Integer status (FMI 2.0 defines none)",
                    kind_name(kind)
                ),
            )
        })
    }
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
    let f = "fmi2GetBooleanStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(&inst.logger, format!("{f}: value is NULL"));
            }
            if kind != FMI2_TERMINATED {
                return fail(
                    &inst.logger,
                    format!(
                        "{f}: {} is not a Boolean status (only fmi2Terminated)",
                        kind_name(kind)
                    ),
                );
            }
            *value = FMI2_FALSE;
            fmi2Status::fmi2OK
        })
    }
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
    let f = "fmi2GetStringStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::GET_STATUS, |inst| {
            let _ = value;
            fail(
                &inst.logger,
                format!(
                    "{f}: {} is not available: no asynchronous steps",
                    kind_name(kind)
                ),
            )
        })
    }
}
