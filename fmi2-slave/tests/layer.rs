//! The FMI layer driven through its generic API with a small integrator model, and a real
//! variadic C logger recording what it says.

use std::ffi::{CStr, CString};
use std::ptr;

use fmi2_slave::ffi::*;
use fmi2_slave::{
    Context, DefaultExperiment, InstantiateContext, Model, ModelInfo, Resources, Start, StepError,
    Values, Variability, Variable, api, guid,
};
use fmi2_testkit::Recorder;

const K: u32 = 0;
const N: u32 = 1;
const FLAG: u32 = 2;
const LABEL: u32 = 3;
const U: u32 = 4;
const Y: u32 = 5;
const COUNT: u32 = 6;
const FAIL_AT: u32 = 7;
const PANIC_AT: u32 = 8;

static VARIABLES: [Variable; 9] = [
    Variable::real("k", K)
        .parameter(Start::Real(1.0))
        .range(-10.0, 10.0)
        .describe("gain"),
    Variable::integer("n", N)
        .parameter(Start::Integer(3))
        .range(1.0, 100.0),
    Variable::boolean("flag", FLAG).parameter(Start::Boolean(false)),
    Variable::string("label", LABEL).parameter(Start::String("start%s")),
    Variable::real("u", U).input(Start::Real(0.0), Variability::Continuous),
    Variable::real("y", Y).output(Variability::Continuous),
    Variable::integer("count", COUNT).output(Variability::Discrete),
    Variable::integer("fail_at", FAIL_AT).parameter(Start::Integer(-1)),
    Variable::integer("panic_at", PANIC_AT).parameter(Start::Integer(-1)),
];

static INFO: ModelInfo = ModelInfo {
    model_name: "Integrator",
    model_identifier: "Integrator",
    description: "y' = k u, exact for held u",
    version: "0.0.1",
    can_handle_variable_step: true,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        step_size: 0.1,
    },
    units: &[],
    variables: &VARIABLES,
    documentation_html: "<p>test</p>",
    resources: &[],
};

#[derive(Clone, Debug, PartialEq)]
struct Integrator {
    x: f64,
    steps: i32,
    resources: Resources,
}

impl Model for Integrator {
    const STATE_VERSION: u32 = 1;
    type State = (f64, i32);
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(ctx: &InstantiateContext<'_>) -> Result<Self, String> {
        Ok(Integrator {
            x: 0.0,
            steps: 0,
            resources: ctx.resources.clone(),
        })
    }
    fn initialize(&mut self, v: &mut Values, ctx: &Context<'_>) -> Result<(), String> {
        if v.b(FLAG) && v.i(N) > 50 {
            return Err("n must be <= 50 when flag is set".into());
        }
        self.x = 0.0;
        self.steps = 0;
        v.set_r(Y, self.x);
        v.set_i(COUNT, 0);
        ctx.logger
            .event(|| format!("initialized with 100% of {}", v.s(LABEL)));
        Ok(())
    }
    fn do_step(
        &mut self,
        v: &mut Values,
        ctx: &Context<'_>,
        _t: f64,
        h: f64,
    ) -> Result<(), StepError> {
        if self.steps == v.i(FAIL_AT) {
            return Err(StepError::Failed("requested failure".into()));
        }
        if self.steps == v.i(PANIC_AT) {
            panic!("requested panic");
        }
        if h > 10.0 {
            return Err(StepError::Rejected("h too large".into()));
        }
        self.x += v.r(K) * v.r(U) * h;
        self.steps += 1;
        v.set_r(Y, self.x);
        v.set_i(COUNT, self.steps);
        ctx.logger.trace(|| "stepped".into());
        Ok(())
    }
    fn save_state(&self) -> (f64, i32) {
        (self.x, self.steps)
    }
    fn restore_state(
        &mut self,
        (x, steps): (f64, i32),
        v: &Values,
        _c: &Context<'_>,
    ) -> Result<(), String> {
        // Like the real models: the restored parameters must make a valid model.
        if v.b(FLAG) && v.i(N) > 50 {
            return Err("n > 50 with flag".into());
        }
        self.x = x;
        self.steps = steps;
        Ok(())
    }
}

