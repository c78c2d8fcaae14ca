//! The semantic rules of `fmpy.validation` (FMI 2.0 sec. 2.2.7/2.2.8), applied to the
//! element tree with fmpy's defaults for absent attributes.

use std::collections::{BTreeSet, HashMap};

use super::tree::Elem;
use super::{Checker, Ty, CAUSALITY, INITIAL, UNB, VARIABILITY};

/// What the fmpy rules need of one variable (defaults applied as fmpy does).
pub(super) struct Var {
    name: String,
    causality: String,
    initial: Option<String>,
}

pub(super) fn variables(
    c: &mut Checker,
    mv: &Elem,
    units: &HashMap<String, Vec<String>>,
) -> Vec<Var> {
    use Ty::*;
    let mut out = Vec::new();
    let mut names = BTreeSet::new();
    for sv in &mv.children {
        c.attrs(
            sv,
            &[
                ("name", Str),
                ("valueReference", UInt),
                ("description", Str),
                ("causality", Enum(CAUSALITY)),
                ("variability", Enum(VARIABILITY)),
                ("initial", Enum(INITIAL)),
                ("canHandleMultipleSetPerTimeInstant", Bool),
            ],
            &["name", "valueReference"],
        );
        let name = sv.attr("name").unwrap_or_default().to_owned();
        if !names.insert(name.clone()) {
            c.0.push(format!("variable name \"{name}\" is not unique"));
        }
        if name.contains(['\r', '\n', '\t']) {
            c.0.push(format!("\"{name}\": illegal character for flat naming"));
        }
        let kinds = ["Real", "Integer", "Boolean", "String", "Enumeration"];
        let Some(ty) = sv
            .children
            .first()
            .filter(|t| kinds.contains(&t.name.as_str()))
        else {
            c.0.push(format!("\"{name}\": first child must be a type element"));
            continue;
        };
        c.sequence(sv, &[(ty.name.as_str(), 1, 1), ("Annotations", 0, 1)]);
        let real_attrs: &[(&str, Ty)] = &[
            ("declaredType", Str),
            ("quantity", Str),
            ("unit", Str),
            ("displayUnit", Str),
            ("relativeQuantity", Bool),
            ("min", Double),
            ("max", Double),
            ("nominal", Double),
            ("unbounded", Bool),
            ("start", Double),
            ("derivative", UInt),
            ("reinit", Bool),
        ];
        match ty.name.as_str() {
            "Real" => c.attrs(ty, real_attrs, &[]),
            "Integer" => c.attrs(
                ty,
                &[
                    ("declaredType", Str),
                    ("quantity", Str),
                    ("min", Int),
                    ("max", Int),
                    ("start", Int),
                ],
                &[],
            ),
            "Boolean" => c.attrs(ty, &[("declaredType", Str), ("start", Bool)], &[]),
            _ => {}
        }
        // fmpy semantics: defaults, legal combinations, start values, units.
        let causality = sv.attr("causality").unwrap_or("local").to_owned();
        let default_var = if ty.name == "Real" {
            "continuous"
        } else {
            "discrete"
        };
        let variability = sv.attr("variability").unwrap_or(default_var).to_owned();
        if ty.name != "Real" && variability == "continuous" {
            c.0.push(format!("\"{name}\": {} must not be continuous", ty.name));
        }
        let legal = [
            ("parameter", "fixed"),
            ("parameter", "tunable"),
            ("calculatedParameter", "fixed"),
            ("calculatedParameter", "tunable"),
            ("input", "discrete"),
            ("input", "continuous"),
            ("output", "constant"),
            ("output", "discrete"),
            ("output", "continuous"),
            ("local", "constant"),
            ("local", "fixed"),
            ("local", "tunable"),
            ("local", "discrete"),
            ("local", "continuous"),
            ("independent", "continuous"),
        ];
        if !legal.contains(&(causality.as_str(), variability.as_str())) {
            c.0.push(format!(
                "\"{name}\": causality {causality} / variability {variability} is not allowed"
            ));
        }
        if matches!(causality.as_str(), "input" | "independent") && sv.attr("initial").is_some() {
            c.0.push(format!("\"{name}\": {causality} with an initial attribute"));
        }
        let initial = sv.attr("initial").map(str::to_owned).or_else(|| {
            let d = match (variability.as_str(), causality.as_str()) {
                ("constant", "output" | "local" | "parameter") => "exact",
                ("fixed" | "tunable", "parameter") => "exact",
                ("fixed" | "tunable", "calculatedParameter" | "local") => "calculated",
                ("discrete" | "continuous", "output" | "local") => "calculated",
                _ => return None,
            };
            Some(d.to_owned())
        });
        let start = ty.attr("start");
        if (matches!(initial.as_deref(), Some("exact" | "approx")) || causality == "input")
            && start.is_none()
        {
            c.0.push(format!("\"{name}\": no start value"));
        }
        if initial.as_deref() == Some("calculated") && start.is_some() {
            c.0.push(format!("\"{name}\": initial calculated with a start value"));
        }
        if causality == "independent" && start.is_some() {
            c.0.push(format!("\"{name}\": independent with a start value"));
        }
        if let Some(u) = ty.attr("unit") {
            match units.get(u) {
                None => c.0.push(format!("\"{name}\": unit \"{u}\" not defined")),
                Some(dus) => {
                    if let Some(du) = ty.attr("displayUnit") {
                        if !dus.iter().any(|d| d == du) {
                            c.0.push(format!("\"{name}\": displayUnit \"{du}\" not defined"));
                        }
                    }
                }
            }
        } else if ty.attr("displayUnit").is_some() {
            c.0.push(format!("\"{name}\": displayUnit without unit"));
        }
        out.push(Var {
            name,
            causality,
            initial,
        });
    }
    out
}

