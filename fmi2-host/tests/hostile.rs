//! The host layer against a hostile FMU binary (`hostile/hostile.c`, compiled by the test
//! with the system C compiler): undefined statuses, NULL strings and states, absurd sizes,
//! and a logger called with NULL and undefined arguments must come back as values and
//! errors — never undefined behaviour, a panic or a crash.

use std::sync::Arc;

use fmi2_host::instance::co_simulation::StatusKind;
use fmi2_host::instance::{InstantiateError, InstantiateOptions};
use fmi2_host::library::{Library, LoadError};
use fmi2_host::{CallError, Instance, Logger, StepStatus};

mod support;
use support::hostile_so;

fn library() -> Arc<Library> {
    Arc::new(Library::load(hostile_so()).expect("the hostile library loads"))
}

fn instance(name: &str) -> Result<Instance, InstantiateError> {
    Instance::instantiate(
        library(),
        &InstantiateOptions {
            name,
            guid: "{hostile}",
            resource_uri: None,
            visible: false,
            logging_on: true,
        },
        Logger::new(),
    )
}

#[test]
fn an_undefined_status_is_an_error_value() {
    let mut i = instance("invalid-status").unwrap();
    let mut x = [0.0];
    assert_eq!(
        i.get_real(&[0], &mut x),
        Err(CallError::Invalid("fmi2GetReal", -7))
    );
    // Nothing the instance says can be trusted any more: no further call is made.
    assert!(i.is_fatal());
    assert!(matches!(
        i.do_step(0.0, 0.1, true),
        Err(CallError::Refused("fmi2DoStep", _))
    ));
}

#[test]
fn a_step_status_outside_the_standard_is_reported_with_its_value() {
    let mut i = instance("invalid-status").unwrap();
    assert_eq!(
        i.do_step(0.0, 0.1, true),
        Err(CallError::Invalid("fmi2DoStep", 42))
    );
    let e = CallError::Invalid("fmi2DoStep", 42);
    assert_eq!(
        e.to_string(),
        "fmi2DoStep returned 42, which is not an FMI 2.0 status"
    );
}

#[test]
fn discard_and_pending_are_step_values_and_fatal_stops_all_calls() {
    let mut i = instance("discard").unwrap();
    assert_eq!(i.do_step(0.0, 0.1, true), Ok(StepStatus::Discard));
    assert_eq!(i.get_real_status(StatusKind::LastSuccessfulTime), Ok(0.25));
    let mut i = instance("pending").unwrap();
    assert_eq!(i.do_step(0.0, 0.1, true), Ok(StepStatus::Pending));

    let mut i = instance("fatal").unwrap();
    assert_eq!(
        i.do_step(0.0, 0.1, true),
        Err(CallError::Fatal("fmi2DoStep"))
    );
    // The same file is the same loaded library: its call counter is shared.
    // SAFETY: loading the test's own C library.
    let raw = unsafe { libloading::Library::new(hostile_so()) }.unwrap();
    // SAFETY: `hostile_calls` is `int hostile_calls(void)` in hostile.c.
    let calls: unsafe extern "C" fn() -> i32 = *unsafe { raw.get(b"hostile_calls") }.unwrap();
    // SAFETY: as above.
    let before = unsafe { calls() };
    let mut x = [0.0];
    // After fmi2Fatal the host calls nothing, not even fmi2FreeInstance on drop.
    assert!(matches!(
        i.get_real(&[0], &mut x),
        Err(CallError::Refused(_, _))
    ));
    assert!(matches!(i.terminate(), Err(CallError::Refused(_, _))));
    drop(i);
    // SAFETY: as above.
    assert_eq!(unsafe { calls() }, before);
}

#[test]
fn get_status_keeps_any_integer() {
    let mut i = instance("plain").unwrap();
    let s = i.get_status(StatusKind::DoStepStatus).unwrap();
    assert_eq!(s.0, 1234);
    assert!(!s.is_valid());
    assert_eq!(s.to_string(), "invalid status 1234");
}

