//! The misuse table: every case calls the exports of a packaged FMU binary directly, the
//! way a careless or hostile host would, and checks the returned status, the logged
//! reason and that the process (and the instance, where it should) survives.
//!
//! The table runs on every [`Pair`]: the shipped binaries and generated pairs (the arm's
//! tables under new names, a 3×3 and a wide 2×3 plant); the case names say the kind (ArmPlant:
//! plant, PrcController: controller). A generated FMU gets its resources at every
//! instantiation; the cases about resources say where it must differ (it refuses to
//! instantiate without them).
//!
//! The "illegal in this state" cases are generated from the FMI 2.0 co-simulation
//! calling-sequence table of `fmu_conformance::fsm` (FMI 2.0.4 §4.2.4, written out
//! independently of `fmi2-slave/src/fsm.rs`).
//!
//! A custom harness (`harness = false`) so the summary line `N cases, N passed` is printed
//! by `cargo test` without `--nocapture`.

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr;
use std::time::Instant;

use fmu_conformance::*;

type CaseFn = Box<dyn Fn(&Ctx) -> Result<(), String>>;

struct Case {
    name: String,
    run: CaseFn,
}

struct Ctx {
    plant: Fmu,
    ctrl: Fmu,
}

impl Ctx {
    fn fmu(&self, w: Which) -> &Fmu {
        match w {
            Which::Plant => &self.plant,
            Which::Controller => &self.ctrl,
        }
    }
}

macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        if $cond {
        } else {
            return Err(format!($($fmt)+));
        }
    };
}

use F::*;

/// A variable of `ty` to use in calls (the first one; else any variable).
fn some_vr(md: &ModelDescription, ty: Ty, causality: Option<&str>) -> u32 {
    md.variables
        .iter()
        .find(|v| v.ty == ty && causality.is_none_or(|c| v.causality == c))
        .or_else(|| md.variables.iter().find(|v| v.ty == ty))
        .map_or(0, |v| v.vr)
}

/// Call `f` on component `c` of `fmu` with plausible arguments; FMU states the call
/// creates are freed again.
fn call(
    fmu: &Fmu,
    c: fmi2Component,
    f: F,
    aux_state: fmi2FMUstate,
    aux_bytes: &[u8],
) -> fmi2Status {
    let lib = &fmu.lib;
    let md = &fmu.md;
    let rvr = some_vr(md, Ty::Real, Some("input"));
    let ivr = some_vr(md, Ty::Integer, Some("parameter"));
    let bvr = some_vr(md, Ty::Boolean, Some("parameter"));
    let svr = some_vr(md, Ty::String, Some("parameter"));
    let mut r = 0.0f64;
    let mut i = 0i32;
    let mut b = 0i32;
    let mut s: fmi2String = ptr::null();
    let mut st = fmi2Status::fmi2OK;
    let model_file = c"arm.toml";
    let order = 1i32;
    // SAFETY: every pointer is valid for the call (one-element arrays, live locals), `c`
    // is NULL, a live component or a component of the other library (which is the point
    // of the foreign-pointer cases).
    unsafe {
        match f {
            SetDebugLogging => (lib.fmi2SetDebugLogging)(c, FMI2_TRUE, 0, ptr::null()),
            SetupExperiment => (lib.fmi2SetupExperiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            EnterInitializationMode => (lib.fmi2EnterInitializationMode)(c),
            ExitInitializationMode => (lib.fmi2ExitInitializationMode)(c),
            Terminate => (lib.fmi2Terminate)(c),
            Reset => (lib.fmi2Reset)(c),
            GetReal => (lib.fmi2GetReal)(c, &rvr, 1, &mut r),
            GetInteger => (lib.fmi2GetInteger)(c, &ivr, 1, &mut i),
            GetBoolean => (lib.fmi2GetBoolean)(c, &bvr, 1, &mut b),
            GetString => (lib.fmi2GetString)(c, &svr, 1, &mut s),
            SetReal => (lib.fmi2SetReal)(c, &rvr, 1, &r),
            SetInteger => {
                let v = md.variables[ivr as usize].start_f64().unwrap_or(0.0) as i32;
                (lib.fmi2SetInteger)(c, &ivr, 1, &v)
            }
            SetBoolean => {
                let v = md.variables[bvr as usize].start_f64().unwrap_or(0.0) as i32;
                (lib.fmi2SetBoolean)(c, &bvr, 1, &v)
            }
            SetString => {
                let p = model_file.as_ptr();
                (lib.fmi2SetString)(c, &svr, 1, &p)
            }
            GetFMUstate => {
                let mut state = ptr::null_mut();
                let status = (lib.fmi2GetFMUstate)(c, &mut state);
                if !state.is_null() {
                    (lib.fmi2FreeFMUstate)(c, &mut state);
                }
                status
            }
            SetFMUstate => (lib.fmi2SetFMUstate)(c, aux_state),
            FreeFMUstate => {
                let mut state: fmi2FMUstate = ptr::null_mut();
                (lib.fmi2FreeFMUstate)(c, &mut state)
            }
            SerializedFMUstateSize => {
                let mut size = 0usize;
                (lib.fmi2SerializedFMUstateSize)(c, aux_state, &mut size)
            }
            SerializeFMUstate => {
                let mut buf = vec![0u8; aux_bytes.len()];
                (lib.fmi2SerializeFMUstate)(c, aux_state, buf.as_mut_ptr().cast(), buf.len())
            }
            DeSerializeFMUstate => {
                let mut state = ptr::null_mut();
                let status = (lib.fmi2DeSerializeFMUstate)(
                    c,
                    aux_bytes.as_ptr().cast::<c_char>(),
                    aux_bytes.len(),
                    &mut state,
                );
                if !state.is_null() {
                    (lib.fmi2FreeFMUstate)(c, &mut state);
                }
                status
            }
            GetDirectionalDerivative => {
                let seed = 1.0;
                (lib.fmi2GetDirectionalDerivative)(c, &rvr, 1, &rvr, 1, &seed, &mut r)
            }
            SetRealInputDerivatives => (lib.fmi2SetRealInputDerivatives)(c, &rvr, 1, &order, &r),
            GetRealOutputDerivatives => {
                (lib.fmi2GetRealOutputDerivatives)(c, &rvr, 1, &order, &mut r)
            }
            DoStep => (lib.fmi2DoStep)(c, 0.05, 0.05, FMI2_TRUE),
            CancelStep => (lib.fmi2CancelStep)(c),
            GetStatus => (lib.fmi2GetStatus)(c, FMI2_DO_STEP_STATUS, &mut st),
            GetRealStatus => (lib.fmi2GetRealStatus)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut r),
            GetIntegerStatus => (lib.fmi2GetIntegerStatus)(c, FMI2_DO_STEP_STATUS, &mut i),
            GetBooleanStatus => (lib.fmi2GetBooleanStatus)(c, FMI2_TERMINATED, &mut b),
            GetStringStatus => (lib.fmi2GetStringStatus)(c, FMI2_PENDING_STATUS, &mut s),
        }
    }
}

const H: f64 = 0.05;

fn other_of(w: Which) -> Which {
    match w {
        Which::Plant => Which::Controller,
        Which::Controller => Which::Plant,
    }
}

