//! The `#[no_mangle]` C functions of FMI 2.0 (common, co-simulation, and Model Exchange as
//! refusals), defined once for the whole process; each dispatches to the registered model
//! (see [`crate::exports`]). Without exactly one registered model they return fmi2Error
//! (NULL for `fmi2Instantiate`, with a message through the logger).
//!
//! Safety (all functions): the caller follows the FMI 2.0 standard for pointer arguments;
//! NULL pointers are checked and refused, never dereferenced.
#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::ffi::c_char;

use crate::exports::{registered, Registered};
use crate::ffi::*;

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    crate::api::types_platform()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetVersion() -> *const c_char {
    crate::api::version()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    match registered() {
        Registered::One(e) => unsafe {
            (e.instantiate)(
                e.info,
                instanceName,
                fmuType,
                fmuGUID,
                fmuResourceLocation,
                functions,
                visible,
                loggingOn,
            )
        },
        other => unsafe { crate::api::instantiate_unregistered(other, instanceName, functions) },
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if let Registered::One(e) = registered() {
        unsafe { (e.free_instance)(c) }
    }
}

/// `$name(c, args..)`: call `$field` of the registered model with `(c, args..)`.
macro_rules! dispatch {
    ($name:ident => $field:ident($($arg:ident: $ty:ty),*)) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, $($arg: $ty),*) -> fmi2Status {
            match registered() {
                Registered::One(e) => unsafe { (e.$field)(c, $($arg),*) },
                _ => fmi2Error,
            }
        }
    };
}

/// `$name(c, ..)`: refused by `$field` of the registered model, which takes only `c`.
macro_rules! refused {
    ($name:ident => $field:ident($($ty:ty),*)) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, $(_: $ty),*) -> fmi2Status {
            match registered() {
                Registered::One(e) => unsafe { (e.$field)(c) },
                _ => fmi2Error,
            }
        }
    };
}

/// A Model Exchange function: refused with [`crate::api::MODEL_EXCHANGE_ONLY`].
macro_rules! model_exchange {
    ($name:ident($($ty:ty),*)) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, $(_: $ty),*) -> fmi2Status {
            match registered() {
                Registered::One(e) => unsafe {
                    (e.refuse)(c, stringify!($name), crate::api::MODEL_EXCHANGE_ONLY)
                },
                _ => fmi2Error,
            }
        }
    };
}

// common and co-simulation functions
dispatch!(fmi2SetDebugLogging => set_debug_logging(loggingOn: fmi2Boolean, nCategories: usize, categories: *const fmi2String));
dispatch!(fmi2SetupExperiment => setup_experiment(toleranceDefined: fmi2Boolean, tolerance: fmi2Real, startTime: fmi2Real, stopTimeDefined: fmi2Boolean, stopTime: fmi2Real));
dispatch!(fmi2EnterInitializationMode => enter_initialization_mode());
dispatch!(fmi2ExitInitializationMode => exit_initialization_mode());
dispatch!(fmi2Terminate => terminate());
dispatch!(fmi2Reset => reset());
dispatch!(fmi2GetReal => get_real(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real));
dispatch!(fmi2SetReal => set_real(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real));
dispatch!(fmi2GetInteger => get_integer(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer));
dispatch!(fmi2SetInteger => set_integer(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer));
dispatch!(fmi2GetBoolean => get_boolean(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean));
dispatch!(fmi2SetBoolean => set_boolean(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean));
dispatch!(fmi2GetString => get_string(vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String));
dispatch!(fmi2SetString => set_string(vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String));
dispatch!(fmi2GetFMUstate => get_fmu_state(FMUstate: *mut fmi2FMUstate));
dispatch!(fmi2SetFMUstate => set_fmu_state(FMUstate: fmi2FMUstate));
dispatch!(fmi2FreeFMUstate => free_fmu_state(FMUstate: *mut fmi2FMUstate));
dispatch!(fmi2SerializedFMUstateSize => serialized_fmu_state_size(FMUstate: fmi2FMUstate, size: *mut usize));
dispatch!(fmi2SerializeFMUstate => serialize_fmu_state(FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize));
dispatch!(fmi2DeSerializeFMUstate => deserialize_fmu_state(serializedState: *const fmi2Byte, size: usize, FMUstate: *mut fmi2FMUstate));
dispatch!(fmi2DoStep => do_step(currentCommunicationPoint: fmi2Real, communicationStepSize: fmi2Real, noSetFMUStatePriorToCurrentPoint: fmi2Boolean));
dispatch!(fmi2CancelStep => cancel_step());
dispatch!(fmi2GetStatus => get_status(s: fmi2StatusKind, value: *mut fmi2Status));
dispatch!(fmi2GetRealStatus => get_real_status(s: fmi2StatusKind, value: *mut fmi2Real));
dispatch!(fmi2GetIntegerStatus => get_integer_status(s: fmi2StatusKind, value: *mut fmi2Integer));
dispatch!(fmi2GetBooleanStatus => get_boolean_status(s: fmi2StatusKind, value: *mut fmi2Boolean));
dispatch!(fmi2GetStringStatus => get_string_status(s: fmi2StatusKind, value: *mut fmi2String));

// declared unsupported by the capability flags
refused!(fmi2GetDirectionalDerivative => get_directional_derivative(*const fmi2ValueReference, usize, *const fmi2ValueReference, usize, *const fmi2Real, *mut fmi2Real));
refused!(fmi2SetRealInputDerivatives => set_real_input_derivatives(*const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real));
refused!(fmi2GetRealOutputDerivatives => get_real_output_derivatives(*const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real));

// Model Exchange only
model_exchange!(fmi2EnterEventMode());
model_exchange!(fmi2NewDiscreteStates(*mut fmi2EventInfo));
model_exchange!(fmi2EnterContinuousTimeMode());
model_exchange!(fmi2CompletedIntegratorStep(fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean));
model_exchange!(fmi2SetTime(fmi2Real));
model_exchange!(fmi2SetContinuousStates(*const fmi2Real, usize));
model_exchange!(fmi2GetDerivatives(*mut fmi2Real, usize));
model_exchange!(fmi2GetEventIndicators(*mut fmi2Real, usize));
model_exchange!(fmi2GetContinuousStates(*mut fmi2Real, usize));
model_exchange!(fmi2GetNominalsOfContinuousStates(*mut fmi2Real, usize));
