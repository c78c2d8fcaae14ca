//! The `modelDescription.xml` writer (quick-xml). Element order and attribute names follow
//! fmi2ModelDescription.xsd (FMI 2.0.4): `CoSimulation`, `UnitDefinitions`,
//! `LogCategories`, `DefaultExperiment`, `ModelVariables`, `ModelStructure`. The output
//! is deterministic (no timestamp), so the GUID hash of it is stable.

use std::borrow::Cow;
use std::io;

use quick_xml::events::attributes::Attribute;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::name::QName;
use quick_xml::Writer;

use crate::capabilities::CAPABILITIES;
use crate::number;
use crate::table::{Causality, ModelDescription, VarType, Variable};

/// Escape an attribute value: the five XML specials, plus tab/newline/carriage return as
/// character references (a conforming reader would otherwise normalise them to spaces).
pub(crate) fn escape_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    out
}

/// One element's attributes, in insertion order.
#[derive(Default)]
struct Attrs(Vec<(&'static str, String)>);

impl Attrs {
    fn s(mut self, k: &'static str, v: &str) -> Self {
        self.0.push((k, v.to_owned()));
        self
    }
    fn opt_s(self, k: &'static str, v: Option<&str>) -> Self {
        match v {
            Some(v) => self.s(k, v),
            None => self,
        }
    }
    fn b(self, k: &'static str, v: bool) -> Self {
        self.s(k, if v { "true" } else { "false" })
    }
    fn i<T: std::fmt::Display>(self, k: &'static str, v: T) -> Self {
        self.s(k, &v.to_string())
    }
    fn opt_i<T: std::fmt::Display>(self, k: &'static str, v: Option<T>) -> Self {
        match v {
            Some(v) => self.i(k, v),
            None => self,
        }
    }
    /// A Real attribute; omitted if absent or not finite (see [`crate::number`]).
    fn r(self, k: &'static str, v: Option<f64>) -> Self {
        let text = v.and_then(number::real);
        self.opt_s(k, text.as_deref())
    }
}

/// quick-xml writer with indentation, writing into memory.
struct Out(Writer<Vec<u8>>);

impl Out {
    fn tag<'a>(name: &'a str, attrs: &'a Attrs) -> BytesStart<'a> {
        let mut e = BytesStart::new(name);
        for (k, v) in &attrs.0 {
            e.push_attribute(Attribute {
                key: QName(k.as_bytes()),
                value: Cow::Owned(escape_attr(v).into_bytes()),
            });
        }
        e
    }
    fn empty(&mut self, name: &str, attrs: Attrs) -> io::Result<()> {
        self.0.write_event(Event::Empty(Self::tag(name, &attrs)))
    }
    fn start(&mut self, name: &str, attrs: Attrs) -> io::Result<()> {
        self.0.write_event(Event::Start(Self::tag(name, &attrs)))
    }
    fn end(&mut self, name: &str) -> io::Result<()> {
        self.0.write_event(Event::End(BytesEnd::new(name)))
    }
}

/// The `modelDescription.xml` text of `md` with the given `guid` attribute.
pub fn to_xml_with_guid(md: &ModelDescription, guid: &str) -> String {
    to_xml_with_guid_and_date(md, guid, None)
}

/// As [`to_xml_with_guid`], with a `generationDateAndTime` attribute if `date` is given
/// (an `xs:dateTime` such as `2026-12-18T21:40:00Z`). The GUID never covers the date: it
/// identifies the interface the binary implements, which does not change with the time
/// an archive was written.
pub fn to_xml_with_guid_and_date(md: &ModelDescription, guid: &str, date: Option<&str>) -> String {
    match write_document(md, guid, date) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        // Writing into a Vec<u8> cannot fail; keep the FMI boundary panic-free anyway.
        Err(e) => format!("<!-- modelDescription writer failed: {e} -->"),
    }
}

fn write_document(md: &ModelDescription, guid: &str, date: Option<&str>) -> io::Result<Vec<u8>> {
    let mut w = Out(Writer::new_with_indent(Vec::new(), b' ', 2));
    w.0.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    w.start(
        "fmiModelDescription",
        Attrs::default()
            .s("fmiVersion", "2.0")
            .s("modelName", md.model_name)
            .s("guid", guid)
            .s("description", md.description)
            .s("author", md.author)
            .s("version", md.version)
            .opt_s(
                "copyright",
                (!md.copyright.is_empty()).then_some(md.copyright),
            )
            .opt_s("license", (!md.license.is_empty()).then_some(md.license))
            .s("generationTool", md.generation_tool)
            .opt_s("generationDateAndTime", date)
            .s("variableNamingConvention", "flat")
            .s("numberOfEventIndicators", "0"),
    )?;

    let mut cs = Attrs::default().s("modelIdentifier", md.model_identifier);
    for (name, value) in CAPABILITIES.flags() {
        cs = cs.b(name, value);
        if name == "canInterpolateInputs" {
            // Schema order: the one non-boolean attribute comes here.
            cs = cs.i(
                "maxOutputDerivativeOrder",
                CAPABILITIES.max_output_derivative_order,
            );
        }
    }
    w.empty("CoSimulation", cs)?;

    write_units(&mut w, md)?;

    if !md.log_categories.is_empty() {
        w.start("LogCategories", Attrs::default())?;
        for c in &md.log_categories {
            w.empty(
                "Category",
                Attrs::default()
                    .s("name", c.name)
                    .s("description", c.description),
            )?;
        }
        w.end("LogCategories")?;
    }

    let de = &md.default_experiment;
    w.empty(
        "DefaultExperiment",
        Attrs::default()
            .r("startTime", Some(de.start_time))
            .r("stopTime", Some(de.stop_time))
            .r("tolerance", de.tolerance)
            .r("stepSize", Some(de.step_size)),
    )?;

    w.start("ModelVariables", Attrs::default())?;
    for (i, v) in md.variables.iter().enumerate() {
        write_variable(&mut w, i + 1, v)?;
    }
    w.end("ModelVariables")?;

    write_structure(&mut w, md)?;
    w.end("fmiModelDescription")?;
    let mut bytes = w.0.into_inner();
    bytes.push(b'\n');
    Ok(bytes)
}

fn write_units(w: &mut Out, md: &ModelDescription) -> io::Result<()> {
    if md.units.is_empty() {
        return Ok(());
    }
    w.start("UnitDefinitions", Attrs::default())?;
    for u in &md.units {
        w.start("Unit", Attrs::default().s("name", u.name))?;
        let mut base = Attrs::default();
        for (k, e) in [
            ("kg", u.kg),
            ("m", u.m),
            ("s", u.s),
            ("A", u.a),
            ("K", u.k),
            ("mol", u.mol),
            ("cd", u.cd),
            ("rad", u.rad),
        ] {
            if e != 0 {
                base = base.i(k, e);
            }
        }
        w.empty("BaseUnit", base)?;
        for d in &u.display_units {
            w.empty(
                "DisplayUnit",
                Attrs::default()
                    .s("name", d.name)
                    .r("factor", Some(d.factor))
                    .r("offset", Some(d.offset)),
            )?;
        }
        w.end("Unit")?;
    }
    w.end("UnitDefinitions")
}

fn write_variable(w: &mut Out, index: usize, v: &Variable) -> io::Result<()> {
    w.0.write_event(Event::Comment(quick_xml::events::BytesText::from_escaped(
        format!(" index {index} "),
    )))?;
    w.start(
        "ScalarVariable",
        Attrs::default()
            .s("name", v.name)
            .i("valueReference", v.value_reference)
            .s("description", v.description)
            .s("causality", v.causality.as_str())
            .s("variability", v.variability.as_str())
            .opt_s("initial", v.initial.map(|i| i.as_str())),
    )?;
    let (name, attrs) = match &v.var_type {
        VarType::Real {
            start,
            min,
            max,
            unit,
            display_unit,
        } => (
            "Real",
            Attrs::default()
                .opt_s("unit", *unit)
                .opt_s("displayUnit", *display_unit)
                .r("min", *min)
                .r("max", *max)
                .r("start", *start),
        ),
        VarType::Integer { start, min, max } => (
            "Integer",
            Attrs::default()
                .opt_i("min", *min)
                .opt_i("max", *max)
                .opt_i("start", *start),
        ),
        VarType::Boolean { start } => (
            "Boolean",
            Attrs::default().opt_s("start", start.map(|b| if b { "true" } else { "false" })),
        ),
    };
    w.empty(name, attrs)?;
    w.end("ScalarVariable")
}

/// 1-based `ModelVariables` indices of the outputs, in variable order.
pub fn output_indices(md: &ModelDescription) -> Vec<u32> {
    indices(md, |v| v.causality == Causality::Output)
}

/// 1-based indices of `ModelStructure/InitialUnknowns` (see
/// [`Variable::is_initial_unknown`]), ascending as the standard requires.
pub fn initial_unknown_indices(md: &ModelDescription) -> Vec<u32> {
    indices(md, Variable::is_initial_unknown)
}

fn indices(md: &ModelDescription, keep: impl Fn(&Variable) -> bool) -> Vec<u32> {
    md.variables
        .iter()
        .enumerate()
        .filter(|(_, v)| keep(v))
        .map(|(i, _)| (i + 1) as u32)
        .collect()
}

/// The 1-based indices of the variables named in `names`, ascending and without repeats, as
/// the `dependencies` attribute lists them. `None` if `names` is `None` or names a variable the
/// table does not have: the attribute is then left out, the conservative "depends on every
/// known" ([`crate::validate`] reports the unknown name).
pub fn dependency_indices(md: &ModelDescription, names: Option<&[&str]>) -> Option<Vec<u32>> {
    let mut out = Vec::new();
    for name in names? {
        let i = md.variables.iter().position(|v| v.name == *name)?;
        out.push((i + 1) as u32);
    }
    out.sort_unstable();
    out.dedup();
    Some(out)
}

/// `ModelStructure/Outputs`: (index, dependencies) of every output, in variable order.
pub fn output_unknowns(md: &ModelDescription) -> Vec<(u32, Option<Vec<u32>>)> {
    output_indices(md)
        .into_iter()
        .map(|i| {
            let v = &md.variables[i as usize - 1];
            (i, dependency_indices(md, v.dependencies.output.as_deref()))
        })
        .collect()
}

/// `ModelStructure/InitialUnknowns`: (index, dependencies) of every initial unknown, ascending.
pub fn initial_unknowns(md: &ModelDescription) -> Vec<(u32, Option<Vec<u32>>)> {
    initial_unknown_indices(md)
        .into_iter()
        .map(|i| {
            let v = &md.variables[i as usize - 1];
            (i, dependency_indices(md, v.dependencies.initial.as_deref()))
        })
        .collect()
}

/// The `dependencies` attribute text: indices separated by single spaces ("" for none).
pub(crate) fn dependency_text(deps: &[u32]) -> String {
    deps.iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

fn write_structure(w: &mut Out, md: &ModelDescription) -> io::Result<()> {
    let outputs = output_unknowns(md);
    let initial = initial_unknowns(md);
    if outputs.is_empty() && initial.is_empty() {
        return w.empty("ModelStructure", Attrs::default());
    }
    w.start("ModelStructure", Attrs::default())?;
    // `dependencies` as the table declares it; absent where undeclared (then an importer must
    // assume the unknown depends on every known). No `dependenciesKind`: "dependent" applies.
    for (list, name) in [(&outputs, "Outputs"), (&initial, "InitialUnknowns")] {
        if list.is_empty() {
            continue;
        }
        w.start(name, Attrs::default())?;
        for (i, deps) in list {
            let text = deps.as_deref().map(dependency_text);
            w.empty(
                "Unknown",
                Attrs::default()
                    .i("index", i)
                    .opt_s("dependencies", text.as_deref()),
            )?;
        }
        w.end(name)?;
    }
    w.end("ModelStructure")
}