pub(super) fn structure(c: &mut Checker, ms: &Elem, vars: &[Var]) {
    use Ty::*;
    c.sequence(
        ms,
        &[
            ("Outputs", 0, 1),
            ("Derivatives", 0, 1),
            ("InitialUnknowns", 0, 1),
        ],
    );
    let mut lists: HashMap<&str, Vec<usize>> = HashMap::new();
    for list in &ms.children {
        c.sequence(list, &[("Unknown", 1, UNB)]);
        let mut idx = Vec::new();
        for u in &list.children {
            c.attrs(
                u,
                &[
                    ("index", UInt),
                    ("dependencies", UIntList),
                    ("dependenciesKind", Str),
                ],
                &["index"],
            );
            match u.attr("index").and_then(|s| s.parse::<usize>().ok()) {
                Some(i) if (1..=vars.len()).contains(&i) => idx.push(i),
                other => c.0.push(format!(
                    "<{}>: Unknown index {other:?} out of range",
                    list.name
                )),
            }
            dependencies_known(c, &list.name, u.attr("dependencies"), vars);
        }
        lists.insert(list.name.as_str(), idx);
    }
    let expect_outputs: BTreeSet<usize> = (1..=vars.len())
        .filter(|i| vars[i - 1].causality == "output")
        .collect();
    let outputs: BTreeSet<usize> = lists
        .get("Outputs")
        .cloned()
        .unwrap_or_default()
        .into_iter()
        .collect();
    if outputs != expect_outputs {
        c.0.push("ModelStructure/Outputs must list exactly the outputs".into());
    }
    let expect_init: Vec<usize> = (1..=vars.len())
        .filter(|i| {
            let v = &vars[i - 1];
            (v.causality == "output"
                && matches!(v.initial.as_deref(), Some("approx" | "calculated")))
                || v.causality == "calculatedParameter"
        })
        .collect();
    let init = lists.get("InitialUnknowns").cloned().unwrap_or_default();
    if init != expect_init {
        let names = |l: &[usize]| {
            l.iter()
                .map(|i| vars[i - 1].name.clone())
                .collect::<Vec<_>>()
                .join(", ")
        };
        c.0.push(format!(
            "ModelStructure/InitialUnknowns must be, in index order, {{{}}} but is {{{}}}",
            names(&expect_init),
            names(&init)
        ));
    }
}

/// FMI 2.0 sec. 2.2.8: in a co-simulation FMU an output may depend only on inputs, an initial
/// unknown only on the knowns of Initialization Mode (inputs, parameters, the independent
/// variable); every index in range.
fn dependencies_known(c: &mut Checker, list: &str, deps: Option<&str>, vars: &[Var]) {
    let Some(deps) = deps else { return };
    for d in deps.split_whitespace() {
        let Some(v) = d
            .parse::<usize>()
            .ok()
            .filter(|i| (1..=vars.len()).contains(i))
            .map(|i| &vars[i - 1])
        else {
            c.0.push(format!("<{list}>: dependency index {d} out of range"));
            continue;
        };
        let allowed: &[&str] = match list {
            "Outputs" => &["input"],
            _ => &["input", "parameter", "independent"],
        };
        if !allowed.contains(&v.causality.as_str()) {
            c.0.push(format!(
                "<{list}>: dependency {d} ('{}') has causality {}, not one of {}",
                v.name,
                v.causality,
                allowed.join(", ")
            ));
        }
    }
}
