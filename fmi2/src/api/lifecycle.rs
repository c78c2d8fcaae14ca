//! Instantiation, logging setup, mode changes, reset and free.

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use crate::barrier::{guard, panic_message};
use crate::ffi::*;
use crate::info::SharedInfo;
use crate::instance::{with_instance, Fail, Inner, Instance, SimState, INSTANCE_MAGIC};
use crate::logging::{LogConfig, ModelLog};
use crate::machine::{self, MachineState};
use crate::model::{InstanceInfo, Model};
use crate::preview::Preview;

use super::{check_outputs, refresh_backup};

/// `fmi2GetTypesPlatform`: "default".
pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: "2.0".
pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

/// An owned copy of a C string (lossy UTF-8); `None` for NULL.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub(crate) unsafe fn c_string(p: *const c_char) -> Option<String> {
    // SAFETY: non-NULL `p` is NUL-terminated per contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

/// `fmi2Instantiate`. `info` holds the model's table (the macro's [`SharedInfo`]); the instance
/// keeps a handle to it until `fmi2FreeInstance`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
    info: &'static SharedInfo,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-NULL and, per the standard, a valid fmi2CallbackFunctions; copied.
    let functions = unsafe { *functions };
    // SAFETY: strings from the importer are NULL or NUL-terminated.
    let name = unsafe { c_string(instance_name) };
    let log = LogConfig::new(&functions, name.as_deref().unwrap_or(""), logging_on != 0);
    let result = catch_unwind(AssertUnwindSafe(|| {
        let fail = |msg: String| {
            log.error(&format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        let Some(name) = name.clone() else {
            return fail("instanceName is NULL".into());
        };
        let info = info.acquire();
        if let Some(e) = &info.table_error {
            return fail(e.clone());
        }
        if fmu_type != fmi2CoSimulation {
            return fail(format!(
                "fmuType {fmu_type} is not fmi2CoSimulation ({fmi2CoSimulation}): '{}' is a \
                 Co-Simulation FMU only",
                info.md.model_identifier
            ));
        }
        // SAFETY: as above.
        let Some(guid) = (unsafe { c_string(fmu_guid) }) else {
            return fail("fmuGUID is NULL".into());
        };
        if guid != info.guid {
            return fail(format!(
                "fmuGUID '{guid}' does not match the GUID of this FMU '{}' (a modelDescription.xml \
                 of another build?)",
                info.guid
            ));
        }
        // SAFETY: as above. A NULL fmuResourceLocation is accepted (these models need no
        // resources): FMI 2.0 is silent on NULL there, FMI 3.0 requires NULL for an FMU without a
        // resources/ folder, and the FMI project's fmusim 0.8 passes NULL then.
        let resource_location = match unsafe { c_string(resource_location) } {
            Some(r) => r,
            None => {
                log.info(
                    "fmi2Instantiate: fmuResourceLocation is NULL (accepted: no resources needed)",
                );
                String::new()
            }
        };
        let instance_info = InstanceInfo {
            instance_name: name,
            resource_location,
        };
        let model = match guard("new", || M::new(&instance_info)) {
            Ok(m) => m,
            Err(msg) => return fail(msg),
        };
        log.info(&format!(
            "fmi2Instantiate: instance '{}' of {} created",
            instance_info.instance_name, info.md.model_identifier
        ));
        let inst = Box::new(Instance {
            magic: INSTANCE_MAGIC,
            info,
            inner: Mutex::new(Inner {
                log: LogConfig::new(&functions, &instance_info.instance_name, logging_on != 0),
                sim: SimState::fresh(),
                model,
                instance_info,
                preview: Preview::empty(),
                backup: None,
            }),
        });
        Box::into_raw(inst) as fmi2Component
    }));
    result.unwrap_or_else(|p| {
        log.log(
            fmi2Fatal,
            &format!(
                "fmi2Instantiate: internal error (panic): {}",
                panic_message(p.as_ref())
            ),
        );
        std::ptr::null_mut()
    })
}

/// `fmi2FreeInstance` (NULL: no-op).
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: per contract.
    if unsafe { crate::instance::instance::<M>(c) }.is_none() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a live instance made by `Box::into_raw` in `instantiate`; freed once.
        let mut boxed = unsafe { Box::from_raw(c as *mut Instance<M>) };
        // SAFETY: plain field write; volatile so that a later use of the dangling pointer
        // is more likely to see a cleared magic.
        unsafe { std::ptr::write_volatile(&mut boxed.magic, 0) };
        boxed.lock().log.info("fmi2FreeInstance: instance freed");
        drop(boxed);
    }));
}

