//! The FMUs this workspace ships: the ONE list. A further FMU is one more line here
//! (its crate must be a dependency of `packaging` and have `crate-type = ["cdylib", ...]`).

use model_description::ModelDescription;

use crate::coupling::Side;

/// One FMU to package: the cargo package that builds its shared library, that library's
/// crate name (the file is `lib<lib_name>.so`), its variable table, and its place in the
/// closed loop (which brings the coupling documentation and the reference result).
#[derive(Debug, Clone, Copy)]
pub struct FmuSpec {
    pub package: &'static str,
    pub lib_name: &'static str,
    pub model_description: fn() -> ModelDescription,
    pub side: Option<Side>,
}

impl FmuSpec {
    /// The spec of a model type `M` built by cargo package `package`, outside the loop.
    pub fn of<M: fmi2::Model>(package: &'static str, lib_name: &'static str) -> Self {
        Self {
            package,
            lib_name,
            model_description: M::model_description,
            side: None,
        }
    }

    /// The same FMU as `side` of the closed loop.
    pub fn in_loop(self, side: Side) -> Self {
        Self {
            side: Some(side),
            ..self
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
        FmuSpec::of::<fmu_plant::TruckPlant>("fmu-plant", "fmu_plant").in_loop(Side::Plant),
        FmuSpec::of::<fmu_controller::RolloverController>("fmu-controller", "fmu_controller")
            .in_loop(Side::Controller),
    ]
}
