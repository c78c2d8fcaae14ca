//! The `<CoSimulation>` capability flags. They are properties of the shared FMI layer
//! (crate `fmi2`), identical for every model, so they are constants here rather than
//! table fields.

/// The FMI 2.0 `CoSimulation` attributes (fmi2ModelDescription.xsd), other than
/// `modelIdentifier`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CoSimulationCapabilities {
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl CoSimulationCapabilities {
    /// The schema defaults (every flag false, order 0): what an absent attribute means.
    pub const SCHEMA_DEFAULT: Self = Self {
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: false,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: false,
        can_get_and_set_fmu_state: false,
        can_serialize_fmu_state: false,
        provides_directional_derivative: false,
    };

    /// The flags as (XML attribute name, value) in the order the writer emits them.
    pub fn flags(&self) -> [(&'static str, bool); 9] {
        [
            ("needsExecutionTool", self.needs_execution_tool),
            (
                "canHandleVariableCommunicationStepSize",
                self.can_handle_variable_communication_step_size,
            ),
            ("canInterpolateInputs", self.can_interpolate_inputs),
            ("canRunAsynchronuously", self.can_run_asynchronuously),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                self.can_be_instantiated_only_once_per_process,
            ),
            (
                "canNotUseMemoryManagementFunctions",
                self.can_not_use_memory_management_functions,
            ),
            ("canGetAndSetFMUstate", self.can_get_and_set_fmu_state),
            ("canSerializeFMUstate", self.can_serialize_fmu_state),
            (
                "providesDirectionalDerivative",
                self.provides_directional_derivative,
            ),
        ]
    }

    /// Set a flag by its XML attribute name; `false` if the name is not a flag.
    pub fn set_flag(&mut self, name: &str, value: bool) -> bool {
        let slot = match name {
            "needsExecutionTool" => &mut self.needs_execution_tool,
            "canHandleVariableCommunicationStepSize" => {
                &mut self.can_handle_variable_communication_step_size
            }
            "canInterpolateInputs" => &mut self.can_interpolate_inputs,
            "canRunAsynchronuously" => &mut self.can_run_asynchronuously,
            "canBeInstantiatedOnlyOncePerProcess" => {
                &mut self.can_be_instantiated_only_once_per_process
            }
            "canNotUseMemoryManagementFunctions" => {
                &mut self.can_not_use_memory_management_functions
            }
            "canGetAndSetFMUstate" => &mut self.can_get_and_set_fmu_state,
            "canSerializeFMUstate" => &mut self.can_serialize_fmu_state,
            "providesDirectionalDerivative" => &mut self.provides_directional_derivative,
            _ => return false,
        };
        *slot = value;
        true
    }
}

/// What every FMU of this project declares (the FMI requirements): variable communication
/// steps, get/set and serialize FMU state, no memory-management callbacks needed; no
/// input interpolation and no output derivatives.
pub const CAPABILITIES: CoSimulationCapabilities = CoSimulationCapabilities {
    can_handle_variable_communication_step_size: true,
    can_not_use_memory_management_functions: true,
    can_get_and_set_fmu_state: true,
    can_serialize_fmu_state: true,
    ..CoSimulationCapabilities::SCHEMA_DEFAULT
};
