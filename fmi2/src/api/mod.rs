//! The generic bodies of the `fmi2*` C functions. [`crate::export_fmu!`] defines each
//! exported symbol as a one-line call into these functions with the model type filled in.
//!
//! Safety contract of every function here: the pointer arguments satisfy the FMI 2.0
//! standard for the C function of the same name (a component is NULL or came from this
//! FMU's `fmi2Instantiate`; arrays hold the announced number of elements). NULL pointers
//! are checked and refused, never dereferenced.
#![allow(clippy::missing_safety_doc)]

mod fmu_state;
mod lifecycle;
mod status;
mod step;
mod unsupported;
mod values;

pub use fmu_state::*;
pub use lifecycle::*;
pub use status::*;
pub use step::*;
pub use unsupported::*;
pub use values::*;

use crate::barrier::guard;
use crate::info::ModelInfo;
use crate::instance::Fail;
use crate::model::Model;

/// Make `backup` a copy of `model`: `clone_from` into the existing backup (which reuses its
/// buffers when the model's `clone_from` does), a `clone` the first time.
pub(crate) fn refresh_backup<M: Model>(model: &M, backup: &mut Option<M>) {
    match backup {
        Some(b) => b.clone_from(model),
        None => *backup = Some(model.clone()),
    }
}

/// After initialization or a step: every Real output must be present and finite.
pub(crate) fn check_outputs<M: Model>(model: &M, info: &ModelInfo) -> Result<(), Fail> {
    for &vr in &info.real_outputs {
        let name = info.variable(vr).map_or("?", |v| v.name);
        match guard("get_real", || model.get_real(vr)).map_err(Fail::Model)? {
            Some(v) if v.is_finite() => {}
            Some(v) => {
                return Err(Fail::Model(format!(
                    "output '{name}' (vr {vr}) = {v} is not finite (model failure)"
                )))
            }
            None => {
                return Err(Fail::Model(format!(
                    "the model has no value for its output '{name}' (vr {vr})"
                )))
            }
        }
    }
    Ok(())
}
