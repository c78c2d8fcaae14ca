//! One FMU instance: the model, the layer's own state and the logger, behind a `Mutex` so
//! that an instance may be used from any thread (each instance is independent).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, MutexGuard, PoisonError};

use serde::{Deserialize, Serialize};

use crate::barrier::panic_message;
use crate::ffi::*;
use crate::info::{InfoHandle, ModelInfo};
use crate::logging::LogConfig;
use crate::machine::MachineState;
use crate::model::{InstanceInfo, Model};
use crate::preview::Preview;

/// Marks a live instance (checked on every call, cleared on free).
pub(crate) const INSTANCE_MAGIC: u64 = 0x4649_4e53_5432_4d46;

/// The layer's state of an instance, saved with the model in an FMU state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct SimState {
    pub machine: MachineState,
    /// Current communication point.
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
}

impl SimState {
    pub(crate) fn fresh() -> Self {
        SimState {
            machine: MachineState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
        }
    }
}

pub(crate) struct Inner<M> {
    pub log: LogConfig,
    pub sim: SimState,
    pub model: M,
    pub instance_info: InstanceInfo,
    /// The model as initialized from the current values, for reads in Initialization Mode.
    pub preview: Preview<M>,
    /// The model before the current `fmi2DoStep`, restored if the step fails: made at
    /// `fmi2ExitInitializationMode` and refreshed before every step with `Clone::clone_from`,
    /// which reuses its buffers (no heap allocation per step for a model whose `clone_from`
    /// reuses them; see [`Model`]).
    pub backup: Option<M>,
}

/// What `fmi2Component` points to.
pub(crate) struct Instance<M> {
    pub magic: u64,
    /// The model's table, held until the instance is freed.
    pub info: InfoHandle,
    pub inner: Mutex<Inner<M>>,
}

impl<M> Instance<M> {
    pub(crate) fn lock(&self) -> MutexGuard<'_, Inner<M>> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// How a function body failed.
pub(crate) enum Fail {
    /// Bad arguments or an unsupported call: fmi2Error, nothing changed.
    Reject(String),
    /// The model failed (or would be left inconsistent): fmi2Error, instance to error state.
    Model(String),
    /// A request we cannot answer but that does not harm the instance: fmi2Discard.
    Discard(String),
}

pub(crate) type Body = Result<fmi2Status, Fail>;

/// The instance behind `c`, if `c` is non-NULL and points to a live instance.
///
/// # Safety
/// `c` is NULL or a pointer returned by `fmi2Instantiate` of this FMU.
pub(crate) unsafe fn instance<'a, M>(c: fmi2Component) -> Option<&'a Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: per the contract, a non-NULL `c` came from `Box::into_raw(Box<Instance<M>>)`.
    let inst = unsafe { &*(c as *const Instance<M>) };
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
}

/// The frame of every instance function: find the instance, lock it, check the state, run
/// `body`, log failures, and keep panics on this side (a panic of the layer itself makes the
/// instance fatal; model panics are caught closer to the model and make it `Error`).
///
/// # Safety
/// As [`instance`].
pub(crate) unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    fname: &str,
    allowed: &[MachineState],
    body: impl FnOnce(&mut Inner<M>, &ModelInfo) -> Body,
) -> fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return fmi2Error;
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut guard = inst.lock();
        let inner = &mut *guard;
        if let Err(msg) = inner.sim.machine.require(allowed) {
            inner.log.error(&format!("{fname}: {msg}"));
            return fmi2Error;
        }
        match body(inner, &inst.info) {
            Ok(status) => status,
            Err(Fail::Reject(msg)) => {
                inner.log.error(&format!("{fname}: {msg}"));
                fmi2Error
            }
            Err(Fail::Discard(msg)) => {
                inner.log.log(fmi2Discard, &format!("{fname}: {msg}"));
                fmi2Discard
            }
            Err(Fail::Model(msg)) => {
                inner.sim.machine = MachineState::Error;
                inner.log.error(&format!(
                    "{fname}: {msg}; the instance is now in the error state \
                     (fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance)"
                ));
                fmi2Error
            }
        }
    }));
    match result {
        Ok(status) => status,
        Err(payload) => {
            inst.inner.clear_poison();
            let msg = panic_message(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| {
                let mut inner = inst.lock();
                inner.sim.machine = MachineState::Fatal;
                inner.log.log(
                    fmi2Fatal,
                    &format!("{fname}: internal error (panic): {msg}"),
                );
            }));
            fmi2Fatal
        }
    }
}
