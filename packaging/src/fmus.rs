//! The FMUs this workspace ships: the ONE list. A further FMU is one more line here
//! (its crate must be a dependency of `packaging` and have `crate-type = ["cdylib", ...]`).

use model_description::ModelDescription;

/// One FMU to package: the cargo package that builds its shared library, that library's
/// crate name (the file is `lib<lib_name>.so`), and its variable table.
#[derive(Debug, Clone, Copy)]
pub struct FmuSpec {
    pub package: &'static str,
    pub lib_name: &'static str,
    pub model_description: fn() -> ModelDescription,
}

impl FmuSpec {
    /// The spec of a model type `M` built by cargo package `package`.
    pub fn of<M: fmi2::Model>(package: &'static str, lib_name: &'static str) -> Self {
        Self {
            package,
            lib_name,
            model_description: M::model_description,
        }
    }

    /// The `modelIdentifier` (also the `.fmu` and `.so` file stem inside the archive).
    pub fn model_identifier(&self) -> &'static str {
        (self.model_description)().model_identifier
    }
}

/// Every FMU of the workspace.
pub fn all() -> Vec<FmuSpec> {
    vec![
        FmuSpec::of::<fmu_plant::TruckPlant>("fmu-plant", "fmu_plant"),
        FmuSpec::of::<fmu_controller::RolloverController>("fmu-controller", "fmu_controller"),
    ]
}
