//! [`ModelInfo`]: the variable table of one model, its GUID and a value-reference index,
//! shared by the model's live instances ([`SharedInfo`], the static that [`crate::export_fmu!`]
//! generates) and freed with the last one.

use std::collections::HashMap;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, PoisonError};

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

/// The [`ModelInfo`] of one model, shared by its live instances and freed with the last one.
///
/// Why not a `OnceLock`: a static that allocates on first use is never freed, and an FMU's
/// library is loaded and unloaded once per run by many importers (fmpy unloads it in
/// `fmi2FreeInstance`): every dlopen -> instantiate -> free -> dlclose cycle then lost the table
/// for good (16 KB for the plant, 19.5 KB for the controller; valgrind: "definitely lost", as its
/// pointer was unmapped with the library). Here the static holds only a `Mutex` (no allocation)
/// around the table, which `fmi2Instantiate` builds if no instance holds it and the last
/// `fmi2FreeInstance` drops, so nothing the library allocated outlives its instances.
pub struct SharedInfo {
    build: fn() -> ModelInfo,
    slot: Mutex<Option<Arc<ModelInfo>>>,
}

impl SharedInfo {
    /// A cell that builds the table with `build` when needed.
    pub const fn new(build: fn() -> ModelInfo) -> Self {
        SharedInfo {
            build,
            slot: Mutex::new(None),
        }
    }

    /// The table (built if no instance holds it), held until the handle is dropped.
    pub fn acquire(&'static self) -> InfoHandle {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        let info = slot.get_or_insert_with(|| Arc::new((self.build)())).clone();
        InfoHandle {
            info: ManuallyDrop::new(info),
            cell: self,
        }
    }

    /// Give back one holder's table; the last one out frees it.
    fn release(&self, info: Arc<ModelInfo>) {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        drop(info);
        if slot.as_ref().is_some_and(|a| Arc::strong_count(a) == 1) {
            *slot = None;
        }
    }
}

/// One holder's reference to a [`SharedInfo`]'s table (an instance, or `fmi2Instantiate`
/// while it checks the arguments); dropping it releases the table.
pub struct InfoHandle {
    info: ManuallyDrop<Arc<ModelInfo>>,
    cell: &'static SharedInfo,
}

impl std::ops::Deref for InfoHandle {
    type Target = ModelInfo;
    fn deref(&self) -> &ModelInfo {
        &self.info
    }
}

impl Drop for InfoHandle {
    fn drop(&mut self) {
        // SAFETY: taken exactly once, here, and `self.info` is not used afterwards.
        let info = unsafe { ManuallyDrop::take(&mut self.info) };
        // Released under the cell's lock, so that the last holder out always frees the table.
        self.cell.release(info);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    static BUILDS: AtomicUsize = AtomicUsize::new(0);

    fn build() -> ModelInfo {
        BUILDS.fetch_add(1, Ordering::SeqCst);
        ModelInfo::new(model_description::example::example())
    }

    static CELL: SharedInfo = SharedInfo::new(build);

    fn held() -> bool {
        CELL.slot.lock().map(|s| s.is_some()).unwrap_or(true)
    }

    #[test]
    fn the_table_is_built_once_while_held_and_freed_with_the_last_holder() {
        assert!(!held());
        let a = CELL.acquire();
        let b = CELL.acquire();
        assert_eq!(
            BUILDS.load(Ordering::SeqCst),
            1,
            "two holders share one table"
        );
        assert_eq!(a.guid, b.guid);
        drop(a);
        assert!(held(), "b still holds it");
        drop(b);
        assert!(!held(), "freed with the last holder");
        let c = std::thread::spawn(|| CELL.acquire().guid.clone())
            .join()
            .unwrap_or_default();
        assert_eq!(BUILDS.load(Ordering::SeqCst), 2, "built again when needed");
        assert!(!c.is_empty() && !held());
    }
}