/// `fmi2SetDebugLogging`. `nCategories = 0`: all categories; unknown names: fmi2Error and
/// nothing changed.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetDebugLogging",
            machine::NOT_FATAL,
            |inner, info| {
                let cats = crate::checks::input_slice(categories, n_categories, "categories")
                    .map_err(Fail::Reject)?;
                let mut names = Vec::with_capacity(cats.len());
                for &p in cats {
                    let Some(name) = c_string(p) else {
                        return Err(Fail::Reject("a category name is NULL".into()));
                    };
                    if !info.md.log_categories.iter().any(|k| k.name == name) {
                        let known: Vec<&str> =
                            info.md.log_categories.iter().map(|k| k.name).collect();
                        return Err(Fail::Reject(format!(
                            "unknown log category '{name}' (declared: {})",
                            known.join(", ")
                        )));
                    }
                    names.push(name);
                }
                inner.log.logging_on = logging_on != 0;
                inner.log.enabled = (!names.is_empty()).then_some(names);
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let allowed = &[MachineState::Instantiated];
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetupExperiment",
            allowed,
            |inner: &mut Inner<M>, _| {
                if !start_time.is_finite() {
                    return Err(Fail::Reject(format!(
                        "startTime {start_time} is not finite"
                    )));
                }
                let tolerance = if tolerance_defined != 0 {
                    if !(tolerance.is_finite() && tolerance > 0.0) {
                        return Err(Fail::Reject(format!(
                            "tolerance {tolerance} must be finite and > 0"
                        )));
                    }
                    Some(tolerance)
                } else {
                    None
                };
                let stop_time = if stop_time_defined != 0 {
                    if !(stop_time.is_finite() && stop_time >= start_time) {
                        return Err(Fail::Reject(format!(
                            "stopTime {stop_time} must be finite and >= startTime {start_time}"
                        )));
                    }
                    Some(stop_time)
                } else {
                    None
                };
                inner.sim.start_time = start_time;
                inner.sim.time = start_time;
                inner.sim.stop_time = stop_time;
                inner.sim.tolerance = tolerance;
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let allowed = &[MachineState::Instantiated];
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2EnterInitializationMode",
            allowed,
            |inner: &mut Inner<M>, _| {
                inner.sim.machine = MachineState::InitializationMode;
                inner.preview.clear();
                inner
                    .log
                    .info("fmi2EnterInitializationMode: initialization mode");
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2ExitInitializationMode`: the model computes its derived quantities and outputs at
/// the start time; they must be finite.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let allowed = &[MachineState::InitializationMode];
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2ExitInitializationMode",
            allowed,
            |inner: &mut Inner<M>, info| {
                inner.preview.clear();
                let Inner {
                    log,
                    sim,
                    model,
                    backup,
                    ..
                } = inner;
                let t0 = sim.start_time;
                guard("exit_initialization", || {
                    model.exit_initialization(t0, &mut ModelLog(log))
                })
                .map_err(Fail::Model)?
                .map_err(Fail::Model)?;
                check_outputs(model, info)?;
                // the step backup, allocated here once rather than in the first fmi2DoStep (if
                // the model's clone fails, there is none yet and the first step fails on it)
                let _ = guard("clone", || refresh_backup(model, backup));
                sim.machine = MachineState::StepComplete;
                sim.time = t0;
                log.info(&format!(
                    "fmi2ExitInitializationMode: initialized at t = {t0} s"
                ));
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    let allowed = &[MachineState::StepComplete];
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(c, "fmi2Terminate", allowed, |inner: &mut Inner<M>, _| {
            inner.sim.machine = MachineState::Terminated;
            inner.log.info(&format!(
                "fmi2Terminate: terminated at t = {} s",
                inner.sim.time
            ));
            Ok(fmi2OK)
        })
    }
}

/// `fmi2Reset`: back to the instantiated state with a fresh model; the instance name,
/// callbacks and logging settings are kept.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(
            c,
            "fmi2Reset",
            machine::NOT_FATAL,
            |inner: &mut Inner<M>, _| {
                let model = guard("new", || M::new(&inner.instance_info)).map_err(Fail::Model)?;
                inner.model = model;
                inner.sim = SimState::fresh();
                inner.preview.clear();
                inner
                    .log
                    .info("fmi2Reset: instance reset to the instantiated state");
                Ok(fmi2OK)
            },
        )
    }
}

/// `fmi2Instantiate` when this binary does not hold exactly one model: NULL, with a message.
pub unsafe fn instantiate_unregistered(
    which: crate::exports::Registered,
    instance_name: fmi2String,
    functions: *const fmi2CallbackFunctions,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: as in `instantiate`.
    let functions = unsafe { *functions };
    // SAFETY: as in `instantiate`.
    let name = unsafe { c_string(instance_name) }.unwrap_or_default();
    let why = match which {
        crate::exports::Registered::Several => {
            "this binary links several models (fmi2::export_fmu! ran more than once), so its C \
             functions serve none; load the model's own FMU library instead"
        }
        _ => "no model is registered in this binary (fmi2::export_fmu! missing)",
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        LogConfig::new(&functions, &name, true).error(&format!("fmi2Instantiate: {why}"))
    }));
    std::ptr::null_mut()
}
