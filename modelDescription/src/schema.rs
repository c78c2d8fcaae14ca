//! [`check_schema`]: an independent check of a `modelDescription.xml` text against the
//! structure of fmi2ModelDescription.xsd (FMI 2.0.4: element order and cardinality,
//! allowed attribute names, required attributes, enumeration values and the lexical
//! form of xs:double/xs:int/xs:unsignedInt/xs:boolean) and against the semantic rules
//! that `fmpy.validation.validate_fmu` applies (ModelStructure completeness, required
//! start values, causality/variability combinations, units). It works on a generic
//! element tree, not on [`crate::parse`] or the table, so it checks the writer from the
//! outside.

use std::collections::{BTreeSet, HashMap};

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// A generic XML element.
#[derive(Debug, Default)]
struct Elem {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Elem>,
}

impl Elem {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(a, _)| a == k)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, n: &str) -> Option<&Elem> {
        self.children.iter().find(|c| c.name == n)
    }
}

fn start_elem(e: &BytesStart) -> Result<Elem, String> {
    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|x| format!("<{name}>: {x}"))?;
        let k = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let v = a
            .unescape_value()
            .map_err(|x| format!("<{name}> {k}: {x}"))?
            .into_owned();
        attrs.push((k, v));
    }
    Ok(Elem {
        name,
        attrs,
        children: Vec::new(),
    })
}

fn tree(xml: &str) -> Result<Elem, String> {
    let mut r = Reader::from_str(xml);
    r.config_mut().trim_text(true);
    let mut stack: Vec<Elem> = vec![Elem::default()];
    loop {
        match r
            .read_event()
            .map_err(|e| format!("not well formed: {e}"))?
        {
            Event::Start(e) => stack.push(start_elem(&e)?),
            Event::Empty(e) => {
                let el = start_elem(&e)?;
                stack.last_mut().ok_or("internal")?.children.push(el);
            }
            Event::End(_) => {
                let el = stack.pop().ok_or("internal")?;
                stack
                    .last_mut()
                    .ok_or("unbalanced end tag")?
                    .children
                    .push(el);
            }
            Event::Text(t) if !t.unescape().map_err(|e| e.to_string())?.trim().is_empty() => {
                return Err("unexpected character data".into());
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let mut doc = stack.pop().ok_or("internal")?;
    if !stack.is_empty() {
        return Err("not well formed: unclosed element".into());
    }
    if doc.children.len() != 1 {
        return Err(format!("{} root elements", doc.children.len()));
    }
    doc.children.pop().ok_or_else(|| "no root".into())
}

fn is_double(s: &str) -> bool {
    // xs:double: (+|-)?(digits(.digits?)?|.digits)([eE](+|-)?digits)? | INF | -INF | NaN.
    if matches!(s, "INF" | "-INF" | "+INF" | "NaN") {
        return true;
    }
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let d0 = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    let mut digits = i - d0;
    if i < b.len() && b[i] == b'.' {
        i += 1;
        let f0 = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        digits += i - f0;
    }
    if digits == 0 {
        return false;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
            i += 1;
        }
        let e0 = i;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        if i == e0 {
            return false;
        }
    }
    i == b.len()
}

fn is_int(s: &str) -> bool {
    s.parse::<i32>().is_ok() && !s.starts_with('+')
}

fn is_uint(s: &str) -> bool {
    s.parse::<u32>().is_ok() && !s.starts_with('+')
}

fn is_bool(s: &str) -> bool {
    matches!(s, "true" | "false" | "1" | "0")
}

#[derive(Clone, Copy)]
enum Ty {
    Str,
    Double,
    Int,
    UInt,
    Bool,
    Enum(&'static [&'static str]),
    UIntList,
}

struct Checker(Vec<String>);

impl Checker {
    /// Attribute names must be in `allowed`, `required` ones present, values of their type.
    fn attrs(&mut self, e: &Elem, allowed: &[(&str, Ty)], required: &[&str]) {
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
    fn sequence(&mut self, e: &Elem, order: &[(&str, usize, usize)]) {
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

const UNB: usize = usize::MAX;
const CAUSALITY: &[&str] = &[
    "parameter",
    "calculatedParameter",
    "input",
    "output",
    "local",
    "independent",
];
const VARIABILITY: &[&str] = &["constant", "fixed", "tunable", "discrete", "continuous"];
const INITIAL: &[&str] = &["exact", "approx", "calculated"];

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

/// What the fmpy rules need of one variable (defaults applied as fmpy does).
struct Var {
    name: String,
    causality: String,
    initial: Option<String>,
}

fn variables(c: &mut Checker, mv: &Elem, units: &HashMap<String, Vec<String>>) -> Vec<Var> {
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

fn structure(c: &mut Checker, ms: &Elem, vars: &[Var]) {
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