#[test]
fn a_null_string_is_an_error_not_a_dereference() {
    let mut i = instance("null-string").unwrap();
    let mut out = vec![String::new(); 2];
    assert_eq!(
        i.get_string(&[0, 0], &mut out),
        Ok(fmi2_host::ffi::fmi2Status::fmi2OK)
    );
    assert_eq!(out, ["text", "text"]);
    assert!(matches!(
        i.get_string(&[0, 1], &mut out),
        Err(CallError::Refused("fmi2GetString", _))
    ));
}

#[test]
fn a_null_state_and_an_absurd_state_size_are_refused() {
    let mut i = instance("null-state").unwrap();
    assert!(matches!(
        i.get_fmu_state(),
        Err(CallError::Refused("fmi2GetFMUstate", _))
    ));
    let mut i = instance("plain").unwrap();
    let s = i.get_fmu_state().unwrap();
    // 1 TiB is not allocated.
    assert!(matches!(
        i.serialize_fmu_state(&s),
        Err(CallError::Refused("fmi2SerializeFMUstate", _))
    ));
    i.free_fmu_state(s).unwrap();
}

#[test]
fn lengths_are_checked_before_the_call() {
    let mut i = instance("plain").unwrap();
    let mut x = [0.0; 1];
    assert!(matches!(
        i.get_real(&[0, 1], &mut x),
        Err(CallError::Refused("fmi2GetReal", _))
    ));
    assert!(matches!(
        i.set_string(&[0], &["a\0b"]),
        Err(CallError::Refused("fmi2SetString", _))
    ));
    // A well-formed call goes through: x = 2 + vr.
    i.set_real(&[0], &[2.0]).unwrap();
    let mut y = [0.0; 2];
    i.get_real(&[0, 3], &mut y).unwrap();
    assert_eq!(y, [2.0, 5.0]);
    // Booleans are passed on as the FMU's integers (7 is "true").
    let mut b = [0; 1];
    i.get_boolean(&[0], &mut b).unwrap();
    assert_eq!(b, [7]);
}

#[test]
fn the_logger_survives_null_and_undefined_arguments() {
    let i = instance("log-abuse").unwrap();
    let recs = i.logger().records();
    assert_eq!(recs.len(), 5, "{}", i.logger().dump());
    assert_eq!(recs[0].instance, "<NULL>");
    assert_eq!(recs[0].category, "<NULL>");
    assert_eq!(recs[0].message, "null instance and category");
    assert_eq!(recs[1].status.0, 99);
    assert_eq!(recs[1].message, "undefined status 99");
    assert_eq!(recs[2].status.0, -1);
    assert_eq!(recs[2].message, "<NULL message>");
    // A 100 000-character message arrives whole (longer than the C logger's stack buffer).
    assert_eq!(recs[3].message.len(), 100_000);
    assert!(recs[3].message.bytes().all(|b| b == b'x'));
    assert_eq!(recs[4].message, "formatted and 42 and 2.500");
    // The newest message with a status other than fmi2OK explains a failure.
    assert_eq!(i.logger().last_problem().unwrap().status.0, 1);
}

#[test]
fn a_null_instance_carries_the_fmus_message() {
    match instance("refuse") {
        Err(InstantiateError::Null { message }) => {
            assert_eq!(
                message.as_deref(),
                Some("refusing to instantiate: on purpose")
            );
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("the FMU returned NULL"),
    }
}

#[test]
fn a_missing_library_and_a_missing_function_are_named() {
    match Library::load(std::path::Path::new("/nonexistent/libnothing.so")) {
        Err(LoadError::Load { message, .. }) => {
            assert!(message.contains("libnothing.so"), "{message}")
        }
        _ => panic!("loading a missing file must fail"),
    }
    // The hostile library lacks most optional functions (FMU state serialization of a
    // whole state, derivatives): they are None, not a load failure.
    let lib = library();
    assert!(lib.functions().fmi2GetDirectionalDerivative.is_none());
    assert!(lib.functions().fmi2DeSerializeFMUstate.is_none());
    // The strict table of the raw layer names the first missing one.
    match fmi2_host::raw::Fmi2Library::load(hostile_so()) {
        Err(LoadError::Missing { function, .. }) => assert!(function.starts_with("fmi2")),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("the hostile library does not export every function"),
    }
}