type M = Integrator;
const OK: fmi2Status = fmi2Status::fmi2OK;
const ERR: fmi2Status = fmi2Status::fmi2Error;

fn guid_c() -> CString {
    CString::new(guid::guid(&INFO)).unwrap()
}

fn instantiate(rec: &Recorder, logging: bool) -> fmi2Component {
    let cb = rec.callbacks();
    let name = CString::new("inst1").unwrap();
    let g = guid_c();
    let res = CString::new("file:///tmp/some%20dir/resources/").unwrap();
    // SAFETY: valid strings and callbacks for the duration of the call.
    unsafe {
        api::instantiate::<M>(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            res.as_ptr(),
            &cb,
            0,
            logging as i32,
        )
    }
}

fn init(c: fmi2Component) {
    // SAFETY: `c` is a live instance.
    unsafe {
        assert_eq!(api::setup_experiment::<M>(c, 0, 0.0, 0.0, 1, 10.0), OK);
        assert_eq!(api::enter_initialization_mode::<M>(c), OK);
        assert_eq!(api::exit_initialization_mode::<M>(c), OK);
    }
}

fn get_r(c: fmi2Component, vr: u32) -> f64 {
    let mut x = f64::NAN;
    // SAFETY: one-element arrays.
    assert_eq!(unsafe { api::get_real::<M>(c, &vr, 1, &mut x) }, OK);
    x
}

fn set_r(c: fmi2Component, vr: u32, x: f64) -> fmi2Status {
    // SAFETY: one-element arrays.
    unsafe { api::set_real::<M>(c, &vr, 1, &x) }
}

fn step(c: fmi2Component, t: f64, h: f64) -> fmi2Status {
    // SAFETY: live instance.
    unsafe { api::do_step::<M>(c, t, h, 1) }
}

#[test]
fn table_is_valid_and_xml_lists_everything() {
    INFO.validate().unwrap();
    let xml = fmi2_slave::xml::model_description(&INFO);
    for v in &VARIABLES {
        assert!(xml.contains(&format!("name=\"{}\"", v.name)));
    }
    assert!(xml.contains(&guid::guid(&INFO)));
    assert!(xml.contains("<Unknown index=\"6\" dependencies=\"\"/>"));
    assert!(xml.contains("start=\"start%s\""));
    let html = fmi2_slave::html::documentation(&INFO);
    assert!(html.contains("<code>fail_at</code>"));
}

#[test]
fn full_run_and_values() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    assert!(!c.is_null(), "{}", rec.dump());
    assert_eq!(set_r(c, K, 2.0), OK);
    init(c);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(set_r(c, U, 1.5), OK);
        assert_eq!(step(c, t, 0.1), OK);
        t += 0.1;
    }
    assert!((get_r(c, Y) - 3.0).abs() < 1e-12);
    let mut n = 0;
    // SAFETY: one-element arrays.
    assert_eq!(unsafe { api::get_integer::<M>(c, &COUNT, 1, &mut n) }, OK);
    assert_eq!(n, 10);
    let mut last = 0.0;
    // SAFETY: live instance.
    assert_eq!(
        unsafe { api::get_real_status::<M>(c, FMI2_LAST_SUCCESSFUL_TIME, &mut last) },
        OK
    );
    assert!((last - 1.0).abs() < 1e-12);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(api::terminate::<M>(c), OK);
        api::free_instance::<M>(c);
    }
    assert!(
        rec.records().iter().all(|r| r.status.0 == 0),
        "{}",
        rec.dump()
    );
}

