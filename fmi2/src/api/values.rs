//! `fmi2Get*` / `fmi2Set*`. Every element of an array is checked against the variable table
//! before any is applied; a failing model setter rolls the earlier elements back.

use std::ffi::c_char;

use model_description::Variable;

use crate::barrier::guard;
use crate::checks::{check_integer, check_real, input_slice, output_slice, settable};
use crate::ffi::*;
use crate::info::Kind;
use crate::instance::{with_instance, Fail, Inner};
use crate::machine::{self, MachineState};
use crate::model::{Model, ModelResult};
use crate::preview::Preview;

/// Shared body of the three typed getters.
#[allow(clippy::too_many_arguments)]
unsafe fn get_values<M: Model, C, V: Copy>(
    c: fmi2Component,
    fname: &str,
    kind: Kind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut C,
    read: fn(&M, u32) -> Option<V>,
    to_c: fn(V) -> Result<C, String>,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(c, fname, machine::GET, |inner: &mut Inner<M>, info| {
            let vrs = input_slice(vr, nvr, "vr").map_err(Fail::Reject)?;
            let out = output_slice(value, nvr, "value").map_err(Fail::Reject)?;
            let mut vals = Vec::with_capacity(nvr);
            let Inner {
                model,
                preview,
                sim,
                ..
            } = inner;
            let init = sim.machine == MachineState::InitializationMode;
            for &r in vrs {
                let var = info.typed(r, kind).map_err(Fail::Reject)?;
                // In Initialization Mode the outputs come from an initialized copy (preview.rs).
                let from_preview = init && Preview::<M>::applies_to(var);
                let source: &M = if from_preview {
                    preview.get(model, sim.start_time).map_err(|e| {
                        Fail::Reject(format!(
                            "'{}' (vr {r}) cannot be computed in Initialization Mode: the current \
                             parameters, start values and inputs do not initialize: {e}",
                            var.name
                        ))
                    })?
                } else {
                    model
                };
                let v = guard("get", || read(source, r))
                    .map_err(Fail::Model)?
                    .ok_or_else(|| {
                        Fail::Model(format!(
                            "the model has no value for '{}' (vr {r}) declared in its table",
                            var.name
                        ))
                    })?;
                let cv = to_c(v).map_err(|e| {
                    if from_preview {
                        // the copy's value: the instance itself is untouched
                        Fail::Reject(format!(
                            "'{}' (vr {r}) {e} in Initialization Mode with the current values",
                            var.name
                        ))
                    } else {
                        Fail::Model(format!("'{}' (vr {r}) {e} (model failure)", var.name))
                    }
                })?;
                vals.push(cv);
            }
            for (o, v) in out.iter_mut().zip(vals) {
                *o = v;
            }
            Ok(fmi2OK)
        })
    }
}

/// Shared body of the three typed setters.
#[allow(clippy::too_many_arguments)]
unsafe fn set_values<M: Model, C: Copy, V: Copy>(
    c: fmi2Component,
    fname: &str,
    kind: Kind,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const C,
    from_c: fn(&Variable, C) -> Result<V, String>,
    read: fn(&M, u32) -> Option<V>,
    write: fn(&mut M, u32, V) -> ModelResult,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(c, fname, machine::SET, |inner: &mut Inner<M>, info| {
            let vrs = input_slice(vr, nvr, "vr").map_err(Fail::Reject)?;
            let vals = input_slice(value, nvr, "value").map_err(Fail::Reject)?;
            let state = inner.sim.machine;
            // Whatever happens below, an Initialization-Mode copy may now be stale.
            inner.preview.clear();
            // 1. check every element against the table
            let mut checked = Vec::with_capacity(nvr);
            for (&r, &cv) in vrs.iter().zip(vals) {
                let var = settable(info, r, kind, state).map_err(Fail::Reject)?;
                checked.push((r, from_c(var, cv).map_err(Fail::Reject)?));
            }
            // 2. remember the old values (for a rollback)
            let model = &mut inner.model;
            let mut old = Vec::with_capacity(nvr);
            for &(r, _) in &checked {
                let prev = guard("get", || read(model, r)).map_err(Fail::Model)?;
                let prev = prev.ok_or_else(|| {
                    Fail::Model(format!(
                        "the model has no value for vr {r} declared in its table"
                    ))
                })?;
                old.push((r, prev));
            }
            // 3. apply; on a model refusal restore what was applied
            for (i, &(r, v)) in checked.iter().enumerate() {
                let outcome = guard("set", || write(model, r, v));
                let (msg, panicked) = match outcome {
                    Ok(Ok(())) => continue,
                    Ok(Err(msg)) => (msg, false),
                    Err(msg) => (msg, true),
                };
                let restored = old[..i]
                    .iter()
                    .rev()
                    .all(|&(r0, v0)| matches!(guard("set", || write(model, r0, v0)), Ok(Ok(()))));
                return Err(if panicked || !restored {
                    Fail::Model(msg)
                } else {
                    Fail::Reject(format!("the model refused vr {r}: {msg}"))
                });
            }
            Ok(fmi2OK)
        })
    }
}

