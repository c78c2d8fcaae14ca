//! The variable table: the single Rust declaration of an FMU's interface.
//!
//! A model crate builds one [`ModelDescription`] value; the XML (`modelDescription.xml`),
//! the GUID, the HTML documentation and the FMI layer's argument checks (causality,
//! variability, min/max) are all derived from it.

/// FMI 2.0 causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The type-specific part of a scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub enum VarType {
    Real {
        start: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
        /// Name of a unit in [`ModelDescription::units`] (SI), if physical.
        unit: Option<&'static str>,
        /// Name of a display unit of that unit (e.g. "deg" for "rad").
        display_unit: Option<&'static str>,
    },
    Integer {
        start: Option<i32>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean {
        start: Option<bool>,
    },
}

/// One scalar variable. Value references are unique across all types of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub value_reference: u32,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub var_type: VarType,
    /// What the variable depends on as an output and as an initial unknown (`ModelStructure`);
    /// only outputs and initial unknowns may declare any.
    pub dependencies: Dependencies,
}

/// What an output or an initial unknown depends on (FMI 2.0 sec. 2.2.8, the `dependencies`
/// attribute of `ModelStructure/Outputs` and `ModelStructure/InitialUnknowns`), by variable name.
/// `None` leaves the attribute out, which tells an importer to assume a dependence on every known;
/// `Some(vec![])` writes `dependencies=""`: a dependence on none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dependencies {
    /// As an output: the inputs it depends on directly, within one communication point (an input
    /// set after `fmi2DoStep` changes the output read before the next step). Empty: no direct
    /// feedthrough, the output changes only in `fmi2DoStep`.
    pub output: Option<Vec<&'static str>>,
    /// As an initial unknown: the inputs and parameters (`initial="exact"`) its value in
    /// Initialization Mode depends on.
    pub initial: Option<Vec<&'static str>>,
}

impl Dependencies {
    /// Both declared: `output` the direct-feedthrough inputs, `initial` the knowns of
    /// Initialization Mode.
    pub fn declared(output: Vec<&'static str>, initial: Vec<&'static str>) -> Self {
        Dependencies {
            output: Some(output),
            initial: Some(initial),
        }
    }
}

/// A display unit: value_in_display_unit = factor * value_in_unit + offset.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A unit definition with its SI base-unit exponents (FMI 2.0 `BaseUnit`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    /// Exponent of rad (FMI 2.0 BaseUnit `rad` attribute).
    pub rad: i32,
    pub display_units: Vec<DisplayUnit>,
}

/// A log category declared in `LogCategories`.
#[derive(Debug, Clone, PartialEq)]
pub struct LogCategory {
    pub name: &'static str,
    pub description: &'static str,
}

/// `DefaultExperiment` values.
#[derive(Debug, Clone, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: Option<f64>,
    pub step_size: f64,
}

/// Everything needed to write `modelDescription.xml` for a co-simulation FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub model_name: &'static str,
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    /// `copyright` attribute (e.g. "Copyright (c) 2026 Someone"); omitted when empty.
    pub copyright: &'static str,
    /// `license` attribute (e.g. an SPDX expression); omitted when empty.
    pub license: &'static str,
    pub generation_tool: &'static str,
    pub units: Vec<Unit>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: DefaultExperiment,
    pub variables: Vec<Variable>,
}

impl ModelDescription {
    /// The variable with this value reference, if any.
    pub fn variable(&self, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.value_reference == vr)
    }
    /// The variable with this name, if any.
    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
}
