//! `fmi2DoStep`.

use crate::barrier::guard;
use crate::ffi::*;
use crate::instance::{with_instance, Fail, Inner};
use crate::logging::ModelLog;
use crate::machine::MachineState;
use crate::model::Model;

use super::{check_outputs, refresh_backup};

/// Relative tolerance between `currentCommunicationPoint` and the instance's time
/// (relative to max(1 s, |t|); importers accumulate t + h in floating point).
pub const TIME_REL_TOL: f64 = 1e-9;

/// `fmi2DoStep`: `h` finite and > 0, `currentCommunicationPoint` finite and equal to the
/// instance's time. The model steps; if it fails, panics or leaves a non-finite output, the
/// model is restored to its state before the step (so the previous outputs are kept) and the
/// instance goes to the error state. The state before the step is kept in the instance's backup,
/// refreshed with `Clone::clone_from` (see [`Model`]): no allocation per step for models whose
/// `clone_from` reuses the backup's buffers.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    let (t, h) = (current_communication_point, communication_step_size);
    let allowed = &[MachineState::StepComplete];
    // SAFETY: per contract.
    unsafe {
        with_instance::<M>(c, "fmi2DoStep", allowed, |inner: &mut Inner<M>, info| {
            if !(h.is_finite() && h > 0.0) {
                return Err(Fail::Reject(format!(
                    "communicationStepSize {h} must be finite and > 0"
                )));
            }
            let h_max = inner.model.max_step_size();
            if h > h_max {
                return Err(Fail::Reject(format!(
                    "communicationStepSize {h} s exceeds this model's largest step {h_max} s"
                )));
            }
            let now = inner.sim.time;
            if !t.is_finite() {
                return Err(Fail::Reject(format!(
                    "currentCommunicationPoint {t} is not finite"
                )));
            }
            if (t - now).abs() > TIME_REL_TOL * now.abs().max(1.0) {
                return Err(Fail::Reject(format!(
                    "currentCommunicationPoint {t} s differs from the instance's time {now} s \
                     (no rollback: use fmi2SetFMUstate to go back)"
                )));
            }
            let Inner {
                log,
                sim,
                model,
                backup,
                ..
            } = inner;
            guard("clone", || refresh_backup(model, backup)).map_err(Fail::Model)?;
            let failure = match guard("do_step", || model.do_step(t, h, &mut ModelLog(log))) {
                Err(msg) => Some(Fail::Model(msg)),
                Ok(Err(msg)) => Some(Fail::Model(format!("step from t = {t} s failed: {msg}"))),
                Ok(Ok(())) => check_outputs(model, info).err(),
            };
            if let Some(f) = failure {
                // the backup becomes the model; the failed model is the next step's backup
                if let Some(b) = backup.as_mut() {
                    std::mem::swap(model, b);
                }
                return Err(f);
            }
            sim.time = t + h;
            Ok(fmi2OK)
        })
    }
}
