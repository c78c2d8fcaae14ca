//! The `fmi2GetStatus` family. This FMU never returns fmi2Pending (no asynchronous steps),
#![allow(non_upper_case_globals)] // the FMI constants, spelled as in the C headers, in patterns
//! so only `fmi2LastSuccessfulTime` and `fmi2Terminated` have answers.

use crate::checks::output_slice;
use crate::ffi::*;
use crate::instance::{with_instance, Fail, Inner};
use crate::machine;
use crate::model::Model;

fn kind_name(kind: fmi2StatusKind) -> String {
    match kind {
        fmi2DoStepStatus => "fmi2DoStepStatus".into(),
        fmi2PendingStatus => "fmi2PendingStatus".into(),
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime".into(),
        fmi2Terminated => "fmi2Terminated".into(),
        k => format!("unknown fmi2StatusKind {k}"),
    }
}

fn no_answer(kind: fmi2StatusKind) -> Fail {
    let what = kind_name(kind);
    if (fmi2DoStepStatus..=fmi2Terminated).contains(&kind) {
        Fail::Discard(format!(
            "{what} is not available here (fmi2DoStep is synchronous and never returns fmi2Pending)"
        ))
    } else {
        Fail::Reject(what)
    }
}

/// Check the output pointer of a status query.
///
/// # Safety
/// `value` is NULL or writable.
unsafe fn out<'a, T>(value: *mut T) -> Result<&'a mut T, Fail> {
    // SAFETY: per contract.
    unsafe { output_slice(value, 1, "value") }
        .map_err(Fail::Reject)
        .map(|s| &mut s[0])
}

/// `fmi2GetStatus`: no status kind of type fmi2Status applies (fmi2Discard).
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetStatus",
            machine::STATUS,
            |_: &mut Inner<M>, _| {
                out(value)?;
                Err(no_answer(kind))
            },
        )
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the instance's time.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetRealStatus",
            machine::STATUS,
            |inner: &mut Inner<M>, _| {
                let v = out(value)?;
                if kind != fmi2LastSuccessfulTime {
                    return Err(no_answer(kind));
                }
                *v = inner.sim.time;
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2GetIntegerStatus`: no Integer status kind exists in FMI 2.0.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetIntegerStatus",
            machine::STATUS,
            |_: &mut Inner<M>, _| {
                out(value)?;
                Err(no_answer(kind))
            },
        )
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` is false (the slave never asks to stop).
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetBooleanStatus",
            machine::STATUS,
            |_: &mut Inner<M>, _| {
                let v = out(value)?;
                if kind != fmi2Terminated {
                    return Err(no_answer(kind));
                }
                *v = fmi2False;
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2GetStringStatus`: `fmi2PendingStatus` has no meaning without asynchronous steps
/// (fmi2Discard; the value is set to an empty string).
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetStringStatus",
            machine::STATUS,
            |_: &mut Inner<M>, _| {
                let v = out(value)?;
                *v = c"".as_ptr();
                Err(no_answer(kind))
            },
        )
    }
}
