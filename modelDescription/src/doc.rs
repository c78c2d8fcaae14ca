//! An owned mirror of a parsed `modelDescription.xml` (see [`crate::parse`]). Values are
//! kept as the document states them (attribute text for numbers, `None` for an absent
//! attribute) so that [`ModelDescriptionDoc::matches`] can report exactly what differs.

use crate::capabilities::CoSimulationCapabilities;

/// The parsed document.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelDescriptionDoc {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    /// `generationDateAndTime`: written at packaging time, not part of the table (and not
    /// compared by [`ModelDescriptionDoc::matches`]).
    pub generation_date_and_time: Option<String>,
    pub variable_naming_convention: Option<String>,
    pub number_of_event_indicators: Option<String>,
    /// Whether a `ModelExchange` element is present (this project writes none).
    pub model_exchange: bool,
    pub co_simulation: Option<CoSimulationDoc>,
    pub units: Vec<UnitDoc>,
    pub log_categories: Vec<LogCategoryDoc>,
    pub default_experiment: Option<DefaultExperimentDoc>,
    pub variables: Vec<VariableDoc>,
    /// `ModelStructure/Outputs/Unknown@index` (1-based), in document order.
    pub outputs: Vec<u32>,
    /// `ModelStructure/Derivatives/Unknown@index`.
    pub derivatives: Vec<u32>,
    /// `ModelStructure/InitialUnknowns/Unknown@index`.
    pub initial_unknowns: Vec<u32>,
    /// `ModelStructure/Outputs/Unknown@dependencies` (indices; `None`: attribute absent),
    /// parallel to `outputs`.
    pub output_dependencies: Vec<Option<Vec<u32>>>,
    /// `ModelStructure/InitialUnknowns/Unknown@dependencies`, parallel to `initial_unknowns`.
    pub initial_unknown_dependencies: Vec<Option<Vec<u32>>>,
    /// Names of the children of `fmiModelDescription`, in document order (for schema
    /// order checks).
    pub element_order: Vec<String>,
}

/// `CoSimulation`: the identifier and the flags (schema defaults for absent ones).
#[derive(Debug, Clone, PartialEq)]
pub struct CoSimulationDoc {
    pub model_identifier: String,
    pub capabilities: CoSimulationCapabilities,
}

/// `Unit` with its `BaseUnit` exponents (`kg m s A K mol cd rad`, 0 when absent).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnitDoc {
    pub name: String,
    /// Whether a `BaseUnit` element is present.
    pub has_base_unit: bool,
    pub exponents: [i32; 8],
    pub base_factor: f64,
    pub base_offset: f64,
    pub display_units: Vec<DisplayUnitDoc>,
}

/// `DisplayUnit` (factor default 1, offset default 0).
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnitDoc {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

/// `Category`.
#[derive(Debug, Clone, PartialEq)]
pub struct LogCategoryDoc {
    pub name: String,
    pub description: Option<String>,
}

/// `DefaultExperiment` (absent attributes are `None`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DefaultExperimentDoc {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// `ScalarVariable` and its type element.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VariableDoc {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    /// Attribute text as written (`None`: absent, the schema default "local" applies).
    pub causality: Option<String>,
    /// Attribute text as written (`None`: absent, the schema default "continuous").
    pub variability: Option<String>,
    pub initial: Option<String>,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub type_name: String,
    pub start: Option<String>,
    pub min: Option<String>,
    pub max: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    /// Attributes of `ScalarVariable` or of its type element that this reader does not
    /// model (e.g. `nominal`, `declaredType`), as `element@name=value`.
    pub other_attributes: Vec<String>,
}

impl ModelDescriptionDoc {
    /// The variable with this name, if any.
    pub fn by_name(&self, name: &str) -> Option<&VariableDoc> {
        self.variables.iter().find(|v| v.name == name)
    }
}