/// The raw `fmi2Get<ty>` (`setter` false) or `fmi2Set<ty>` on `nvr` value references at
/// `vr`, with a one-element value array, or NULL when `null_values`.
///
/// # Safety
/// `c` is a live instance of `lib`; `vr` is NULL or points to `nvr` (at most 1) value
/// references.
unsafe fn raw_get_set(
    lib: &Fmi2Library,
    c: fmi2Component,
    setter: bool,
    ty: Ty,
    vr: *const u32,
    nvr: usize,
    null_values: bool,
) -> fmi2Status {
    let mut r = [0.0f64];
    let mut i = [0i32];
    let mut s: [fmi2String; 1] = [c"x".as_ptr()];
    fn or_null<T>(null: bool, p: *mut T) -> *mut T {
        if null { ptr::null_mut() } else { p }
    }
    let n = null_values;
    // SAFETY: the caller's contract; the value arrays hold one element or are NULL.
    unsafe {
        match (setter, ty) {
            (false, Ty::Real) => (lib.fmi2GetReal)(c, vr, nvr, or_null(n, r.as_mut_ptr())),
            (false, Ty::Integer | Ty::Enumeration) => {
                (lib.fmi2GetInteger)(c, vr, nvr, or_null(n, i.as_mut_ptr()))
            }
            (false, Ty::Boolean) => (lib.fmi2GetBoolean)(c, vr, nvr, or_null(n, i.as_mut_ptr())),
            (false, Ty::String) => (lib.fmi2GetString)(c, vr, nvr, or_null(n, s.as_mut_ptr())),
            (true, Ty::Real) => (lib.fmi2SetReal)(c, vr, nvr, or_null(n, r.as_mut_ptr())),
            (true, Ty::Integer | Ty::Enumeration) => {
                (lib.fmi2SetInteger)(c, vr, nvr, or_null(n, i.as_mut_ptr()))
            }
            (true, Ty::Boolean) => (lib.fmi2SetBoolean)(c, vr, nvr, or_null(n, i.as_mut_ptr())),
            (true, Ty::String) => (lib.fmi2SetString)(c, vr, nvr, or_null(n, s.as_mut_ptr())),
        }
    }
}

/// The resources to instantiate `fmu` (of kind `w`) with, as (guard, folder, URI): its
/// own (an unpacked archive), else the shipped package unpacked now (the guard keeps it).
fn resources(fmu: &Fmu, w: Which) -> (Option<Unpacked>, std::path::PathBuf, String) {
    match (fmu.resources_dir(), fmu.resources()) {
        (Some(dir), Some(uri)) => (None, dir, uri.to_string()),
        _ => {
            let unpacked = Unpacked::new(w);
            let dir = unpacked.dir.join("resources");
            let uri = unpacked.resources_uri();
            (Some(unpacked), dir, uri)
        }
    }
}

/// A parameter value that the setter accepts but initialization refuses.
fn poison(inst: &Instance<'_>) -> fmi2Status {
    match inst.fmu.which {
        Which::Plant => inst.set("gain1", Value::Real(f64::INFINITY)),
        Which::Controller => inst.set("rob", Value::Real(0.0)),
    }
}

/// A fresh instance driven into state `s` (after one step for StepComplete), log cleared.
fn drive<'a>(fmu: &'a Fmu, s: St) -> Result<Instance<'a>, String> {
    let inst = fmu
        .instantiate("misuse", None)
        .ok_or("fmi2Instantiate returned NULL")?;
    let ok = |what: &str, st: fmi2Status| -> Result<(), String> {
        if st == OK {
            Ok(())
        } else {
            Err(format!(
                "driving to {}: {what} returned {st:?}: {}",
                s.name(),
                inst.dump()
            ))
        }
    };
    match s {
        St::Instantiated => {}
        St::InitializationMode => {
            ok("setup", inst.setup(0.0, Some(100.0)))?;
            ok("enter", inst.enter())?;
        }
        St::StepComplete | St::Terminated => {
            inst.init(0.0, Some(100.0))?;
            ok("step", inst.step(0.0, H))?;
            if s == St::Terminated {
                ok("terminate", inst.terminate())?;
            }
        }
        St::Error => {
            ok("poison", poison(&inst))?;
            ok("setup", inst.setup(0.0, Some(100.0)))?;
            ok("enter", inst.enter())?;
            let st = inst.exit();
            ensure!(st == ERR, "exit with a bad parameter returned {st:?}");
        }
    }
    inst.rec.take();
    Ok(inst)
}

/// A serialized StepComplete state of `fmu` and a live state pointer from another instance.
struct Aux<'a> {
    inst: Instance<'a>,
    state: fmi2FMUstate,
    bytes: Vec<u8>,
}

impl<'a> Aux<'a> {
    fn new(fmu: &'a Fmu) -> Result<Aux<'a>, String> {
        let inst = drive(fmu, St::StepComplete)?;
        let state = inst.new_state();
        let bytes = inst
            .serialize(state)
            .map_err(|s| format!("serialize: {s:?}"))?;
        Ok(Aux { inst, state, bytes })
    }
}

impl Drop for Aux<'_> {
    fn drop(&mut self) {
        self.inst.free_state(&mut self.state);
    }
}

/// A reference run: plant driven by a fixed input pattern, controller by a fixed
/// measurement pattern; the outputs of every step.
fn full_run(inst: &Instance<'_>, n: usize) -> Result<Vec<u64>, String> {
    let md = &inst.fmu.md;
    inst.init(0.0, None)?;
    let (inputs, outputs): (Vec<u32>, Vec<u32>) = match inst.fmu.which {
        Which::Plant => (
            vec![md.vr("u1"), md.vr("u2")],
            vec![md.vr("y1"), md.vr("y2")],
        ),
        Which::Controller => (
            vec![md.vr("y1"), md.vr("y2")],
            vec![
                md.vr("u1"),
                md.vr("u2"),
                md.vr("mu1"),
                md.vr("mu2"),
                md.vr("r1"),
            ],
        ),
    };
    let mut out = Vec::new();
    for k in 0..n {
        let x = k as f64 * 0.1;
        let u = [0.3 * x.sin() - 40.0, 0.2 * (0.7 * x).cos() + 95.0];
        let u = match inst.fmu.which {
            Which::Plant => [u[0] / 40.0, u[1] / 95.0],
            Which::Controller => u,
        };
        ensure!(
            inst.set_real(&inputs, &u) == OK,
            "set at {k}: {}",
            inst.dump()
        );
        ensure!(
            inst.step(k as f64 * H, H) == OK,
            "step {k}: {}",
            inst.dump()
        );
        let (s, y) = inst.get_real(&outputs);
        ensure!(s == OK, "get at {k}");
        out.extend(bits(&y));
    }
    Ok(out)
}

fn non_default_setup(inst: &Instance<'_>) -> Result<(), String> {
    let s = match inst.fmu.which {
        Which::Plant => inst.set("gain1", Value::Real(1.25)),
        Which::Controller => inst.set("rob", Value::Real(100.0)),
    };
    ensure!(s == OK, "setting a non-default parameter: {}", inst.dump());
    Ok(())
}