fn real_to_c(v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("= {v} is not finite"))
    }
}

/// `fmi2GetReal`; a non-finite value is a model failure, never returned.
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        get_values::<M, _, _>(
            c,
            "fmi2GetReal",
            Kind::Real,
            vr,
            nvr,
            value,
            M::get_real,
            real_to_c,
        )
    }
}

/// `fmi2GetInteger`.
pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        get_values::<M, _, _>(
            c,
            "fmi2GetInteger",
            Kind::Integer,
            vr,
            nvr,
            value,
            M::get_integer,
            Ok,
        )
    }
}

/// `fmi2GetBoolean` (writes fmi2True / fmi2False).
pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let to_c = |b: bool| Ok(if b { fmi2True } else { fmi2False });
    // SAFETY: per contract.
    unsafe {
        get_values::<M, _, _>(
            c,
            "fmi2GetBoolean",
            Kind::Boolean,
            vr,
            nvr,
            value,
            M::get_boolean,
            to_c,
        )
    }
}

/// `fmi2SetReal`: finite and inside [min, max], else fmi2Error and nothing changed.
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let from_c = |var: &Variable, v: f64| check_real(var, v).map(|()| v);
    // SAFETY: per contract.
    unsafe {
        set_values::<M, _, _>(
            c,
            "fmi2SetReal",
            Kind::Real,
            vr,
            nvr,
            value,
            from_c,
            M::get_real,
            M::set_real,
        )
    }
}

/// `fmi2SetInteger`: inside [min, max], else fmi2Error and nothing changed.
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let from_c = |var: &Variable, v: i32| check_integer(var, v).map(|()| v);
    // SAFETY: per contract.
    unsafe {
        set_values::<M, _, _>(
            c,
            "fmi2SetInteger",
            Kind::Integer,
            vr,
            nvr,
            value,
            from_c,
            M::get_integer,
            M::set_integer,
        )
    }
}

/// `fmi2SetBoolean`: any non-zero value is true.
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let from_c = |_: &Variable, v: fmi2Boolean| Ok(v != 0);
    // SAFETY: per contract.
    unsafe {
        set_values::<M, _, _>(
            c,
            "fmi2SetBoolean",
            Kind::Boolean,
            vr,
            nvr,
            value,
            from_c,
            M::get_boolean,
            M::set_boolean,
        )
    }
}

/// `fmi2GetString`: the models of this crate have no String variables, so any value
/// reference is an error (nvr = 0 is fine).
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetString",
            machine::GET,
            |_: &mut Inner<M>, info| {
                let vrs = input_slice(vr, nvr, "vr").map_err(Fail::Reject)?;
                output_slice(value, nvr, "value").map_err(Fail::Reject)?;
                for &r in vrs {
                    info.typed(r, Kind::String).map_err(Fail::Reject)?;
                }
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2SetString`: as [`get_string`].
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetString",
            machine::SET,
            |_: &mut Inner<M>, info| {
                let vrs = input_slice(vr, nvr, "vr").map_err(Fail::Reject)?;
                input_slice::<*const c_char>(value, nvr, "value").map_err(Fail::Reject)?;
                for &r in vrs {
                    info.typed(r, Kind::String).map_err(Fail::Reject)?;
                }
                Ok(fmi2OK)
            },
        )
    }
}
