//! The FMI 2.0 rules that tie causality, variability and `initial` together
//! (FMI 2.0.4 standard, sec. 2.2.7, the table of "combinations of variability and
//! causality" and the table of allowed/default `initial` values), and the XML names of
//! the enumerations.
//!
//! ```text
//!               parameter  calculatedParameter  input  output  local  independent
//! constant         --             --             --     (A)     (A)       --
//! fixed           (A)            (B)             --     --      (B)       --
//! tunable         (A)            (B)             --     --      (B)       --
//! discrete         --             --             (D)    (C)     (C)       --
//! continuous       --             --             (D)    (C)     (C)       (E)
//!
//! (A) initial = exact only               (B) calculated (default) or approx
//! (C) calculated (default), exact, approx (D) no initial, start required
//! (E) no initial, no start
//! ```
//! A start value is required for `initial` exact/approx and for inputs, and forbidden for
//! `initial` calculated and for the independent variable.

use crate::table::{Causality, Initial, VarType, Variability, Variable};

impl Causality {
    /// The attribute value in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
    /// Inverse of [`Causality::as_str`].
    pub fn from_xml(s: &str) -> Option<Self> {
        Some(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }
}

impl Variability {
    /// The attribute value in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
    /// Inverse of [`Variability::as_str`].
    pub fn from_xml(s: &str) -> Option<Self> {
        Some(match s {
            "constant" => Variability::Constant,
            "fixed" => Variability::Fixed,
            "tunable" => Variability::Tunable,
            "discrete" => Variability::Discrete,
            "continuous" => Variability::Continuous,
            _ => return None,
        })
    }
}

impl Initial {
    /// The attribute value in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
    /// Inverse of [`Initial::as_str`].
    pub fn from_xml(s: &str) -> Option<Self> {
        Some(match s {
            "exact" => Initial::Exact,
            "approx" => Initial::Approx,
            "calculated" => Initial::Calculated,
            _ => return None,
        })
    }
}

impl VarType {
    /// The element name in `modelDescription.xml` (`Real`, `Integer`, `Boolean`).
    pub fn type_name(&self) -> &'static str {
        match self {
            VarType::Real { .. } => "Real",
            VarType::Integer { .. } => "Integer",
            VarType::Boolean { .. } => "Boolean",
        }
    }
    /// Whether a start value is declared.
    pub fn has_start(&self) -> bool {
        match self {
            VarType::Real { start, .. } => start.is_some(),
            VarType::Integer { start, .. } => start.is_some(),
            VarType::Boolean { start } => start.is_some(),
        }
    }
}

/// The cell of the table above: `None` if the combination is not allowed, otherwise the
/// allowed `initial` values (empty: the attribute must be absent) with the default first.
pub fn allowed_initials(c: Causality, v: Variability) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial::*;
    use Variability as V;
    const A: &[Initial] = &[Exact];
    const B: &[Initial] = &[Calculated, Approx];
    const CC: &[Initial] = &[Calculated, Exact, Approx];
    const NONE: &[Initial] = &[];
    match (v, c) {
        (V::Constant, C::Output | C::Local) => Some(A),
        (V::Fixed | V::Tunable, C::Parameter) => Some(A),
        (V::Fixed | V::Tunable, C::CalculatedParameter | C::Local) => Some(B),
        (V::Discrete | V::Continuous, C::Input) => Some(NONE),
        (V::Discrete | V::Continuous, C::Output | C::Local) => Some(CC),
        (V::Continuous, C::Independent) => Some(NONE),
        _ => None,
    }
}

/// The default `initial` of a combination (`None` if the attribute is not allowed or the
/// combination is invalid).
pub fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    allowed_initials(c, v).and_then(|a| a.first().copied())
}

impl Variable {
    /// The `initial` that applies: the declared one, or the standard's default.
    pub fn effective_initial(&self) -> Option<Initial> {
        self.initial
            .or_else(|| default_initial(self.causality, self.variability))
    }

    /// Whether this variable belongs in `ModelStructure/InitialUnknowns` (FMI 2.0 sec.
    /// 2.2.8: outputs with initial approx/calculated, and all calculated parameters; a
    /// co-simulation FMU exposes no continuous states here).
    pub fn is_initial_unknown(&self) -> bool {
        match self.causality {
            Causality::Output => matches!(
                self.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            ),
            Causality::CalculatedParameter => true,
            _ => false,
        }
    }
}
