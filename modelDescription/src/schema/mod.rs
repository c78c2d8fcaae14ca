//! [`check_schema`]: an independent check of a `modelDescription.xml` text against the
//! structure of fmi2ModelDescription.xsd (FMI 2.0.4: element order and cardinality,
//! allowed attribute names, required attributes, enumeration values and the lexical
//! form of xs:double/xs:int/xs:unsignedInt/xs:boolean) and against the semantic rules
//! that `fmpy.validation.validate_fmu` applies (ModelStructure completeness, required
//! start values, causality/variability combinations, units). It works on a generic
//! element tree, not on [`crate::parse`] or the table, so it checks the writer from the
//! outside.

use std::collections::HashMap;

mod semantics;
mod tree;

use semantics::{structure, variables};
use tree::{is_bool, is_double, is_int, is_uint, tree, Elem};

#[derive(Clone, Copy)]
pub(super) enum Ty {
    Str,
    Double,
    Int,
    UInt,
    Bool,
    Enum(&'static [&'static str]),
    UIntList,
}

pub(super) struct Checker(pub(super) Vec<String>);

impl Checker {
    /// Attribute names must be in `allowed`, `required` ones present, values of their type.
    pub(super) fn attrs(&mut self, e: &Elem, allowed: &[(&str, Ty)], required: &[&str]) {
        for (k, v) in &e.attrs {
            match allowed.iter().find(|(a, _)| a == k) {
                None => self
                    .0
                    .push(format!("<{}>: attribute {k} is not in the schema", e.name)),
                Some((_, ty)) => {
                    let ok = match ty {
                        Ty::Str => true,
                        Ty::Double => is_double(v),
                        Ty::Int => is_int(v),
                        Ty::UInt => is_uint(v),
                        Ty::Bool => is_bool(v),
                        Ty::Enum(vals) => vals.contains(&v.as_str()),
                        Ty::UIntList => v.split_whitespace().all(is_uint),
                    };
                    if !ok {
                        self.0
                            .push(format!("<{}>: {k}=\"{v}\" is not a valid value", e.name));
                    }
                }
            }
        }
        for r in required {
            if e.attr(r).is_none() {
                self.0
                    .push(format!("<{}>: required attribute {r} missing", e.name));
            }
        }
    }

    /// Children must follow `order` (names with min/max occurrences).
    pub(super) fn sequence(&mut self, e: &Elem, order: &[(&str, usize, usize)]) {
        let mut pos = 0;
        let mut counts = vec![0usize; order.len()];
        for c in &e.children {
            match order[pos..].iter().position(|(n, _, _)| *n == c.name) {
                Some(off) => {
                    pos += off;
                    counts[pos] += 1;
                }
                None => self.0.push(format!(
                    "<{}>: child <{}> not allowed here (schema order: {})",
                    e.name,
                    c.name,
                    order.iter().map(|o| o.0).collect::<Vec<_>>().join(", ")
                )),
            }
        }
        for ((n, lo, hi), k) in order.iter().zip(counts) {
            if k < *lo || k > *hi {
                self.0.push(format!(
                    "<{}>: <{n}> occurs {k} times, schema allows {lo}..{hi}",
                    e.name
                ));
            }
        }
    }
}

pub(super) const UNB: usize = usize::MAX;
pub(super) const CAUSALITY: &[&str] = &[
    "parameter",
    "calculatedParameter",
    "input",
    "output",
    "local",
    "independent",
];
pub(super) const VARIABILITY: &[&str] = &["constant", "fixed", "tunable", "discrete", "continuous"];
pub(super) const INITIAL: &[&str] = &["exact", "approx", "calculated"];

