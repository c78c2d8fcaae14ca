//! [`ModelInfo`]: the variable table of one model, its GUID and a value-reference index,
//! computed once per process (by the `static OnceLock` that [`crate::export_fmu!`] generates).

use std::collections::HashMap;

use model_description::{ModelDescription, VarType, Variable};
use sha2::{Digest, Sha256};

/// The scalar type a C function works on (`fmi2GetReal` works on Real, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Boolean => "Boolean",
            Kind::String => "String",
        }
    }
    /// The kind of a declared variable.
    pub fn of(var: &Variable) -> Kind {
        match var.var_type {
            VarType::Real { .. } => Kind::Real,
            VarType::Integer { .. } => Kind::Integer,
            VarType::Boolean { .. } => Kind::Boolean,
        }
    }
}

/// The per-process, read-only facts about a model that the FMI layer checks against.
#[derive(Debug)]
pub struct ModelInfo {
    /// The variable table, as `Model::model_description()` returned it.
    pub md: ModelDescription,
    /// `model_description::guid(&md)`; `fmi2Instantiate` accepts only this GUID.
    pub guid: String,
    /// First 8 bytes of SHA-256(GUID): written into serialized FMU states.
    pub(crate) guid_hash: [u8; 8],
    index: HashMap<u32, usize>,
    /// Value references of the Real outputs (checked finite after every step).
    pub(crate) real_outputs: Vec<u32>,
    /// Why the table is unusable (duplicate value reference, min > max), if it is.
    pub(crate) table_error: Option<String>,
}

impl ModelInfo {
    /// Index and check a variable table; compute its GUID.
    pub fn new(md: ModelDescription) -> Self {
        let guid = model_description::guid(&md);
        let digest = Sha256::digest(guid.as_bytes());
        let mut guid_hash = [0u8; 8];
        guid_hash.copy_from_slice(&digest[..8]);
        let mut index = HashMap::with_capacity(md.variables.len());
        let mut problems = Vec::new();
        for (i, v) in md.variables.iter().enumerate() {
            if let Some(j) = index.insert(v.value_reference, i) {
                problems.push(format!(
                    "value reference {} is used by both '{}' and '{}'",
                    v.value_reference, md.variables[j].name, v.name
                ));
                index.insert(v.value_reference, j);
            }
            let bad_range = match v.var_type {
                VarType::Real {
                    min: Some(lo),
                    max: Some(hi),
                    ..
                } => lo.is_nan() || hi.is_nan() || lo > hi,
                VarType::Integer {
                    min: Some(lo),
                    max: Some(hi),
                    ..
                } => lo > hi,
                _ => false,
            };
            if bad_range {
                problems.push(format!("variable '{}' has min > max", v.name));
            }
        }
        let real_outputs = md
            .variables
            .iter()
            .filter(|v| {
                v.causality == model_description::Causality::Output && Kind::of(v) == Kind::Real
            })
            .map(|v| v.value_reference)
            .collect();
        let table_error = (!problems.is_empty()).then(|| {
            format!(
                "the model's variable table is invalid: {}",
                problems.join("; ")
            )
        });
        ModelInfo {
            md,
            guid,
            guid_hash,
            index,
            real_outputs,
            table_error,
        }
    }

    /// The variable with value reference `vr`, if declared.
    pub fn variable(&self, vr: u32) -> Option<&Variable> {
        self.index.get(&vr).map(|&i| &self.md.variables[i])
    }

    /// The variable `vr` if it is declared with type `kind`, else a message saying why not.
    pub(crate) fn typed(&self, vr: u32, kind: Kind) -> Result<&Variable, String> {
        match self.variable(vr) {
            None if kind == Kind::String => Err(format!(
                "unknown value reference {vr} (this model has no String variables)"
            )),
            None => Err(format!("unknown value reference {vr}")),
            Some(v) if Kind::of(v) != kind => Err(format!(
                "value reference {vr} is '{}', a {}, not a {}",
                v.name,
                Kind::of(v).name(),
                kind.name()
            )),
            Some(v) => Ok(v),
        }
    }
}