fn cases() -> Vec<Case> {
    let mut cases: Vec<Case> = Vec::new();
    let mut add = |name: String, run: CaseFn| cases.push(Case { name, run });

    for w in Which::ALL {
        let id = w.id();

        // ---- platform -------------------------------------------------------------
        add(
            format!("{id}: fmi2GetTypesPlatform and fmi2GetVersion"),
            Box::new(move |ctx| {
                let lib = &ctx.fmu(w).lib;
                // SAFETY: both return static strings.
                let (p, v) = unsafe {
                    (
                        std::ffi::CStr::from_ptr((lib.fmi2GetTypesPlatform)()),
                        std::ffi::CStr::from_ptr((lib.fmi2GetVersion)()),
                    )
                };
                ensure!(p.to_str() == Ok("default"), "types platform {p:?}");
                ensure!(v.to_str() == Ok("2.0"), "version {v:?}");
                Ok(())
            }),
        );

        add(
            format!(
                "{id}: the packaged modelDescription.xml is the committed copy the suite reads"
            ),
            Box::new(move |_| {
                let unpacked = Unpacked::new(w);
                let packaged = std::fs::read_to_string(unpacked.dir.join("modelDescription.xml"))
                    .map_err(|e| e.to_string())?;
                let committed = std::fs::read_to_string(
                    workspace_root()
                        .join("modelDescription")
                        .join(format!("{id}.xml")),
                )
                .map_err(|e| e.to_string())?;
                ensure!(
                    packaged == committed,
                    "stale package: run `cargo run --release -- package`"
                );
                Ok(())
            }),
        );

        // ---- NULL component -------------------------------------------------------
        for f in F::all() {
            add(
                format!("{id}: {} with a NULL component is fmi2Error", f.name()),
                Box::new(move |ctx| {
                    let fmu = ctx.fmu(w);
                    let aux = Aux::new(fmu)?;
                    let s = call(fmu, ptr::null_mut(), f, aux.state, &aux.bytes);
                    ensure!(s == ERR, "returned {s:?}");
                    Ok(())
                }),
            );
        }
        add(
            format!("{id}: fmi2FreeInstance(NULL) is a no-op"),
            Box::new(move |ctx| {
                // SAFETY: NULL is what is tested.
                unsafe { (ctx.fmu(w).lib.fmi2FreeInstance)(ptr::null_mut()) };
                Ok(())
            }),
        );

        // ---- foreign pointers -----------------------------------------------------
        add(
            format!("{id}: a component of the other FMU is refused by every function"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let other = ctx.fmu(other_of(w));
                let foreign = drive(other, St::StepComplete)?;
                let aux = Aux::new(fmu)?;
                for f in F::all() {
                    let s = call(fmu, foreign.c, f, aux.state, &aux.bytes);
                    ensure!(s == ERR, "{} returned {s:?}", f.name());
                }
                // SAFETY: a foreign component must be ignored.
                unsafe { (fmu.lib.fmi2FreeInstance)(foreign.c) };
                ensure!(foreign.step(H, H) == OK, "the foreign instance was damaged");
                Ok(())
            }),
        );
        add(
            format!("{id}: an FMU state of the other FMU is refused"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let other = ctx.fmu(other_of(w));
                let o = drive(other, St::StepComplete)?;
                let mut foreign = o.new_state();
                let inst = drive(fmu, St::StepComplete)?;
                ensure!(
                    inst.set_state(foreign) == ERR,
                    "fmi2SetFMUstate accepted it"
                );
                ensure!(inst.logged("not an FMU state of"), "{}", inst.dump());
                let mut size = 0;
                // SAFETY: valid pointers; the state is foreign on purpose.
                let s = unsafe { (fmu.lib.fmi2SerializedFMUstateSize)(inst.c, foreign, &mut size) };
                ensure!(s == ERR, "fmi2SerializedFMUstateSize accepted it");
                let mut p = foreign;
                ensure!(
                    inst.get_state(&mut p) == ERR,
                    "fmi2GetFMUstate overwrote it"
                );
                ensure!(inst.free_state(&mut p) == ERR, "fmi2FreeFMUstate freed it");
                ensure!(
                    o.free_state(&mut foreign) == OK,
                    "its own FMU could not free it"
                );
                ensure!(inst.step(H, H) == OK, "instance unusable: {}", inst.dump());
                Ok(())
            }),
        );

        // ---- fmi2Instantiate ------------------------------------------------------
        let inst_case = |name: &str,
                         instance_name: Option<&'static str>,
                         ty: fmi2Type,
                         guid: Option<&'static str>,
                         callbacks: u8,
                         needle: Option<&'static str>|
         -> (String, CaseFn) {
            (
                format!("{id}: fmi2Instantiate with {name} returns NULL"),
                Box::new(move |ctx: &Ctx| {
                    let fmu = ctx.fmu(w);
                    let rec = Recorder::new();
                    let cb = rec.callbacks();
                    let no_logger = fmi2CallbackFunctions { logger: None, ..cb };
                    let name_c = instance_name.map(|n| CString::new(n).unwrap());
                    let guid_c = guid.map(|g| CString::new(g).unwrap());
                    let cbp: *const fmi2CallbackFunctions = match callbacks {
                        0 => ptr::null(),
                        1 => &no_logger,
                        _ => &cb,
                    };
                    // A generated FMU chooses its table from its resources before the
                    // checks under test, so it gets them (NULL for a shipped binary).
                    let res_c = fmu.resources().map(|r| CString::new(r).unwrap());
                    // SAFETY: NULL or valid pointers.
                    let c = unsafe {
                        (fmu.lib.fmi2Instantiate)(
                            name_c.as_ref().map_or(ptr::null(), |n| n.as_ptr()),
                            ty,
                            guid_c
                                .as_ref()
                                .map_or(fmu.guid().as_ptr(), |g| match g.as_bytes() {
                                    b"<NULL>" => ptr::null(),
                                    b"<OTHER>" => ctx.fmu(other_of(w)).guid().as_ptr(),
                                    _ => g.as_ptr(),
                                }),
                            res_c.as_ref().map_or(ptr::null(), |r| r.as_ptr()),
                            cbp,
                            FMI2_FALSE,
                            FMI2_FALSE,
                        )
                    };
                    if !c.is_null() {
                        // SAFETY: a live component.
                        unsafe { (fmu.lib.fmi2FreeInstance)(c) };
                        return Err("returned an instance".into());
                    }
                    if let Some(n) = needle {
                        ensure!(rec.contains(n), "no log containing '{n}': {}", rec.dump());
                        ensure!(
                            rec.records()
                                .iter()
                                .all(|r| r.status.0 == 3 && r.category == "logStatusError"),
                            "{}",
                            rec.dump()
                        );
                    }
                    Ok(())
                }),
            )
        };
        for (name, n, ty, g, cb, needle) in [
            (
                "NULL callbacks",
                Some("x"),
                FMI2_CO_SIMULATION,
                None,
                0,
                None,
            ),
            (
                "a NULL logger",
                Some("x"),
                FMI2_CO_SIMULATION,
                None,
                1,
                None,
            ),
            (
                "an empty instance name",
                Some(""),
                FMI2_CO_SIMULATION,
                None,
                2,
                Some("instanceName must be a non-empty string"),
            ),
            (
                "a NULL instance name",
                None,
                FMI2_CO_SIMULATION,
                None,
                2,
                Some("instanceName must be a non-empty string"),
            ),
            (
                "a wrong GUID",
                Some("x"),
                FMI2_CO_SIMULATION,
                Some("{00000000-0000-0000-0000-000000000000}"),
                2,
                Some("does not match this binary's GUID"),
            ),
            (
                "a NULL GUID",
                Some("x"),
                FMI2_CO_SIMULATION,
                Some("<NULL>"),
                2,
                Some("fmuGUID NULL"),
            ),
            (
                "the GUID of the other FMU",
                Some("x"),
                FMI2_CO_SIMULATION,
                Some("<OTHER>"),
                2,
                Some("does not match"),
            ),
            (
                "fmuType = fmi2ModelExchange",
                Some("x"),
                FMI2_MODEL_EXCHANGE,
                None,
                2,
                Some("supports Co-Simulation only"),
            ),
            (
                "fmuType = 7",
                Some("x"),
                7,
                None,
                2,
                Some("supports Co-Simulation only"),
            ),
        ] {
            let (name, run) = inst_case(name, n, ty, g, cb, needle);
            add(name, run);
        }
        add(
            format!(
                "{id}: fmi2Instantiate with its resources (NULL for a shipped binary) and NULL memory callbacks works"
            ),
            Box::new(move |ctx| {
                let inst = drive(ctx.fmu(w), St::StepComplete)?;
                ensure!(inst.rec.records().is_empty(), "{}", inst.dump());
                Ok(())
            }),
        );
        add(
            format!("{id}: resources of the unpacked FMU give the same run as NULL resources"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                if !fmu.is_shipped() {
                    // A generated FMU's table comes from its resources: without them
                    // (here: after they were given once) it refuses to instantiate.
                    ensure!(
                        fmu.instantiate_without_resources("nores").is_none(),
                        "a generated FMU instantiated without its resources"
                    );
                    return Ok(());
                }
                let unpacked = Unpacked::new(w);
                let with = fmu
                    .instantiate("res", Some(&unpacked.resources_uri()))
                    .ok_or("NULL with resources")?;
                let without = fmu.new_instance("nores");
                let a = full_run(&with, 100)?;
                let b = full_run(&without, 100)?;
                ensure!(a == b, "runs differ");
                Ok(())
            }),
        );
        add(
            format!("{id}: an unusable fmuResourceLocation is reported, never a crash"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                for uri in [
                    "http://example.invalid/r",
                    "relative/dir",
                    "file:///nonexistent%20dir/resources",
                    "file:///a%zz",
                ] {
                    let inst = fmu.instantiate("res", Some(uri));
                    if !fmu.is_shipped() {
                        // A generated FMU needs its resources to know its table.
                        ensure!(inst.is_none(), "{uri}: a generated FMU instantiated");
                        continue;
                    }
                    let Some(inst) = inst else {
                        return Err(format!("{uri}: instantiate returned NULL"));
                    };
                    let st = inst.init(0.0, None);
                    match w {
                        // The plant needs no resources.
                        Which::Plant => st?,
                        Which::Controller => {
                            ensure!(
                                st.is_err(),
                                "{uri}: initialization succeeded without a model file"
                            );
                            ensure!(inst.logged("model_file"), "{uri}: {}", inst.dump());
                        }
                    }
                }
                Ok(())
            }),
        );

        // ---- the state machine ----------------------------------------------------
        for s in St::ALL {
            for f in F::all() {
                let legal = f.legal(s);
                let name = if legal {
                    format!("{id}: {} is legal in {}", f.name(), s.name())
                } else {
                    format!(
                        "{id}: {} is illegal in {}: fmi2Error, logged",
                        f.name(),
                        s.name()
                    )
                };
                add(
                    name,
                    Box::new(move |ctx| {
                        let fmu = ctx.fmu(w);
                        let aux = Aux::new(fmu)?;
                        let inst = drive(fmu, s)?;
                        let st = call(fmu, inst.c, f, aux.state, &aux.bytes);
                        let seq = inst.logged("illegal call sequence");
                        if legal {
                            ensure!(!seq, "refused as illegal: {}", inst.dump());
                            ensure!(st != fmi2Status::fmi2Fatal, "fmi2Fatal");
                        } else {
                            ensure!(st == ERR, "returned {st:?}");
                            ensure!(
                                inst.logged_all(&[
                                    &f.name(),
                                    &format!("state {}", s.name()),
                                    "illegal call sequence"
                                ]),
                                "no message naming {} and {}: {}",
                                f.name(),
                                s.name(),
                                inst.dump()
                            );
                            let recs = inst.rec.records();
                            ensure!(
                                recs.iter()
                                    .all(|r| r.status.0 == 3 && r.category == "logStatusError"),
                                "{}",
                                inst.dump()
                            );
                        }
                        Ok(())
                    }),
                );
            }
        }

        // ---- value references -----------------------------------------------------
        for (fname, ty) in [
            ("Real", Ty::Real),
            ("Integer", Ty::Integer),
            ("Boolean", Ty::Boolean),
            ("String", Ty::String),
        ] {
            for setter in [false, true] {
                let call = format!("fmi2{}{fname}", if setter { "Set" } else { "Get" });
                // Setters are tried before initialization (parameters may be set), getters
                // after a step.
                let state = if setter {
                    St::Instantiated
                } else {
                    St::StepComplete
                };
                // A value reference the FMU must refuse, and what the refusal says.
                type BadVr = fn(&ModelDescription, Ty, &str) -> (u32, String);
                let bad_vrs: [(&str, BadVr); 3] = [
                    ("unknown value reference vr_end", |md, _, _| {
                        let vr = md.vr_end();
                        (vr, format!("unknown value reference {vr}"))
                    }),
                    ("unknown value reference 4294967295", |_, _, _| {
                        (u32::MAX, format!("unknown value reference {}", u32::MAX))
                    }),
                    ("a value reference of another type", |md, ty, fname| {
                        let vr = md.variables.iter().find(|v| v.ty != ty).unwrap().vr;
                        (vr, format!("not {fname}"))
                    }),
                ];
                for (what, bad) in bad_vrs {
                    add(
                        format!("{id}: {call} with {what}"),
                        Box::new(move |ctx| {
                            let fmu = ctx.fmu(w);
                            let inst = drive(fmu, state)?;
                            let (vr, needle) = bad(&fmu.md, ty, fname);
                            let st = match (setter, ty) {
                                (false, Ty::Real) => inst.get_real(&[vr]).0,
                                (false, Ty::Integer | Ty::Enumeration) => inst.get_integer(&[vr]).0,
                                (false, Ty::Boolean) => inst.get_boolean(&[vr]).0,
                                (false, Ty::String) => inst.get_string(&[vr]).0,
                                (true, Ty::Real) => inst.set_real(&[vr], &[0.0]),
                                (true, Ty::Integer | Ty::Enumeration) => {
                                    inst.set_integer(&[vr], &[0])
                                }
                                (true, Ty::Boolean) => inst.set_boolean(&[vr], &[false]),
                                (true, Ty::String) => inst.set_string(&[vr], &["x"]),
                            };
                            ensure!(st == ERR, "returned {st:?}");
                            ensure!(inst.logged(&needle), "{}", inst.dump());
                            Ok(())
                        }),
                    );
                }
                // NULL arrays: (what, NULL vr, nvr, NULL values, state, status, message).
                for (what, null_vr, nvr, null_values, state, want, needle) in [
                    (
                        "NULL vr and nvr = 1",
                        true,
                        1,
                        false,
                        state,
                        ERR,
                        "vr is NULL but nvr = 1",
                    ),
                    (
                        "NULL value and nvr = 1",
                        false,
                        1,
                        true,
                        state,
                        ERR,
                        "value is NULL but nvr = 1",
                    ),
                    (
                        "NULL arrays and nvr = 0 is fmi2OK",
                        true,
                        0,
                        true,
                        St::StepComplete,
                        OK,
                        "",
                    ),
                ] {
                    add(
                        format!("{id}: {call} with {what}"),
                        Box::new(move |ctx| {
                            let fmu = ctx.fmu(w);
                            let inst = drive(fmu, state)?;
                            let vr = some_vr(&fmu.md, ty, None);
                            let vp: *const u32 = if null_vr { ptr::null() } else { &vr };
                            // SAFETY: a one-element array or NULL (the point of the test).
                            let st = unsafe {
                                raw_get_set(&fmu.lib, inst.c, setter, ty, vp, nvr, null_values)
                            };
                            ensure!(st == want, "returned {st:?}: {}", inst.dump());
                            ensure!(needle.is_empty() || inst.logged(needle), "{}", inst.dump());
                            Ok(())
                        }),
                    );
                }
            }
        }
        add(
            format!("{id}: a refused element leaves the whole fmi2SetReal without effect"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::StepComplete)?;
                let input = fmu.md.with_causality("input").next().unwrap().vr;
                let before = inst.get_real(&[input]).1[0];
                let st = inst.set_real(&[input, fmu.md.vr_end()], &[before + 1.0, 0.0]);
                ensure!(st == ERR, "returned {st:?}");
                let after = inst.get_real(&[input]).1[0];
                ensure!(
                    after.to_bits() == before.to_bits(),
                    "{before} became {after}"
                );
                Ok(())
            }),
        );

        // ---- causality and variability --------------------------------------------
        let md = ModelDescription::load(w);
        for v in md.variables.iter().cloned() {
            match v.causality.as_str() {
                "parameter" => {
                    let name = v.name.clone();
                    let (v1, v2) = (v.clone(), v.clone());
                    add(
                        format!(
                            "{id}: setting fixed parameter '{name}' after initialization is fmi2Error"
                        ),
                        Box::new(move |ctx| {
                            let inst = drive(ctx.fmu(w), St::StepComplete)?;
                            let st = set_start(&inst, &v1);
                            ensure!(st == ERR, "returned {st:?}");
                            ensure!(
                                inst.logged_all(&[&format!("parameter '{name}' is fixed")]),
                                "{}",
                                inst.dump()
                            );
                            ensure!(
                                inst.step(H, H) == OK,
                                "instance unusable afterwards: {}",
                                inst.dump()
                            );
                            Ok(())
                        }),
                    );
                    add(
                        format!(
                            "{id}: parameter '{}' can be set in Instantiated and InitializationMode",
                            v.name
                        ),
                        Box::new(move |ctx| {
                            for s in [St::Instantiated, St::InitializationMode] {
                                let inst = drive(ctx.fmu(w), s)?;
                                ensure!(
                                    set_start(&inst, &v2) == OK,
                                    "{}: {}",
                                    s.name(),
                                    inst.dump()
                                );
                            }
                            Ok(())
                        }),
                    );
                }
                "output" | "calculatedParameter" => {
                    let name = v.name.clone();
                    let v1 = v.clone();
                    add(
                        format!(
                            "{id}: setting {} '{name}' is fmi2Error in every state",
                            v.causality
                        ),
                        Box::new(move |ctx| {
                            for s in [St::Instantiated, St::InitializationMode, St::StepComplete] {
                                let inst = drive(ctx.fmu(w), s)?;
                                ensure!(set_start(&inst, &v1) == ERR, "accepted in {}", s.name());
                                ensure!(inst.logged(&format!("'{name}'")), "{}", inst.dump());
                            }
                            Ok(())
                        }),
                    );
                }
                "input" if v.ty == Ty::Real => {
                    for (label, x) in [
                        ("NaN", f64::NAN),
                        ("+inf", f64::INFINITY),
                        ("-inf", f64::NEG_INFINITY),
                    ] {
                        let name = v.name.clone();
                        let vr = v.vr;
                        add(
                            format!(
                                "{id}: input '{name}' = {label} is fmi2Error and leaves the value"
                            ),
                            Box::new(move |ctx| {
                                for s in
                                    [St::Instantiated, St::InitializationMode, St::StepComplete]
                                {
                                    let inst = drive(ctx.fmu(w), s)?;
                                    ensure!(inst.set_real(&[vr], &[1.5]) == OK, "{}", inst.dump());
                                    let st = inst.set_real(&[vr], &[x]);
                                    ensure!(st == ERR, "returned {st:?} in {}", s.name());
                                    ensure!(
                                        inst.logged(&format!("input '{name}' must be finite")),
                                        "{}",
                                        inst.dump()
                                    );
                                    if s != St::Instantiated {
                                        ensure!(inst.get_real(&[vr]).1[0] == 1.5, "value changed");
                                    }
                                    if s == St::StepComplete {
                                        ensure!(inst.step(H, H) == OK, "{}", inst.dump());
                                    }
                                }
                                Ok(())
                            }),
                        );
                    }
                }
                _ => {}
            }
            if v.causality == "parameter" && v.ty == Ty::Real {
                let name = v.name.clone();
                let vr = v.vr;
                add(
                    format!("{id}: parameter '{name}' = NaN is fmi2Error"),
                    Box::new(move |ctx| {
                        let inst = drive(ctx.fmu(w), St::Instantiated)?;
                        ensure!(inst.set_real(&[vr], &[f64::NAN]) == ERR, "accepted");
                        ensure!(
                            inst.logged(&format!("{name} must be a number, got NaN")),
                            "{}",
                            inst.dump()
                        );
                        Ok(())
                    }),
                );
            }
            if let (Some(max), "parameter") = (v.max, v.causality.as_str()) {
                let name = v.name.clone();
                let (vr, ty) = (v.vr, v.ty);
                add(
                    format!("{id}: parameter '{name}' above its max is fmi2Error"),
                    Box::new(move |ctx| {
                        let inst = drive(ctx.fmu(w), St::Instantiated)?;
                        let st = match ty {
                            Ty::Real => inst.set_real(&[vr], &[max + 1.0]),
                            _ => inst.set_integer(&[vr], &[max as i32 + 1]),
                        };
                        ensure!(st == ERR, "accepted");
                        ensure!(
                            inst.logged(&format!(
                                "{name} = {} is out of its allowed range",
                                max + 1.0
                            )),
                            "{}",
                            inst.dump()
                        );
                        Ok(())
                    }),
                );
            }
            if let (Some(min), "parameter") = (v.min, v.causality.as_str()) {
                let name = v.name.clone();
                let (vr, ty) = (v.vr, v.ty);
                add(
                    format!("{id}: parameter '{name}' below its min is fmi2Error"),
                    Box::new(move |ctx| {
                        let inst = drive(ctx.fmu(w), St::Instantiated)?;
                        let st = match ty {
                            Ty::Real => inst.set_real(&[vr], &[min - 1.0]),
                            _ => inst.set_integer(&[vr], &[min as i32 - 1]),
                        };
                        ensure!(st == ERR, "accepted");
                        ensure!(
                            inst.logged("is out of its allowed range"),
                            "{}",
                            inst.dump()
                        );
                        Ok(())
                    }),
                );
            }
        }

        // ---- fmi2DoStep arguments --------------------------------------------------
        let bad_steps: [(&str, f64, f64, &str); 11] = [
            (
                "h = 0",
                H,
                0.0,
                "communicationStepSize must be finite and > 0",
            ),
            (
                "h < 0",
                H,
                -H,
                "communicationStepSize must be finite and > 0",
            ),
            (
                "h = NaN",
                H,
                f64::NAN,
                "communicationStepSize must be finite and > 0",
            ),
            (
                "h = +inf",
                H,
                f64::INFINITY,
                "communicationStepSize must be finite and > 0",
            ),
            (
                "h = -inf",
                H,
                f64::NEG_INFINITY,
                "communicationStepSize must be finite and > 0",
            ),
            (
                "a communication point ahead of the FMU time",
                1.0,
                H,
                "does not match the FMU time",
            ),
            (
                "a communication point behind the FMU time",
                0.0,
                H,
                "does not match the FMU time",
            ),
            (
                "communication point NaN",
                f64::NAN,
                H,
                "does not match the FMU time",
            ),
            (
                "communication point +inf",
                f64::INFINITY,
                H,
                "does not match the FMU time",
            ),
            (
                "a step past the stop time",
                H,
                100.0,
                "passes the stop time",
            ),
            (
                "a step far past the stop time",
                H,
                1e300,
                "passes the stop time",
            ),
        ];
        for (label, t, h, needle) in bad_steps {
            add(
                format!("{id}: fmi2DoStep with {label} is fmi2Error and the instance stays usable"),
                Box::new(move |ctx| {
                    let inst = drive(ctx.fmu(w), St::StepComplete)?;
                    let st = inst.step(t, h);
                    ensure!(st == ERR, "returned {st:?}");
                    ensure!(inst.logged_all(&["fmi2DoStep", needle]), "{}", inst.dump());
                    ensure!(
                        inst.step(H, H) == OK,
                        "the next valid step failed: {}",
                        inst.dump()
                    );
                    Ok(())
                }),
            );
        }
        add(
            format!("{id}: fmi2DoStep ending exactly at the stop time is fmi2OK, one more is not"),
            Box::new(move |ctx| {
                let inst = ctx.fmu(w).new_instance("stop");
                inst.init(0.0, Some(10.0 * H))?;
                for k in 0..10 {
                    ensure!(
                        inst.step(k as f64 * H, H) == OK,
                        "step {k}: {}",
                        inst.dump()
                    );
                }
                ensure!(inst.step(10.0 * H, H) == ERR, "stepped past the stop time");
                Ok(())
            }),
        );
        add(
            format!(
                "{id}: fmi2DoStep with a huge h and no stop time returns promptly with finite outputs or fmi2Error"
            ),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                for h in [1e6, 1e12, 1e300, f64::MAX] {
                    let inst = fmu.new_instance("huge");
                    inst.init(0.0, None)?;
                    let started = Instant::now();
                    let st = inst.step(0.0, h);
                    let took = started.elapsed().as_secs_f64();
                    ensure!(took < 5.0, "h = {h:e} took {took:.1} s");
                    match st {
                        OK => {
                            let outs: Vec<u32> = fmu
                                .md
                                .with_causality("output")
                                .filter(|v| v.ty == Ty::Real)
                                .map(|v| v.vr)
                                .collect();
                            let (s, y) = inst.get_real(&outs);
                            ensure!(
                                s == OK && y.iter().all(|x| x.is_finite()),
                                "h = {h:e}: outputs {y:?}"
                            );
                        }
                        ERR => ensure!(inst.logged("fmi2DoStep"), "h = {h:e}: no message"),
                        s => return Err(format!("h = {h:e}: {s:?}")),
                    }
                }
                Ok(())
            }),
        );
        if w == Which::Controller {
            add(
                format!("{id}: fmi2DoStep with h not a multiple of Ts is fmi2Error"),
                Box::new(move |ctx| {
                    let inst = drive(ctx.fmu(w), St::StepComplete)?;
                    for h in [0.07, 0.025, 0.05 * 2.5, 0.05 * (1.0 + 1e-6)] {
                        ensure!(inst.step(H, h) == ERR, "h = {h} accepted");
                        ensure!(
                            inst.logged("is not a whole multiple of Ts"),
                            "{}",
                            inst.dump()
                        );
                    }
                    ensure!(
                        inst.step(H, 3.0 * H) == OK,
                        "h = 3 Ts refused: {}",
                        inst.dump()
                    );
                    Ok(())
                }),
            );
        }

        // ---- strings ---------------------------------------------------------------
        add(
            format!("{id}: fmi2SetString with a NULL value array or a NULL string is fmi2Error"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::Instantiated)?;
                let vr = some_vr(&fmu.md, Ty::String, None);
                let null: fmi2String = ptr::null();
                // SAFETY: NULL where the test wants it, else valid.
                let (a, b) = unsafe {
                    (
                        (fmu.lib.fmi2SetString)(inst.c, &vr, 1, ptr::null()),
                        (fmu.lib.fmi2SetString)(inst.c, &vr, 1, &null),
                    )
                };
                ensure!(a == ERR && b == ERR, "returned {a:?}, {b:?}");
                ensure!(inst.logged("value is NULL but nvr = 1"), "{}", inst.dump());
                if w == Which::Controller {
                    ensure!(
                        inst.logged("value[0] for 'model_file' is NULL"),
                        "{}",
                        inst.dump()
                    );
                    let bad = [0xffu8, 0xfe, 0];
                    let p: fmi2String = bad.as_ptr().cast();
                    // SAFETY: a NUL-terminated (non-UTF-8) string.
                    let st = unsafe { (fmu.lib.fmi2SetString)(inst.c, &vr, 1, &p) };
                    ensure!(st == ERR && inst.logged("not UTF-8"), "{}", inst.dump());
                    // Still the default model file: initialization works.
                    inst.init(0.0, None)?;
                    let (s, v) = inst.get_string(&[vr]);
                    let default = fmu.md.var("model_file").start.clone();
                    ensure!(
                        s == OK && Some(&v[0]) == default.as_ref(),
                        "model_file = {v:?}, start {default:?}"
                    );
                }
                Ok(())
            }),
        );
        if w == Which::Controller {
            add(
                format!(
                    "{id}: a model_file that is not in resources/ fails initialization with a message"
                ),
                Box::new(move |ctx| {
                    let (_unpacked, _, uri) = resources(ctx.fmu(w), w);
                    let inst = ctx.fmu(w).instantiate("mf", Some(&uri)).ok_or("NULL")?;
                    ensure!(
                        inst.set("model_file", Value::String("missing.toml".into())) == OK,
                        "{}",
                        inst.dump()
                    );
                    ensure!(inst.init(0.0, None).is_err(), "initialized");
                    ensure!(inst.logged("missing.toml"), "{}", inst.dump());
                    ensure!(inst.reset() == OK, "reset");
                    Ok(())
                }),
            );
            add(
                format!(
                    "{id}: a model_file that leads out of resources/ (.., absolute, a folder, a link) is refused without reading or quoting the file"
                ),
                Box::new(move |ctx| {
                    let (_unpacked, res, uri) = resources(ctx.fmu(w), w);
                    // A symbolic link in resources/ that points at a file outside it.
                    let outside = std::env::temp_dir()
                        .join(format!("prc-secret-{}.toml", std::process::id()));
                    std::fs::write(&outside, "root:x:0:0:root:/root:/bin/bash\n")
                        .map_err(|e| e.to_string())?;
                    let _ = std::fs::remove_file(res.join("link.toml"));
                    std::os::unix::fs::symlink(&outside, res.join("link.toml"))
                        .map_err(|e| e.to_string())?;
                    let rel = format!("../../../../../../../..{}", outside.display());
                    for name in [
                        rel.as_str(),
                        "../../../../../../../../etc/passwd",
                        "/etc/passwd",
                        "sub/arm.toml",
                        "link.toml",
                    ] {
                        let inst = ctx.fmu(w).instantiate("mf", Some(&uri)).ok_or("NULL")?;
                        ensure!(
                            inst.set("model_file", Value::String(name.into())) == OK,
                            "{}",
                            inst.dump()
                        );
                        ensure!(inst.init(0.0, None).is_err(), "{name}: initialized");
                        ensure!(inst.logged("model_file"), "{name}: {}", inst.dump());
                        ensure!(!inst.logged("root:x"), "{name} quoted: {}", inst.dump());
                    }
                    let _ = std::fs::remove_file(&outside);
                    Ok(())
                }),
            );
        }

        // ---- FMU state arguments --------------------------------------------------
        add(
            format!("{id}: FMU-state functions with NULL pointers are fmi2Error"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::StepComplete)?;
                let lib = &fmu.lib;
                let mut state = inst.new_state();
                let mut size = 0usize;
                let mut buf = [0u8; 16];
                let mut out: fmi2FMUstate = ptr::null_mut();
                // SAFETY: NULL where the test wants it, else valid.
                let results = unsafe {
                    [
                        (
                            "fmi2GetFMUstate(NULL)",
                            (lib.fmi2GetFMUstate)(inst.c, ptr::null_mut()),
                        ),
                        (
                            "fmi2SetFMUstate(NULL)",
                            (lib.fmi2SetFMUstate)(inst.c, ptr::null_mut()),
                        ),
                        (
                            "fmi2FreeFMUstate(NULL)",
                            (lib.fmi2FreeFMUstate)(inst.c, ptr::null_mut()),
                        ),
                        (
                            "fmi2SerializedFMUstateSize(NULL state)",
                            (lib.fmi2SerializedFMUstateSize)(inst.c, ptr::null_mut(), &mut size),
                        ),
                        (
                            "fmi2SerializedFMUstateSize(NULL size)",
                            (lib.fmi2SerializedFMUstateSize)(inst.c, state, ptr::null_mut()),
                        ),
                        (
                            "fmi2SerializeFMUstate(NULL state)",
                            (lib.fmi2SerializeFMUstate)(
                                inst.c,
                                ptr::null_mut(),
                                buf.as_mut_ptr().cast(),
                                16,
                            ),
                        ),
                        (
                            "fmi2SerializeFMUstate(NULL buffer)",
                            (lib.fmi2SerializeFMUstate)(inst.c, state, ptr::null_mut(), 1 << 20),
                        ),
                        (
                            "fmi2SerializeFMUstate(small buffer)",
                            (lib.fmi2SerializeFMUstate)(inst.c, state, buf.as_mut_ptr().cast(), 16),
                        ),
                        (
                            "fmi2DeSerializeFMUstate(NULL bytes)",
                            (lib.fmi2DeSerializeFMUstate)(inst.c, ptr::null(), 100, &mut out),
                        ),
                        (
                            "fmi2DeSerializeFMUstate(NULL state)",
                            (lib.fmi2DeSerializeFMUstate)(
                                inst.c,
                                buf.as_ptr().cast(),
                                16,
                                ptr::null_mut(),
                            ),
                        ),
                    ]
                };
                for (what, st) in results {
                    ensure!(st == ERR, "{what} returned {st:?}");
                }
                ensure!(
                    buf == [0u8; 16],
                    "a refused serialization wrote into the buffer"
                );
                ensure!(inst.free_state(&mut state) == OK && state.is_null(), "free");
                ensure!(inst.step(H, H) == OK, "{}", inst.dump());
                Ok(())
            }),
        );
        add(
            format!("{id}: fmi2DeSerializeFMUstate refuses random bytes"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::StepComplete)?;
                let mut rng = SplitMix(0x5eed ^ w as u64);
                for n in [0usize, 1, 7, 8, 16, 64, 1000, 100_000] {
                    for _ in 0..8 {
                        let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                        let (st, s) = inst.deserialize(&bytes);
                        ensure!(st == ERR && s.is_null(), "{n} random bytes: {st:?}");
                        let mut with_magic = b"PRCFMU2\0".to_vec();
                        with_magic.extend_from_slice(&bytes);
                        let (st, s) = inst.deserialize(&with_magic);
                        ensure!(st == ERR && s.is_null(), "magic + {n} random bytes: {st:?}");
                    }
                }
                ensure!(inst.logged("bad magic number"), "{}", inst.dump());
                ensure!(inst.step(H, H) == OK, "{}", inst.dump());
                Ok(())
            }),
        );
        add(
            format!(
                "{id}: fmi2DeSerializeFMUstate refuses every truncation and every corrupted byte"
            ),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::StepComplete)?;
                let state = inst.new_state();
                let bytes = inst.serialize(state).map_err(|s| format!("{s:?}"))?;
                let mut state = state;
                inst.free_state(&mut state);
                for n in 0..bytes.len() {
                    let (st, s) = inst.deserialize(&bytes[..n]);
                    ensure!(
                        st == ERR && s.is_null(),
                        "truncated to {n} of {} bytes: {st:?}",
                        bytes.len()
                    );
                }
                let mut longer = bytes.clone();
                longer.push(0);
                ensure!(
                    inst.deserialize(&longer).0 == ERR,
                    "one byte too many accepted"
                );
                for i in 0..bytes.len() {
                    let mut b = bytes.clone();
                    b[i] ^= 0x20;
                    let (st, s) = inst.deserialize(&b);
                    ensure!(st == ERR && s.is_null(), "byte {i} flipped: {st:?}");
                }
                let (st, mut s) = inst.deserialize(&bytes);
                ensure!(st == OK, "the intact bytes were refused: {}", inst.dump());
                ensure!(
                    inst.set_state(s) == OK && inst.free_state(&mut s) == OK,
                    "restore"
                );
                ensure!(inst.step(H, H) == OK, "{}", inst.dump());
                Ok(())
            }),
        );
        add(
            format!("{id}: fmi2DeSerializeFMUstate refuses a state of the other FMU, naming it"),
            Box::new(move |ctx| {
                let other = other_of(w);
                let o = drive(ctx.fmu(other), St::StepComplete)?;
                let mut os = o.new_state();
                let bytes = o.serialize(os).map_err(|s| format!("{s:?}"))?;
                o.free_state(&mut os);
                let inst = drive(ctx.fmu(w), St::StepComplete)?;
                let (st, s) = inst.deserialize(&bytes);
                ensure!(st == ERR && s.is_null(), "accepted: {st:?}");
                ensure!(
                    inst.logged(&format!("saved by model '{}'", ctx.fmu(other).id())),
                    "{}",
                    inst.dump()
                );
                Ok(())
            }),
        );

        // ---- status queries ----------------------------------------------------------
        add(
            format!("{id}: fmi2Get*Status report the documented values"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::StepComplete)?;
                let lib = &fmu.lib;
                let mut r = 0.0;
                let mut b = 7;
                let mut st = fmi2Status::fmi2OK;
                // SAFETY: valid pointers.
                unsafe {
                    ensure!(
                        (lib.fmi2GetRealStatus)(inst.c, FMI2_LAST_SUCCESSFUL_TIME, &mut r) == OK
                            && r == H,
                        "last successful time {r}"
                    );
                    ensure!(
                        (lib.fmi2GetBooleanStatus)(inst.c, FMI2_TERMINATED, &mut b) == OK
                            && b == FMI2_FALSE,
                        "terminated {b}"
                    );
                    ensure!(
                        (lib.fmi2GetStatus)(inst.c, FMI2_DO_STEP_STATUS, &mut st) == ERR,
                        "fmi2DoStepStatus without a pending step"
                    );
                    ensure!(
                        (lib.fmi2GetRealStatus)(inst.c, 99, &mut r) == ERR,
                        "unknown kind"
                    );
                    ensure!(
                        (lib.fmi2GetStatus)(inst.c, FMI2_DO_STEP_STATUS, ptr::null_mut()) == ERR,
                        "NULL value"
                    );
                    ensure!(
                        (lib.fmi2GetRealStatus)(inst.c, FMI2_LAST_SUCCESSFUL_TIME, ptr::null_mut())
                            == ERR,
                        "NULL value"
                    );
                    ensure!(
                        (lib.fmi2GetBooleanStatus)(inst.c, FMI2_TERMINATED, ptr::null_mut()) == ERR,
                        "NULL value"
                    );
                    ensure!(
                        (lib.fmi2GetIntegerStatus)(inst.c, FMI2_DO_STEP_STATUS, ptr::null_mut())
                            == ERR,
                        "NULL value"
                    );
                    ensure!(
                        (lib.fmi2GetStringStatus)(inst.c, FMI2_PENDING_STATUS, ptr::null_mut())
                            == ERR,
                        "NULL value"
                    );
                }
                ensure!(inst.step(H, H) == OK, "{}", inst.dump());
                Ok(())
            }),
        );
        add(
            format!("{id}: fmi2SetDebugLogging with bad categories is fmi2Error"),
            Box::new(move |ctx| {
                let fmu = ctx.fmu(w);
                let inst = drive(fmu, St::StepComplete)?;
                let lib = &fmu.lib;
                let unknown = [c"logNothing".as_ptr()];
                let null: [fmi2String; 1] = [ptr::null()];
                let good = [c"logEvents".as_ptr(), c"logAll".as_ptr()];
                // SAFETY: valid arrays of the given lengths, or NULL.
                unsafe {
                    ensure!(
                        (lib.fmi2SetDebugLogging)(inst.c, 1, 1, unknown.as_ptr()) == ERR,
                        "unknown"
                    );
                    ensure!(
                        inst.logged("unknown log category 'logNothing'"),
                        "{}",
                        inst.dump()
                    );
                    ensure!(
                        (lib.fmi2SetDebugLogging)(inst.c, 1, 1, null.as_ptr()) == ERR,
                        "NULL element"
                    );
                    ensure!(
                        (lib.fmi2SetDebugLogging)(inst.c, 1, 3, ptr::null()) == ERR,
                        "NULL array"
                    );
                    ensure!(
                        (lib.fmi2SetDebugLogging)(inst.c, 1, 2, good.as_ptr()) == OK,
                        "known categories"
                    );
                }
                inst.rec.take();
                ensure!(inst.step(H, H) == OK, "{}", inst.dump());
                ensure!(
                    inst.rec
                        .records()
                        .iter()
                        .any(|r| r.category == "logAll" && r.message.contains("fmi2DoStep")),
                    "logAll is on: {}",
                    inst.dump()
                );
                Ok(())
            }),
        );

        // ---- free and reset in every state ------------------------------------------
        for s in St::ALL {
            add(
                format!("{id}: fmi2FreeInstance in {}", s.name()),
                Box::new(move |ctx| {
                    let inst = drive(ctx.fmu(w), s)?;
                    // A live FMU state must not keep the instance alive or dangle.
                    let mut state = inst.new_state();
                    let keep = ctx.fmu(w).new_instance("keeper");
                    inst.free();
                    ensure!(
                        keep.set_state(state) == OK,
                        "the state outlived its instance: {}",
                        keep.dump()
                    );
                    ensure!(keep.free_state(&mut state) == OK, "free state");
                    Ok(())
                }),
            );
            add(
                format!(
                    "{id}: fmi2Reset in {} then a full run equals a fresh instance bit for bit",
                    s.name()
                ),
                Box::new(move |ctx| {
                    let fmu = ctx.fmu(w);
                    let inst = fmu.new_instance("reset");
                    non_default_setup(&inst)?;
                    match s {
                        St::Instantiated => {}
                        St::InitializationMode => {
                            ensure!(
                                inst.setup(1.0, Some(5.0)) == OK && inst.enter() == OK,
                                "init mode"
                            );
                        }
                        St::StepComplete | St::Terminated => {
                            inst.init(1.0, Some(50.0))?;
                            full_run_from(&inst, 1.0, 30)?;
                            if s == St::Terminated {
                                ensure!(inst.terminate() == OK, "terminate");
                            }
                        }
                        St::Error => {
                            ensure!(
                                poison(&inst) == OK
                                    && inst.setup(0.0, None) == OK
                                    && inst.enter() == OK,
                                "poison"
                            );
                            ensure!(inst.exit() == ERR, "exit accepted a bad parameter");
                        }
                    }
                    ensure!(inst.reset() == OK, "reset in {}: {}", s.name(), inst.dump());
                    let a = full_run(&inst, 120)?;
                    let fresh = fmu.new_instance("fresh");
                    let b = full_run(&fresh, 120)?;
                    ensure!(a == b, "the run after reset differs from a fresh instance");
                    Ok(())
                }),
            );
        }
    }
    cases
}

