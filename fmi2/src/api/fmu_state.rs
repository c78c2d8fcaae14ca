//! `fmi2GetFMUstate` .. `fmi2DeSerializeFMUstate`.

use crate::barrier::guard;
use crate::checks::{input_slice, output_slice};
use crate::ffi::*;
use crate::instance::{with_instance, Fail, Inner, SimState};
use crate::machine;
use crate::model::Model;
use crate::snapshot::{decode, encode, Snapshot, STATE_MAGIC};

/// The snapshot behind `state`, if it is a live FMU state of this FMU.
///
/// # Safety
/// `state` is NULL or came from this FMU's `fmi2GetFMUstate`/`fmi2DeSerializeFMUstate`.
unsafe fn snapshot<'a, M>(state: fmi2FMUstate) -> Result<&'a mut Snapshot<M>, Fail> {
    if state.is_null() {
        return Err(Fail::Reject("FMUstate is NULL".into()));
    }
    // SAFETY: per contract, a non-NULL state is a `Box<Snapshot<M>>` made here.
    let snap = unsafe { &mut *(state as *mut Snapshot<M>) };
    if snap.magic != STATE_MAGIC {
        return Err(Fail::Reject(
            "FMUstate is not a live FMU state of this FMU (freed or foreign)".into(),
        ));
    }
    Ok(snap)
}

/// Store `sim`/`model` in `*slot`: reuse the state already there, or allocate one.
///
/// # Safety
/// `slot` is writable; `*slot` is NULL or a live FMU state.
unsafe fn store<M>(slot: *mut fmi2FMUstate, sim: SimState, model: M) -> Result<(), Fail> {
    // SAFETY: per contract.
    let existing = unsafe { *slot };
    if existing.is_null() {
        let boxed = Box::new(Snapshot {
            magic: STATE_MAGIC,
            sim,
            model,
        });
        // SAFETY: writable per contract.
        unsafe { *slot = Box::into_raw(boxed) as fmi2FMUstate };
    } else {
        // SAFETY: per contract.
        let snap = unsafe { snapshot::<M>(existing)? };
        snap.sim = sim;
        snap.model = model;
    }
    Ok(())
}

/// `fmi2GetFMUstate`: a copy of the model and of the layer's state. If `*FMUstate` is a
/// previous state, it is overwritten (the standard's reuse rule) with `Clone::clone_from`, which
/// reuses its buffers (an importer that saves a state before every step does not allocate).
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetFMUstate",
            machine::NOT_FATAL,
            |inner: &mut Inner<M>, _| {
                if state.is_null() {
                    return Err(Fail::Reject("FMUstate pointer is NULL".into()));
                }
                let model = &inner.model;
                let existing = *state;
                if existing.is_null() {
                    let copy = guard("clone", || model.clone()).map_err(Fail::Reject)?;
                    store(state, inner.sim, copy)?;
                } else {
                    // overwrite the previous state in place (its buffers are reused)
                    let snap = snapshot::<M>(existing)?;
                    guard("clone", || snap.model.clone_from(model)).map_err(Fail::Reject)?;
                    snap.sim = inner.sim;
                }
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2SetFMUstate`: the instance becomes exactly the saved one (model and layer state).
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetFMUstate",
            machine::NOT_FATAL,
            |inner: &mut Inner<M>, _| {
                let snap = snapshot::<M>(state)?;
                let model = &snap.model;
                let copy = guard("clone", || model.clone()).map_err(Fail::Reject)?;
                inner.model = copy;
                inner.sim = snap.sim;
                inner.preview.clear();
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2FreeFMUstate` (`*FMUstate == NULL`: nothing to do); sets `*FMUstate` to NULL.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2FreeFMUstate",
            machine::NOT_FATAL,
            |_: &mut Inner<M>, _| {
                if state.is_null() {
                    return Err(Fail::Reject("FMUstate pointer is NULL".into()));
                }
                let p = *state;
                if p.is_null() {
                    return Ok(fmi2OK);
                }
                snapshot::<M>(p)?;
                let mut boxed = Box::from_raw(p as *mut Snapshot<M>);
                std::ptr::write_volatile(&mut boxed.magic, 0);
                drop(boxed);
                *state = std::ptr::null_mut();
                Ok(fmi2OK)
            },
        )
    }
}

/// The serialized bytes of the FMU state `state` of instance `c`.
unsafe fn bytes_of<M: Model>(state: fmi2FMUstate, guid_hash: &[u8; 8]) -> Result<Vec<u8>, Fail> {
    // SAFETY: per contract.
    let snap = unsafe { snapshot::<M>(state)? };
    guard("serialize", || encode(guid_hash, &snap.sim, &snap.model))
        .map_err(Fail::Reject)?
        .map_err(Fail::Reject)
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SerializedFMUstateSize",
            machine::NOT_FATAL,
            |_: &mut Inner<M>, info| {
                let out = output_slice(size, 1, "size").map_err(Fail::Reject)?;
                out[0] = bytes_of::<M>(state, &info.guid_hash)?.len();
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2SerializeFMUstate`: `size` must be at least `fmi2SerializedFMUstateSize`.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SerializeFMUstate",
            machine::NOT_FATAL,
            |_: &mut Inner<M>, info| {
                let data = bytes_of::<M>(state, &info.guid_hash)?;
                if size < data.len() {
                    return Err(Fail::Reject(format!(
                    "buffer of {size} bytes is too small: the state needs {} (fmi2SerializedFMUstateSize)",
                    data.len()
                )));
                }
                let out = output_slice(bytes as *mut u8, data.len(), "serializedState")
                    .map_err(Fail::Reject)?;
                out.copy_from_slice(&data);
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2DeSerializeFMUstate`: checks the frame (magic, version, GUID hash, length, CRC) and
/// decodes into `*FMUstate` (reused if non-NULL). Bad bytes: fmi2Error, nothing changed.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2DeSerializeFMUstate",
            machine::NOT_FATAL,
            |_: &mut Inner<M>, info| {
                if state.is_null() {
                    return Err(Fail::Reject("FMUstate pointer is NULL".into()));
                }
                let data = input_slice(bytes as *const u8, size, "serializedState")
                    .map_err(Fail::Reject)?;
                let decoded = guard("deserialize", || decode::<M>(&info.guid_hash, data));
                let (sim, model) = decoded.map_err(Fail::Reject)?.map_err(Fail::Reject)?;
                store(state, sim, model)?;
                Ok(fmi2OK)
            },
        )
    }
}