#[test]
fn instantiate_refusals_are_logged() {
    let rec = Recorder::new();
    let cb = rec.callbacks();
    let g = guid_c();
    let name = CString::new("x").unwrap();
    let empty = CString::new("").unwrap();
    let bad = CString::new("{wrong}").unwrap();
    // SAFETY: valid or NULL pointers throughout.
    unsafe {
        assert!(
            api::instantiate::<M>(name.as_ptr(), 1, g.as_ptr(), ptr::null(), ptr::null(), 0, 0)
                .is_null()
        );
        let no_logger = fmi2CallbackFunctions { logger: None, ..cb };
        assert!(
            api::instantiate::<M>(name.as_ptr(), 1, g.as_ptr(), ptr::null(), &no_logger, 0, 0)
                .is_null()
        );
        assert!(
            api::instantiate::<M>(empty.as_ptr(), 1, g.as_ptr(), ptr::null(), &cb, 0, 0).is_null()
        );
        assert!(rec.contains("instanceName must be a non-empty string"));
        assert!(
            api::instantiate::<M>(ptr::null(), 1, g.as_ptr(), ptr::null(), &cb, 0, 0).is_null()
        );
        assert!(
            api::instantiate::<M>(name.as_ptr(), 1, bad.as_ptr(), ptr::null(), &cb, 0, 0).is_null()
        );
        assert!(rec.contains("fmuGUID '{wrong}' does not match"));
        assert!(
            api::instantiate::<M>(name.as_ptr(), 1, ptr::null(), ptr::null(), &cb, 0, 0).is_null()
        );
        assert!(rec.contains("fmuGUID NULL"));
        assert!(
            api::instantiate::<M>(
                name.as_ptr(),
                FMI2_MODEL_EXCHANGE,
                g.as_ptr(),
                ptr::null(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(rec.contains("supports Co-Simulation only"));
        // NULL resources and NULL memory callbacks are fine.
        let c = api::instantiate::<M>(name.as_ptr(), 1, g.as_ptr(), ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        api::free_instance::<M>(c);
    }
}

#[test]
fn null_component_is_an_error_everywhere() {
    let n = ptr::null_mut();
    let mut x = 0.0;
    let mut i = 0;
    let mut s: fmi2FMUstate = ptr::null_mut();
    // SAFETY: NULL component is exactly what is tested; other pointers are valid.
    unsafe {
        assert_eq!(api::set_debug_logging::<M>(n, 1, 0, ptr::null()), ERR);
        assert_eq!(api::setup_experiment::<M>(n, 0, 0.0, 0.0, 0, 0.0), ERR);
        assert_eq!(api::enter_initialization_mode::<M>(n), ERR);
        assert_eq!(api::exit_initialization_mode::<M>(n), ERR);
        assert_eq!(api::terminate::<M>(n), ERR);
        assert_eq!(api::reset::<M>(n), ERR);
        assert_eq!(api::get_real::<M>(n, &Y, 1, &mut x), ERR);
        assert_eq!(api::get_integer::<M>(n, &N, 1, &mut i), ERR);
        assert_eq!(api::set_real::<M>(n, &U, 1, &x), ERR);
        assert_eq!(api::get_fmu_state::<M>(n, &mut s), ERR);
        assert_eq!(api::do_step::<M>(n, 0.0, 0.1, 0), ERR);
        assert_eq!(api::cancel_step::<M>(n), ERR);
        assert_eq!(
            api::get_real_status::<M>(n, FMI2_LAST_SUCCESSFUL_TIME, &mut x),
            ERR
        );
        api::free_instance::<M>(n);
    }
}

#[test]
fn illegal_sequences_name_function_and_state() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    assert_eq!(step(c, 0.0, 0.1), ERR);
    assert!(
        rec.contains("fmi2DoStep: illegal call sequence: the FMU is in state Instantiated"),
        "{}",
        rec.dump()
    );
    // SAFETY: live instance.
    unsafe {
        assert_eq!(api::exit_initialization_mode::<M>(c), ERR);
        assert_eq!(api::terminate::<M>(c), ERR);
        let mut x = 0.0;
        assert_eq!(api::get_real::<M>(c, &Y, 1, &mut x), ERR);
        init(c);
        assert_eq!(api::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0), ERR);
        assert!(rec.contains("fmi2SetupExperiment: illegal call sequence: the FMU is in state StepComplete, fmi2SetupExperiment is allowed only in Instantiated"));
        assert_eq!(api::cancel_step::<M>(c), ERR);
        assert!(rec.contains("fmi2CancelStep: illegal call sequence"));
        assert_eq!(api::terminate::<M>(c), OK);
        assert_eq!(step(c, 0.0, 0.1), ERR);
        assert_eq!(set_r(c, U, 1.0), ERR);
        assert_eq!(api::reset::<M>(c), OK);
        assert_eq!(api::free_instance::<M>(c), ());
    }
}

#[test]
fn value_access_checks() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    init(c);
    let mut x = 0.0;
    let bad = 99u32;
    // SAFETY: the pointers are valid except where NULL is the point of the test.
    unsafe {
        assert_eq!(api::get_real::<M>(c, &bad, 1, &mut x), ERR);
        assert!(rec.contains("unknown value reference 99"));
        assert_eq!(api::get_real::<M>(c, &N, 1, &mut x), ERR);
        assert!(rec.contains("value reference 1 is 'n' of type Integer, not Real"));
        assert_eq!(api::get_real::<M>(c, ptr::null(), 1, &mut x), ERR);
        assert!(rec.contains("vr is NULL but nvr = 1"));
        assert_eq!(api::get_real::<M>(c, &Y, 1, ptr::null_mut()), ERR);
        assert!(rec.contains("value is NULL but nvr = 1"));
        assert_eq!(api::get_real::<M>(c, ptr::null(), 0, ptr::null_mut()), OK);
        assert_eq!(set_r(c, Y, 1.0), ERR);
        assert!(rec.contains("'y' is an output; outputs cannot be set"));
        assert_eq!(set_r(c, K, 3.0), ERR);
        assert!(rec.contains("parameter 'k' is fixed"));
        // Atomic: a refused value leaves every value as it was.
        let vrs = [U, U];
        assert_eq!(
            api::set_real::<M>(c, vrs.as_ptr(), 2, [5.0, f64::NAN].as_ptr()),
            ERR
        );
        assert!(rec.contains("input 'u' must be finite, got NaN"));
        assert_eq!(get_r(c, U), 0.0);
        assert_eq!(set_r(c, U, f64::INFINITY), ERR);
        assert_eq!(set_r(c, U, f64::NEG_INFINITY), ERR);
        // The finite extremes are inputs like any other (the after-initialization fast
        // path bounds inputs by ±f64::MAX).
        assert_eq!(set_r(c, U, f64::MAX), OK);
        assert_eq!(get_r(c, U), f64::MAX);
        assert_eq!(set_r(c, U, -f64::MAX), OK);
        assert_eq!(set_r(c, U, 0.0), OK);
        // Not a Real, or no variable, among accepted values: refused with the reason,
        // nothing stored.
        for (vr, why) in [
            (N, "value reference 1 is 'n' of type Integer, not Real"),
            (bad, "unknown value reference 99"),
        ] {
            let vrs = [U, vr];
            assert_eq!(
                api::set_real::<M>(c, vrs.as_ptr(), 2, [7.0, 1.0].as_ptr()),
                ERR
            );
            assert!(rec.contains(why), "{why}");
            assert_eq!(get_r(c, U), 0.0);
            let mut two = [0.0; 2];
            assert_eq!(
                api::get_real::<M>(c, vrs.as_ptr(), 2, two.as_mut_ptr()),
                ERR
            );
        }
        assert_eq!(api::set_string::<M>(c, &LABEL, 1, ptr::null()), ERR);
        let p: fmi2String = ptr::null();
        api::reset::<M>(c);
        assert_eq!(api::set_string::<M>(c, &LABEL, 1, &p), ERR);
        assert!(rec.contains("value[0] for 'label' is NULL"));
        assert_eq!(set_r(c, K, 11.0), ERR);
        assert!(rec.contains("k = 11 is out of its allowed range [-10, 10]"));
        let big = 0i32;
        assert_eq!(api::set_integer::<M>(c, &N, 1, &big), ERR);
        api::free_instance::<M>(c);
    }
}

#[test]
fn strings_are_copied_and_stay_valid() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    let s = CString::new("hello 100%").unwrap();
    let p = s.as_ptr();
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(api::set_string::<M>(c, &LABEL, 1, &p), OK);
        drop(s);
        init(c);
        let mut out: [fmi2String; 2] = [ptr::null(); 2];
        let vrs = [LABEL, LABEL];
        assert_eq!(
            api::get_string::<M>(c, vrs.as_ptr(), 2, out.as_mut_ptr()),
            OK
        );
        let mut x = 0.0;
        assert_eq!(api::get_real::<M>(c, &Y, 1, &mut x), OK);
        assert_eq!(CStr::from_ptr(out[0]).to_str().unwrap(), "hello 100%");
        assert_eq!(CStr::from_ptr(out[1]).to_str().unwrap(), "hello 100%");
        api::free_instance::<M>(c);
    }
}