/// Set `v` to its start value with the setter of its type.
fn set_start(inst: &Instance<'_>, v: &Var) -> fmi2Status {
    match v.ty {
        Ty::Real => inst.set_real(&[v.vr], &[v.start_f64().unwrap_or(0.0)]),
        Ty::Integer | Ty::Enumeration => {
            inst.set_integer(&[v.vr], &[v.start_f64().unwrap_or(0.0) as i32])
        }
        Ty::Boolean => inst.set_boolean(&[v.vr], &[v.start_f64() == Some(1.0)]),
        Ty::String => inst.set_string(&[v.vr], &[v.start.as_deref().unwrap_or("")]),
    }
}

/// Steps with a fixed input from `t0` (no recording).
fn full_run_from(inst: &Instance<'_>, t0: f64, n: usize) -> Result<(), String> {
    for k in 0..n {
        ensure!(
            inst.step(t0 + k as f64 * H, H) == OK,
            "step {k}: {}",
            inst.dump()
        );
    }
    Ok(())
}

fn main() {
    // A failing case panics inside catch_unwind; keep the default hook quiet about it.
    std::panic::set_hook(Box::new(|_| {}));
    let cases = cases();
    let started = Instant::now();
    let mut failed = Vec::new();
    let mut n = 0;
    for pair in Pair::ALL {
        let (plant, ctrl) = pair.load();
        let ctx = Ctx { plant, ctrl };
        for case in &cases {
            n += 1;
            let result = catch_unwind(AssertUnwindSafe(|| (case.run)(&ctx))).unwrap_or_else(|p| {
                Err(format!(
                    "panicked: {}",
                    p.downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default()
                ))
            });
            if let Err(e) = result {
                let e: String = e.chars().take(2000).collect();
                println!("FAILED [{}] {}: {e}", pair.name(), case.name);
                failed.push(case.name.clone());
            }
        }
    }
    println!(
        "misuse suite (plant + controller binaries of the {} pairs: shipped, generated Arm, 3x3 and 2x3): {n} cases, {} passed ({:.1} s)",
        Pair::ALL.len(),
        n - failed.len(),
        started.elapsed().as_secs_f64()
    );
    if !failed.is_empty() {
        println!("{} failed", failed.len());
        std::process::exit(1);
    }
}
