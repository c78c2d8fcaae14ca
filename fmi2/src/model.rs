//! The small trait a model crate implements. Plain Rust: no FFI types, no `extern "C"`.
//!
//! The FMI layer (this crate) does everything the standard asks of the boundary before a
//! model method is called: state-machine checks, NULL/size checks, unknown value references,
//! causality/variability rules (e.g. a fixed parameter after initialization), non-finite and
//! out-of-[min,max] Real values, step-size and communication-point checks, panics. So a model
//! only maps value references to fields and does physics.

use model_description::ModelDescription;
use serde::{de::DeserializeOwned, Serialize};

/// Severity of a message a model wants logged through the importer's logger.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    Info,
    Warning,
    Error,
}

/// Where a model sends messages. The FMI layer maps them onto the importer's logger
/// callback, the declared log categories and `loggingOn`.
pub trait Logger {
    fn log(&mut self, level: LogLevel, msg: &str);
}

/// Information about the instance that a model may use when it is created.
#[derive(Debug, Clone)]
pub struct InstanceInfo {
    pub instance_name: String,
    /// `fmu-resources` location URI given by the importer (may be empty).
    pub resource_location: String,
}

/// An error a model method reports; the FMI layer logs it and returns `fmi2Error`.
pub type ModelResult = Result<(), String>;

/// A co-simulation model. `Clone` serves `fmi2GetFMUstate`/`fmi2SetFMUstate`;
/// `Serialize`/`DeserializeOwned` serve `fmi2SerializeFMUstate` (the FMI layer frames the
/// bytes with a magic number, the GUID, a length and a checksum, so corrupted or foreign
/// bytes are rejected before serde sees them). Caches that cannot be serialized (a solver
/// object, say) are `#[serde(skip)]` and rebuilt lazily.
///
/// `Clone::clone_from` also makes the backup that `fmi2DoStep` restores when a step fails: the
/// layer keeps one backup per instance (made at `fmi2ExitInitializationMode`) and refreshes it
/// with `backup.clone_from(&model)` before every step, and `fmi2GetFMUstate` overwrites a
/// previous state the same way. A model whose step must not allocate implements `Clone` by hand
/// with a `clone_from` that copies into the backup's existing buffers (`Vec::clone_from`,
/// nalgebra's `copy_from`); the derived `clone_from` is `*self = source.clone()`, which allocates.
pub trait Model: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// The variable table (called once per process and cached by the layer).
    fn model_description() -> ModelDescription;

    /// A new instance with every variable at its declared start value.
    fn new(info: &InstanceInfo) -> Self;

    /// Read a Real variable; `None` if `vr` is not a Real of this model.
    fn get_real(&self, vr: u32) -> Option<f64>;
    /// Write a Real variable (the layer already checked causality, finiteness and min/max).
    fn set_real(&mut self, vr: u32, value: f64) -> ModelResult;

    fn get_integer(&self, _vr: u32) -> Option<i32> {
        None
    }
    fn set_integer(&mut self, vr: u32, _value: i32) -> ModelResult {
        Err(format!("value reference {vr} is not an Integer"))
    }
    fn get_boolean(&self, _vr: u32) -> Option<bool> {
        None
    }
    fn set_boolean(&mut self, vr: u32, _value: bool) -> ModelResult {
        Err(format!("value reference {vr} is not a Boolean"))
    }

    /// `fmi2ExitInitializationMode`: parameters are final; compute derived quantities and
    /// the outputs at `start_time`.
    fn exit_initialization(&mut self, start_time: f64, log: &mut dyn Logger) -> ModelResult;

    /// The largest communication step this model accepts, in s. The layer refuses a larger
    /// `h` with fmi2Error before the model is called, so a step that would take hours of
    /// internal sub-steps (say h = 1e300) is an error, not a hang. Default: no limit.
    fn max_step_size(&self) -> f64 {
        f64::INFINITY
    }

    /// Advance from `t` to `t + h` (h > 0, finite; `t` equals the last communication point).
    /// Outputs must be finite afterwards; the layer checks and fails the step otherwise.
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Logger) -> ModelResult;
}
