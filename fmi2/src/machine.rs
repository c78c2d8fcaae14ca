//! The co-simulation state machine of FMI 2.0 (standard sec. 4.2.4), reduced to the states a
//! synchronous slave can be in (this FMU never returns fmi2Pending, so there is no
//! stepInProgress, and a failed step is the error state).

use serde::{Deserialize, Serialize};

/// Where an instance is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MachineState {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Initialized; `fmi2DoStep` may be called.
    StepComplete,
    /// After `fmi2Terminate`.
    Terminated,
    /// A model failure (failed step, NaN output, model panic): only get, reset, FMU state,
    /// logging and free are allowed.
    Error,
    /// An internal failure of this layer: only `fmi2FreeInstance` is allowed.
    Fatal,
}

use MachineState::*;

/// `fmi2SetReal/Integer/Boolean/String` (the variable rules are checked per variable).
pub(crate) const SET: &[MachineState] = &[Instantiated, InitializationMode, StepComplete];
/// `fmi2GetReal/...` (not before initialization mode, as in the standard's table).
pub(crate) const GET: &[MachineState] = &[InitializationMode, StepComplete, Terminated, Error];
/// Everything but fatal: `fmi2SetDebugLogging`, `fmi2Reset`, FMU-state functions.
pub(crate) const NOT_FATAL: &[MachineState] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
];
/// The status queries (`fmi2GetStatus` family).
pub(crate) const STATUS: &[MachineState] = &[StepComplete, Terminated, Error];
/// Functions that need an initialized slave (derivatives).
pub(crate) const INITIALIZED: &[MachineState] = &[InitializationMode, StepComplete];

impl MachineState {
    /// `Ok` if `self` is one of `allowed`, else a message naming the states.
    pub(crate) fn require(self, allowed: &[MachineState]) -> Result<(), String> {
        if allowed.contains(&self) {
            return Ok(());
        }
        let names: Vec<String> = allowed.iter().map(|s| format!("{s:?}")).collect();
        Err(format!(
            "illegal call sequence: not allowed in state {self:?} (allowed in: {})",
            names.join(", ")
        ))
    }
}