#[test]
fn do_step_time_checks() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    init(c);
    assert_eq!(step(c, 0.0, 0.0), ERR);
    assert!(rec.contains("communicationStepSize must be finite and > 0, got 0"));
    assert_eq!(step(c, 0.0, -1.0), ERR);
    assert_eq!(step(c, 0.0, f64::NAN), ERR);
    assert_eq!(step(c, 0.5, 0.1), ERR);
    assert!(rec.contains("currentCommunicationPoint = 0.5 does not match the FMU time 0"));
    assert_eq!(step(c, f64::NAN, 0.1), ERR);
    assert_eq!(step(c, 0.0, 10.5), ERR);
    assert!(rec.contains("passes the stop time 10"));
    assert_eq!(
        step(c, 0.0, 0.1),
        OK,
        "usage errors leave the instance usable"
    );
    // Drift of a master accumulating t += h is accepted; the FMU takes its time from t.
    let mut t = 0.1f64;
    for _ in 0..99 {
        assert_eq!(step(c, t + 1e-12, 0.05), OK);
        t += 0.05;
    }
    assert_eq!(
        step(c, t, 10.0 - t + 1e-12),
        OK,
        "a step ending at the stop time within tolerance"
    );
    // SAFETY: live instance.
    unsafe { api::free_instance::<M>(c) };
}

