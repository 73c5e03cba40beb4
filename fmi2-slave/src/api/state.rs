//! FMU state (FMI 2.0 §2.1.8): in-memory snapshots (`fmi2GetFMUstate` …) and their
//! serialization. The payload is the layer's part (FMI state, times, variable values)
//! and the model's [`Model::State`], encoded with postcard and wrapped in the versioned,
//! checksummed envelope of [`crate::state_io`].

use std::ptr;

use serde::{Deserialize, Serialize};

use super::{Instance, SNAPSHOT_MAGIC, fail, type_tag, with_instance};
use crate::ffi::*;
use crate::fsm::{Mask, State};
use crate::state_io::{self, StateError};
use crate::values::{SavedValue, Values};
use crate::{Context, InstantiateContext, Model};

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

/// The serialized payload inside the envelope. Field order is the byte layout: changing
/// it (or the layout of [`SavedValue`]) needs a new `LAYER_LAYOUT_VERSION`.
#[derive(Serialize, Deserialize)]
struct Payload<S> {
    /// `State as u8`.
    state: u8,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    dirty: bool,
    /// One value per variable of the table, in value-reference order.
    values: Vec<SavedValue>,
    /// The model's state, present exactly when [`model_is_live`].
    model: Option<S>,
}

fn serialize_snapshot<M: Model>(s: &Snapshot<M>, guid: &str) -> Vec<u8> {
    let info = M::info();
    let payload = Payload {
        state: s.state as u8,
        time: s.time,
        start_time: s.start_time,
        stop_time: s.stop_time,
        dirty: s.dirty,
        values: s.values.saved(info),
        model: model_is_live(s.state, s.dirty).then(|| s.model.save_state()),
    };
    state_io::seal(
        info.model_identifier,
        guid,
        M::STATE_VERSION,
        &state_io::encode(&payload),
    )
}

fn deserialize_snapshot<M: Model>(inst: &Instance<M>, data: &[u8]) -> Result<Snapshot<M>, String> {
    let info = M::info();
    let bytes = state_io::open(data, info.model_identifier, &inst.guid, M::STATE_VERSION)
        .map_err(|e| e.0)?;
    let p: Payload<M::State> = state_io::decode(bytes).map_err(|e| e.0)?;
    let state = State::from_u8(p.state)
        .filter(|s| !matches!(s, State::Fatal | State::StepInProgress))
        .ok_or_else(|| format!("FMU state is corrupted: FMI state code {}", p.state))?;
    if !p.time.is_finite()
        || !p.start_time.is_finite()
        || p.stop_time.is_some_and(|t| !t.is_finite())
    {
        return Err("FMU state is corrupted: non-finite time".into());
    }
    let mut values = Values::from_start(info);
    values
        .restore_saved(info, p.values)
        .map_err(|StateError(e)| e)?;
    if p.model.is_some() != model_is_live(state, p.dirty) {
        return Err("FMU state is corrupted: model flag does not match the FMI state".into());
    }
    let model = match p.model {
        Some(saved) => {
            let mut model = inst.model.clone();
            let ctx = Context {
                logger: &inst.logger,
                start_time: p.start_time,
                stop_time: p.stop_time,
            };
            model
                .restore_state(saved, &values, &ctx)
                .map_err(|e| format!("FMU state does not fit: {e}"))?;
            model
        }
        None => M::new(&InstantiateContext {
            instance_name: &inst.instance_name,
            resources: &inst.resources,
            logger: &inst.logger,
        })?,
    };
    Ok(Snapshot {
        tag: type_tag::<M>(SNAPSHOT_MAGIC),
        state,
        time: p.time,
        start_time: p.start_time,
        stop_time: p.stop_time,
        dirty: p.dirty,
        values,
        model,
    })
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

/// The refusal of a pointer that is not a live FMU state of this model: `{f}: {what} an
/// FMU state of {model}`.
fn not_a_state<M: Model>(inst: &Instance<M>, f: &str, what: &str) -> fmi2Status {
    let model = M::info().model_identifier;
    fail(&inst.logger, format!("{f}: {what} an FMU state of {model}"))
}

/// The snapshot behind `state`, or the logged refusal of a NULL or foreign pointer.
///
/// # Safety
/// As [`resolve_snapshot`].
unsafe fn snapshot_or_refuse<'a, M: Model>(
    inst: &Instance<M>,
    f: &str,
    state: fmi2FMUstate,
) -> Result<&'a mut Snapshot<M>, fmi2Status> {
    // SAFETY: forwarded contract.
    unsafe { resolve_snapshot::<M>(state) }
        .ok_or_else(|| not_a_state(inst, f, "FMUstate is NULL or not"))
}

/// Run `body` under the guard of the FMU-state functions, on the `*FMUstate` slot of
/// those that take one (get, free, deserialize): a NULL slot is refused here.
///
/// # Safety
/// `c` as for every function; `slot` NULL or writable.
unsafe fn with_state_slot<M: Model>(
    c: fmi2Component,
    f: &str,
    slot: *mut fmi2FMUstate,
    body: impl FnOnce(&mut Instance<M>, &mut fmi2FMUstate) -> fmi2Status,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with_instance::<M>(c, f, Mask::FMU_STATE, |inst| match slot.as_mut() {
            None => fail(&inst.logger, format!("{f}: FMUstate is NULL")),
            Some(slot) => body(inst, slot),
        })
    }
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
        with_state_slot::<M>(c, f, fmu_state, |inst, slot| {
            if slot.is_null() {
                *slot = Box::into_raw(Box::new(inst.snapshot())).cast();
            } else if let Some(s) = resolve_snapshot::<M>(*slot) {
                *s = inst.snapshot();
            } else {
                return not_a_state(inst, f, "*FMUstate is neither NULL nor");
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
            match snapshot_or_refuse::<M>(inst, f, fmu_state) {
                Ok(s) => {
                    inst.restore(s);
                    fmi2Status::fmi2OK
                }
                Err(status) => status,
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
        with_state_slot::<M>(c, f, fmu_state, |inst, slot| {
            let p = *slot;
            if p.is_null() {
                return fmi2Status::fmi2OK;
            }
            match resolve_snapshot::<M>(p) {
                Some(s) => {
                    s.tag = 0;
                    // SAFETY: created by Box::into_raw in this module, freed once (tag cleared).
                    drop(Box::from_raw(p.cast::<Snapshot<M>>()));
                    *slot = ptr::null_mut();
                    fmi2Status::fmi2OK
                }
                None => not_a_state(inst, f, "*FMUstate is not"),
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
            let s = match snapshot_or_refuse::<M>(inst, f, fmu_state) {
                Ok(s) => s,
                Err(status) => return status,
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
            let s = match snapshot_or_refuse::<M>(inst, f, fmu_state) {
                Ok(s) => s,
                Err(status) => return status,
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
        with_state_slot::<M>(c, f, fmu_state, |inst, slot| {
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
                    *slot = Box::into_raw(Box::new(s)).cast();
                    fmi2Status::fmi2OK
                }
                Err(e) => fail(&inst.logger, format!("{f}: {e}")),
            }
        })
    }
}
