//! [`validate`]: the FMI 2.0 consistency rules a variable table must satisfy. The
//! packager refuses a table that fails; the rules are those of the standard (sec. 2.2.7,
//! see [`crate::rules`]) and of `fmpy.validation`, plus project rules (every variable has
//! a description, physical values are finite).

use std::collections::{HashMap, HashSet};

use crate::rules::allowed_initials;
use crate::table::{Causality, Initial, ModelDescription, VarType, Variability, Variable};

/// `Ok` if `md` is a consistent FMI 2.0 co-simulation description, otherwise one message
/// per broken rule.
pub fn validate(md: &ModelDescription) -> Result<(), Vec<String>> {
    let mut p = Vec::new();
    header(md, &mut p);
    units(md, &mut p);
    log_categories(md, &mut p);
    experiment(md, &mut p);
    if md.variables.is_empty() {
        p.push("ModelVariables: at least one variable is required".into());
    }
    let mut names = HashSet::new();
    let mut vrs: HashMap<u32, &str> = HashMap::new();
    let mut independents = 0;
    for v in &md.variables {
        if !names.insert(v.name) {
            p.push(format!("variable name \"{}\" is not unique", v.name));
        }
        if let Some(other) = vrs.insert(v.value_reference, v.name) {
            p.push(format!(
                "\"{}\": valueReference {} is already used by \"{other}\"",
                v.name, v.value_reference
            ));
        }
        if v.causality == Causality::Independent {
            independents += 1;
        }
        variable(md, v, &mut p);
    }
    if independents > 1 {
        p.push(format!(
            "{independents} variables have causality independent; at most one is allowed"
        ));
    }
    if p.is_empty() {
        Ok(())
    } else {
        Err(p)
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(f) if f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

fn header(md: &ModelDescription, p: &mut Vec<String>) {
    if md.model_name.trim().is_empty() {
        p.push("modelName is empty".into());
    }
    if !is_c_identifier(md.model_identifier) {
        p.push(format!(
            "modelIdentifier \"{}\" is not a C identifier (it names the binary and prefixes symbols)",
            md.model_identifier
        ));
    }
}

fn units(md: &ModelDescription, p: &mut Vec<String>) {
    let mut seen = HashSet::new();
    for u in &md.units {
        if u.name.trim().is_empty() {
            p.push("a Unit has an empty name".into());
        }
        if !seen.insert(u.name) {
            p.push(format!("Unit \"{}\" is defined twice", u.name));
        }
        let mut dseen = HashSet::new();
        for du in &u.display_units {
            if du.name.trim().is_empty() {
                p.push(format!(
                    "Unit \"{}\": a DisplayUnit has an empty name",
                    u.name
                ));
            }
            if !dseen.insert(du.name) {
                p.push(format!(
                    "Unit \"{}\": DisplayUnit \"{}\" is defined twice",
                    u.name, du.name
                ));
            }
            if !du.factor.is_finite() || du.factor == 0.0 || !du.offset.is_finite() {
                p.push(format!(
                    "Unit \"{}\": DisplayUnit \"{}\" needs a finite non-zero factor and a finite offset",
                    u.name, du.name
                ));
            }
        }
    }
}

fn log_categories(md: &ModelDescription, p: &mut Vec<String>) {
    let mut seen = HashSet::new();
    for c in &md.log_categories {
        if c.name.trim().is_empty() {
            p.push("a log category has an empty name".into());
        }
        if !seen.insert(c.name) {
            p.push(format!("log category \"{}\" is declared twice", c.name));
        }
    }
}

fn experiment(md: &ModelDescription, p: &mut Vec<String>) {
    let de = &md.default_experiment;
    let finite = de.start_time.is_finite() && de.stop_time.is_finite() && de.step_size.is_finite();
    if !finite || de.stop_time <= de.start_time {
        p.push(format!(
            "DefaultExperiment: need finite startTime < stopTime (got {} .. {})",
            de.start_time, de.stop_time
        ));
    }
    if !(de.step_size > 0.0 && de.step_size.is_finite()) {
        p.push(format!(
            "DefaultExperiment: stepSize must be finite and > 0 (got {})",
            de.step_size
        ));
    }
    if let Some(t) = de.tolerance {
        if !(t > 0.0 && t.is_finite()) {
            p.push(format!(
                "DefaultExperiment: tolerance must be finite and > 0 (got {t})"
            ));
        }
    }
}

fn variable(md: &ModelDescription, v: &Variable, p: &mut Vec<String>) {
    let n = v.name;
    if n.is_empty() {
        p.push(format!("valueReference {}: empty name", v.value_reference));
    }
    if n.chars().any(|c| matches!(c, '\r' | '\n' | '\t')) || n.trim() != n {
        p.push(format!(
            "\"{}\": a flat name may not contain tab/CR/LF or leading/trailing spaces",
            n.escape_debug()
        ));
    }
    if v.description.trim().is_empty() {
        p.push(format!("\"{n}\": description is missing"));
    }
    let (c, var) = (v.causality, v.variability);
    match allowed_initials(c, var) {
        None => p.push(format!(
            "\"{n}\": causality {} with variability {} is not allowed",
            c.as_str(),
            var.as_str()
        )),
        Some(allowed) => {
            if let Some(i) = v.initial {
                if allowed.is_empty() {
                    p.push(format!(
                        "\"{n}\": causality {} must not have an initial attribute",
                        c.as_str()
                    ));
                } else if !allowed.contains(&i) {
                    p.push(format!(
                        "\"{n}\": initial {} is not allowed for causality {} / variability {} (allowed: {})",
                        i.as_str(),
                        c.as_str(),
                        var.as_str(),
                        allowed.iter().map(|a| a.as_str()).collect::<Vec<_>>().join(", ")
                    ));
                }
            }
        }
    }
    if var == Variability::Continuous && !matches!(v.var_type, VarType::Real { .. }) {
        p.push(format!(
            "\"{n}\": only Real variables can be continuous ({} is {})",
            v.var_type.type_name(),
            var.as_str()
        ));
    }
    if c == Causality::Independent && !matches!(v.var_type, VarType::Real { .. }) {
        p.push(format!("\"{n}\": the independent variable must be Real"));
    }
    start_rules(v, p);
    type_rules(md, v, p);
    crate::dependencies::dependency_rules(md, v, p);
}

/// Start value required for initial exact/approx and for inputs; forbidden for initial
/// calculated and the independent variable (FMI 2.0 sec. 2.2.7).
fn start_rules(v: &Variable, p: &mut Vec<String>) {
    let n = v.name;
    let has = v.var_type.has_start();
    let initial = v.effective_initial();
    if v.causality == Causality::Input && !has {
        p.push(format!("\"{n}\": an input needs a start value"));
    }
    if v.causality == Causality::Independent && has {
        p.push(format!(
            "\"{n}\": the independent variable must not have a start value"
        ));
    }
    if matches!(v.causality, Causality::Input | Causality::Independent) {
        return; // no `initial` for these; reported by the combination check if set
    }
    match initial {
        Some(Initial::Exact | Initial::Approx) if !has => p.push(format!(
            "\"{n}\": initial {} needs a start value",
            initial.map(|i| i.as_str()).unwrap_or("")
        )),
        Some(Initial::Calculated) if has => p.push(format!(
            "\"{n}\": initial calculated must not have a start value"
        )),
        _ => {}
    }
}

fn type_rules(md: &ModelDescription, v: &Variable, p: &mut Vec<String>) {
    let n = v.name;
    match &v.var_type {
        VarType::Real {
            start,
            min,
            max,
            unit,
            display_unit,
        } => {
            for (what, x) in [("start", start), ("min", min), ("max", max)] {
                if let Some(x) = x {
                    if !x.is_finite() {
                        p.push(format!("\"{n}\": {what} = {x} is not finite"));
                    }
                }
            }
            bounds(n, *start, *min, *max, p);
            match (unit, display_unit) {
                (None, Some(du)) => p.push(format!("\"{n}\": displayUnit \"{du}\" without a unit")),
                (Some(u), du) => match md.units.iter().find(|x| x.name == *u) {
                    None => p.push(format!("\"{n}\": unit \"{u}\" is not in UnitDefinitions")),
                    Some(unit) => {
                        if let Some(du) = du {
                            if !unit.display_units.iter().any(|d| d.name == *du) {
                                p.push(format!(
                                    "\"{n}\": displayUnit \"{du}\" is not a DisplayUnit of unit \"{u}\""
                                ));
                            }
                        }
                    }
                },
                (None, None) => {}
            }
        }
        VarType::Integer { start, min, max } => bounds(n, *start, *min, *max, p),
        VarType::Boolean { .. } => {}
    }
}

fn bounds<T: PartialOrd + std::fmt::Display + Copy>(
    n: &str,
    start: Option<T>,
    min: Option<T>,
    max: Option<T>,
    p: &mut Vec<String>,
) {
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            p.push(format!("\"{n}\": min {lo} > max {hi}"));
        }
    }
    if let Some(s) = start {
        if let Some(lo) = min {
            if s < lo {
                p.push(format!("\"{n}\": start {s} < min {lo}"));
            }
        }
        if let Some(hi) = max {
            if s > hi {
                p.push(format!("\"{n}\": start {s} > max {hi}"));
            }
        }
    }
}