#[test]
fn failures_and_panics_go_to_error_and_reset_recovers() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    let two = 2i32;
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(api::set_integer::<M>(c, &PANIC_AT, 1, &two), OK);
        init(c);
        assert_eq!(step(c, 0.0, 0.1), OK);
        assert_eq!(step(c, 0.1, 0.1), OK);
        assert_eq!(step(c, 0.2, 0.1), ERR);
        assert!(
            rec.contains("internal error (panic: requested panic)"),
            "{}",
            rec.dump()
        );
        assert_eq!(step(c, 0.2, 0.1), ERR);
        assert!(rec.contains("the FMU is in state Error"));
        let mut x = 0.0;
        assert_eq!(
            api::get_real::<M>(c, &Y, 1, &mut x),
            OK,
            "values can be inspected in Error"
        );
        assert_eq!(api::reset::<M>(c), OK);
        assert_eq!(api::set_integer::<M>(c, &FAIL_AT, 1, &two), OK);
        init(c);
        assert_eq!(step(c, 0.0, 0.1), OK);
        assert_eq!(step(c, 0.1, 0.1), OK);
        assert_eq!(step(c, 0.2, 0.1), ERR);
        assert!(rec.contains("fmi2DoStep: step from t = 0.2 failed: requested failure"));
        assert_eq!(api::terminate::<M>(c), ERR);
        api::free_instance::<M>(c);
    }
}

#[test]
fn initialization_errors_are_reported_at_exit() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    let t = 1i32;
    let n = 60i32;
    // SAFETY: valid pointers.
    unsafe {
        api::set_boolean::<M>(c, &FLAG, 1, &t);
        api::set_integer::<M>(c, &N, 1, &n);
        assert_eq!(api::enter_initialization_mode::<M>(c), OK);
        let mut y = 0.0;
        assert_eq!(
            api::get_real::<M>(c, &Y, 1, &mut y),
            ERR,
            "lazy initialization fails in init mode"
        );
        assert_eq!(api::exit_initialization_mode::<M>(c), ERR);
        assert!(rec.contains("fmi2ExitInitializationMode: n must be <= 50 when flag is set"));
        assert_eq!(step(c, 0.0, 0.1), ERR);
        assert_eq!(api::reset::<M>(c), OK);
        init(c);
        api::free_instance::<M>(c);
    }
}

