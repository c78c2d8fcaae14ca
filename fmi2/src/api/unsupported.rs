//! Functions this FMU declares unsupported (capability flags false) or that belong to Model
//! Exchange: fmi2Error with a logged reason. They exist because some importers resolve
//! every symbol when they load the library.

use crate::ffi::*;
use crate::instance::{with_instance, Fail, Inner};
use crate::machine;
use crate::model::Model;

/// Refuse `fname` with `reason` (logged through the instance's logger).
pub unsafe fn refuse<M: Model>(c: fmi2Component, fname: &str, reason: &str) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(c, fname, machine::NOT_FATAL, |_: &mut Inner<M>, _| {
            Err(Fail::Reject(reason.to_string()))
        })
    }
}

/// The reason given for every Model Exchange function.
pub const MODEL_EXCHANGE_ONLY: &str =
    "this is a Co-Simulation FMU; the function belongs to Model Exchange and is not supported";

/// `fmi2CancelStep`.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        refuse::<M>(
            c,
            "fmi2CancelStep",
            "fmi2DoStep is synchronous (never returns fmi2Pending), so there is no step to cancel",
        )
    }
}

/// `fmi2GetDirectionalDerivative` (providesDirectionalDerivative = false).
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            machine::INITIALIZED,
            |_: &mut Inner<M>, _| {
                Err(Fail::Reject(
                "directional derivatives are not provided (providesDirectionalDerivative=false)".into(),
            ))
            },
        )
    }
}

/// `fmi2SetRealInputDerivatives` (canInterpolateInputs = false).
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        refuse::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            "input derivatives are not used (canInterpolateInputs=false)",
        )
    }
}

/// `fmi2GetRealOutputDerivatives` (maxOutputDerivativeOrder = 0).
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        refuse::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            "output derivatives are not provided (maxOutputDerivativeOrder=0)",
        )
    }
}
