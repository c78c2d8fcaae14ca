//! Outputs in Initialization Mode (FMI 2.0 sec. 4.2.4: outputs and other initial unknowns are
//! computable between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`).
//!
//! A model computes its outputs in [`Model::exit_initialization`]; until then its output fields
//! hold nothing meaningful. So when an importer reads an output in Initialization Mode, the layer
//! runs `exit_initialization` on a *copy* of the model with the current parameters, start values
//! and inputs, and answers from the copy. The instance itself is untouched (the real
//! initialization, and everything after it, is exactly what it was without the read). The copy
//! is kept until something could change it: any `fmi2Set*`, a mode change, `fmi2Reset` or
//! `fmi2SetFMUstate` drops it ([`Preview::clear`]).

use model_description::{Causality, Variable};

use crate::barrier::guard;
use crate::model::{LogLevel, Logger, Model};

/// A logger that drops every message: the preview's `exit_initialization` would otherwise log
/// (say, a speed warning about an input not set yet) once per read; the real one logs once.
struct Silent;

impl Logger for Silent {
    fn log(&mut self, _level: LogLevel, _msg: &str) {}
}

/// The Initialization-Mode copy of a model, computed on the first read of an output.
pub(crate) struct Preview<M>(Option<Result<M, String>>);

impl<M: Model> Preview<M> {
    /// No copy yet.
    pub(crate) fn empty() -> Self {
        Preview(None)
    }

    /// Forget the copy (the model, its inputs or its mode may have changed).
    pub(crate) fn clear(&mut self) {
        self.0 = None;
    }

    /// Whether `var` is read from the copy in Initialization Mode: the outputs and the
    /// calculated parameters (what `exit_initialization` computes); parameters and inputs are
    /// the model's own.
    pub(crate) fn applies_to(var: &Variable) -> bool {
        matches!(
            var.causality,
            Causality::Output | Causality::CalculatedParameter
        )
    }

    /// The initialized copy of `model` at `start_time` (computed once until [`Preview::clear`]),
    /// or why the current parameters cannot be initialized.
    pub(crate) fn get(&mut self, model: &M, start_time: f64) -> Result<&M, String> {
        let slot = self.0.get_or_insert_with(|| {
            let copy = guard("clone", || model.clone())?;
            let mut copy = copy;
            match guard("exit_initialization", || {
                copy.exit_initialization(start_time, &mut Silent)
            })? {
                Ok(()) => Ok(copy),
                Err(e) => Err(e),
            }
        });
        slot.as_ref().map_err(|e| e.clone())
    }
}