#[test]
fn debug_logging_is_honoured() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    init(c);
    assert!(!rec.contains("initialized"), "logEvents is off");
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(api::reset::<M>(c), OK);
        let cats = [c"logEvents".as_ptr()];
        assert_eq!(api::set_debug_logging::<M>(c, 1, 1, cats.as_ptr()), OK);
        init(c);
        let recs = rec.take();
        let ev = recs
            .iter()
            .find(|r| r.message.contains("initialized"))
            .expect("event logged");
        assert_eq!(ev.category, "logEvents");
        assert_eq!(
            ev.message, "initialized with 100% of start%s",
            "'%' passes through verbatim"
        );
        assert_eq!(ev.instance, "inst1");
        assert_eq!(step(c, 0.0, 0.1), OK);
        assert!(!rec.contains("stepped"), "logAll stays off");
        let unknown = [c"logNothing".as_ptr()];
        assert_eq!(api::set_debug_logging::<M>(c, 1, 1, unknown.as_ptr()), ERR);
        assert!(rec.contains("unknown log category 'logNothing'"));
        assert_eq!(api::set_debug_logging::<M>(c, 1, 0, ptr::null()), OK);
        assert_eq!(step(c, 0.1, 0.1), OK);
        assert!(rec.contains("stepped"));
        api::free_instance::<M>(c);
    }
}

fn run(c: fmi2Component, t0: f64, n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut t = t0;
    for i in 0..n {
        assert_eq!(set_r(c, U, (i as f64 * 0.7).sin()), OK);
        assert_eq!(step(c, t, 0.1), OK);
        t += 0.1;
        out.push(get_r(c, Y));
    }
    out
}

#[test]
fn fmu_state_round_trips_bit_for_bit() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    init(c);
    run(c, 0.0, 5);
    let mut s: fmi2FMUstate = ptr::null_mut();
    // SAFETY: valid pointers; states are freed below.
    unsafe {
        assert_eq!(api::get_fmu_state::<M>(c, &mut s), OK);
        let a = run(c, 0.5, 20);
        assert_eq!(api::set_fmu_state::<M>(c, s), OK);
        let b = run(c, 0.5, 20);
        assert_eq!(a, b);
        // Serialize, deserialize into another instance.
        let mut size = 0usize;
        assert_eq!(api::serialized_fmu_state_size::<M>(c, s, &mut size), OK);
        let mut buf = vec![0u8; size];
        assert_eq!(
            api::serialize_fmu_state::<M>(c, s, buf.as_mut_ptr().cast(), size),
            OK
        );
        let c2 = instantiate(&rec, false);
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            api::de_serialize_fmu_state::<M>(c2, buf.as_ptr().cast(), size, &mut s2),
            OK
        );
        assert_eq!(api::set_fmu_state::<M>(c2, s2), OK);
        let c2_run = run(c2, 0.5, 20);
        assert_eq!(a, c2_run);
        // Too small a buffer, truncated and corrupted bytes are refused.
        assert_eq!(
            api::serialize_fmu_state::<M>(c, s, buf.as_mut_ptr().cast(), size - 1),
            ERR
        );
        let mut s3: fmi2FMUstate = ptr::null_mut();
        for cut in [0, 8, size / 2, size - 1] {
            assert_eq!(
                api::de_serialize_fmu_state::<M>(c2, buf.as_ptr().cast(), cut, &mut s3),
                ERR
            );
        }
        assert!(s3.is_null());
        buf[size / 2] ^= 1;
        assert_eq!(
            api::de_serialize_fmu_state::<M>(c2, buf.as_ptr().cast(), size, &mut s3),
            ERR
        );
        assert!(rec.contains("checksum mismatch"), "{}", rec.dump());
        assert_eq!(api::set_fmu_state::<M>(c2, ptr::null_mut()), ERR);
        assert_eq!(api::free_fmu_state::<M>(c, &mut s), OK);
        assert!(s.is_null());
        assert_eq!(
            api::free_fmu_state::<M>(c, &mut s),
            OK,
            "freeing NULL is a no-op"
        );
        assert_eq!(api::free_fmu_state::<M>(c2, &mut s2), OK);
        api::free_instance::<M>(c);
        api::free_instance::<M>(c2);
    }
}