/// `Ok` if `xml` satisfies the fmi2ModelDescription.xsd structure and fmpy's semantic
/// validation rules; otherwise every problem found.
pub fn check_schema(xml: &str) -> Result<(), Vec<String>> {
    let root = tree(xml).map_err(|e| vec![e])?;
    let mut c = Checker(Vec::new());
    if root.name != "fmiModelDescription" {
        return Err(vec![format!("root is <{}>", root.name)]);
    }
    use Ty::*;
    c.attrs(
        &root,
        &[
            ("fmiVersion", Str),
            ("modelName", Str),
            ("guid", Str),
            ("description", Str),
            ("author", Str),
            ("version", Str),
            ("copyright", Str),
            ("license", Str),
            ("generationTool", Str),
            ("generationDateAndTime", Str),
            ("variableNamingConvention", Enum(&["flat", "structured"])),
            ("numberOfEventIndicators", UInt),
        ],
        &["fmiVersion", "modelName", "guid"],
    );
    if root.attr("fmiVersion") != Some("2.0") {
        c.0.push("fmiVersion is not 2.0".into());
    }
    c.sequence(
        &root,
        &[
            ("ModelExchange", 0, 1),
            ("CoSimulation", 0, 1),
            ("UnitDefinitions", 0, 1),
            ("TypeDefinitions", 0, 1),
            ("LogCategories", 0, 1),
            ("DefaultExperiment", 0, 1),
            ("VendorAnnotations", 0, 1),
            ("ModelVariables", 1, 1),
            ("ModelStructure", 1, 1),
        ],
    );
    if root.child("ModelExchange").is_none() && root.child("CoSimulation").is_none() {
        c.0.push("neither ModelExchange nor CoSimulation".into());
    }
    if let Some(cs) = root.child("CoSimulation") {
        let mut allowed = vec![("modelIdentifier", Str), ("maxOutputDerivativeOrder", UInt)];
        for f in [
            "needsExecutionTool",
            "canHandleVariableCommunicationStepSize",
            "canInterpolateInputs",
            "canRunAsynchronuously",
            "canBeInstantiatedOnlyOncePerProcess",
            "canNotUseMemoryManagementFunctions",
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "providesDirectionalDerivative",
        ] {
            allowed.push((f, Bool));
        }
        c.attrs(cs, &allowed, &["modelIdentifier"]);
        c.sequence(cs, &[("SourceFiles", 0, 1)]);
    }
    let mut units: HashMap<String, Vec<String>> = HashMap::new();
    if let Some(ud) = root.child("UnitDefinitions") {
        c.attrs(ud, &[], &[]);
        c.sequence(ud, &[("Unit", 1, UNB)]);
        for u in &ud.children {
            c.attrs(u, &[("name", Str)], &["name"]);
            c.sequence(u, &[("BaseUnit", 0, 1), ("DisplayUnit", 0, UNB)]);
            let mut du_names = Vec::new();
            for ch in &u.children {
                if ch.name == "BaseUnit" {
                    let mut allowed: Vec<(&str, Ty)> =
                        ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]
                            .iter()
                            .map(|n| (*n, Int))
                            .collect();
                    allowed.push(("factor", Double));
                    allowed.push(("offset", Double));
                    c.attrs(ch, &allowed, &[]);
                } else if ch.name == "DisplayUnit" {
                    c.attrs(
                        ch,
                        &[("name", Str), ("factor", Double), ("offset", Double)],
                        &["name"],
                    );
                    du_names.push(ch.attr("name").unwrap_or_default().to_owned());
                }
            }
            units.insert(u.attr("name").unwrap_or_default().to_owned(), du_names);
        }
    }
    if let Some(lc) = root.child("LogCategories") {
        c.sequence(lc, &[("Category", 1, UNB)]);
        for cat in &lc.children {
            c.attrs(cat, &[("name", Str), ("description", Str)], &["name"]);
        }
    }
    if let Some(de) = root.child("DefaultExperiment") {
        c.attrs(
            de,
            &[
                ("startTime", Double),
                ("stopTime", Double),
                ("tolerance", Double),
                ("stepSize", Double),
            ],
            &[],
        );
        c.sequence(de, &[]);
    }
    let empty = Elem::default();
    let mv = root.child("ModelVariables").unwrap_or(&empty);
    c.sequence(mv, &[("ScalarVariable", 1, UNB)]);
    let vars = variables(&mut c, mv, &units);
    if let Some(ms) = root.child("ModelStructure") {
        structure(&mut c, ms, &vars);
    }
    if c.0.is_empty() {
        Ok(())
    } else {
        Err(c.0)
    }
}
