//! The rules for the declared `ModelStructure` dependencies ([`crate::Dependencies`]), as
//! FMI 2.0 sec. 2.2.8 states them for a co-simulation FMU: an output's dependencies are
//! inputs; an initial unknown's are the knowns of Initialization Mode (inputs, parameters with
//! `initial="exact"`, the independent variable); only outputs declare the former and only
//! initial unknowns the latter.

use std::collections::HashSet;

use crate::rules::default_initial;
use crate::table::{Causality, Initial, ModelDescription, Variable};

/// Whether `v` is a known of Initialization Mode (may appear in an initial unknown's list).
fn is_initial_known(v: &Variable) -> bool {
    match v.causality {
        Causality::Input | Causality::Independent => true,
        Causality::Parameter => {
            v.initial
                .or_else(|| default_initial(v.causality, v.variability))
                == Some(Initial::Exact)
        }
        _ => false,
    }
}

/// Check one list: every name exists, appears once, and is allowed (`ok`, described by `what`).
fn check_list(
    md: &ModelDescription,
    owner: &str,
    list: &str,
    names: &[&str],
    ok: fn(&Variable) -> bool,
    what: &str,
    p: &mut Vec<String>,
) {
    let mut seen = HashSet::new();
    for name in names {
        if !seen.insert(*name) {
            p.push(format!(
                "\"{owner}\": {list} dependency \"{name}\" is listed twice"
            ));
        }
        match md.by_name(name) {
            None => p.push(format!(
                "\"{owner}\": {list} dependency \"{name}\" is not a variable of the model"
            )),
            Some(v) if !ok(v) => p.push(format!(
                "\"{owner}\": {list} dependency \"{name}\" is a {} {}, not {what}",
                v.variability.as_str(),
                v.causality.as_str()
            )),
            Some(_) => {}
        }
    }
}

/// The dependency rules for variable `v`; one message per broken rule.
pub(crate) fn dependency_rules(md: &ModelDescription, v: &Variable, p: &mut Vec<String>) {
    let n = v.name;
    if let Some(names) = &v.dependencies.output {
        if v.causality != Causality::Output {
            p.push(format!(
                "\"{n}\": only outputs declare output dependencies (it is a {})",
                v.causality.as_str()
            ));
        }
        let is_input = |v: &Variable| v.causality == Causality::Input;
        check_list(md, n, "output", names, is_input, "an input", p);
    }
    if let Some(names) = &v.dependencies.initial {
        if !v.is_initial_unknown() {
            p.push(format!(
                "\"{n}\": only initial unknowns (outputs with initial calculated or approx, \
                 calculated parameters) declare initial dependencies"
            ));
        }
        let what = "an input or an exact parameter";
        check_list(md, n, "initial", names, is_initial_known, what, p);
    }
}