#[test]
fn reset_equals_fresh_instance() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    assert_eq!(set_r(c, K, -3.0), OK);
    init(c);
    run(c, 0.0, 7);
    // SAFETY: live instance.
    assert_eq!(unsafe { api::reset::<M>(c) }, OK);
    init(c);
    let a = run(c, 0.0, 10);
    let fresh = instantiate(&rec, false);
    init(fresh);
    let b = run(fresh, 0.0, 10);
    assert_eq!(a, b);
    // SAFETY: live instances.
    unsafe {
        api::free_instance::<M>(c);
        api::free_instance::<M>(fresh);
    }
}

#[test]
fn a_non_finite_output_fails_the_step() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    init(c);
    assert_eq!(set_r(c, U, 1e308), OK);
    assert_eq!(step(c, 0.0, 1.0), OK, "y = 1e308 is finite");
    assert_eq!(step(c, 1.0, 1.0), ERR, "y = 2e308 overflows");
    assert!(
        rec.contains("fmi2DoStep: the step from t = 1 by 1 produced output 'y' = inf"),
        "{}",
        rec.dump()
    );
    assert_eq!(step(c, 1.0, 1.0), ERR);
    assert!(rec.contains("the FMU is in state Error"));
    // SAFETY: live instance.
    unsafe {
        assert_eq!(api::reset::<M>(c), OK);
        init(c);
        assert_eq!(step(c, 0.0, 0.1), OK);
        api::free_instance::<M>(c);
    }
}

fn serialize_round_trip(c: fmi2Component) -> fmi2FMUstate {
    let mut s: fmi2FMUstate = ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: valid pointers; the temporary state is freed.
    unsafe {
        assert_eq!(api::get_fmu_state::<M>(c, &mut s), OK);
        assert_eq!(api::serialized_fmu_state_size::<M>(c, s, &mut size), OK);
        let mut buf = vec![0u8; size];
        assert_eq!(
            api::serialize_fmu_state::<M>(c, s, buf.as_mut_ptr().cast(), size),
            OK
        );
        assert_eq!(api::free_fmu_state::<M>(c, &mut s), OK);
        let mut back: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            api::de_serialize_fmu_state::<M>(c, buf.as_ptr().cast(), size, &mut back),
            OK,
            "a state the FMU produced must deserialize"
        );
        back
    }
}

#[test]
fn states_with_parameters_set_after_a_lazy_initialization_serialize() {
    let rec = Recorder::new();
    let c = instantiate(&rec, false);
    let t = 1i32;
    let n = 60i32;
    // SAFETY: valid pointers.
    unsafe {
        assert_eq!(api::enter_initialization_mode::<M>(c), OK);
        let mut y = 0.0;
        assert_eq!(api::get_real::<M>(c, &Y, 1, &mut y), OK, "lazy init");
        assert_eq!(api::set_boolean::<M>(c, &FLAG, 1, &t), OK);
        assert_eq!(api::set_integer::<M>(c, &N, 1, &n), OK);
        // InitializationMode, parameters changed since the lazy initialization.
        let mut s = serialize_round_trip(c);
        assert_eq!(api::set_fmu_state::<M>(c, s), OK);
        let mut got = 0;
        assert_eq!(
            api::get_integer::<M>(c, &N, 1, &mut got),
            ERR,
            "re-initializes"
        );
        assert_eq!(api::exit_initialization_mode::<M>(c), ERR);
        assert!(rec.contains("n must be <= 50 when flag is set"));
        // Error, with the bad parameters.
        let mut e = serialize_round_trip(c);
        assert_eq!(api::reset::<M>(c), OK);
        assert_eq!(api::set_fmu_state::<M>(c, e), OK);
        assert_eq!(step(c, 0.0, 0.1), ERR);
        assert!(rec.contains("the FMU is in state Error"));
        assert_eq!(api::get_integer::<M>(c, &N, 1, &mut got), OK);
        assert_eq!(got, 60);
        assert_eq!(api::free_fmu_state::<M>(c, &mut s), OK);
        assert_eq!(api::free_fmu_state::<M>(c, &mut e), OK);
        api::free_instance::<M>(c);
    }
}
