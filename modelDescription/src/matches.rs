//! [`ModelDescriptionDoc::matches`]: compare a parsed document with the Rust table it
//! should have been written from, and list every difference.

use crate::capabilities::CAPABILITIES;
use crate::doc::{ModelDescriptionDoc, VariableDoc};
use crate::guid::guid;
use crate::number::{parse_bool, parse_real};
use crate::rules::default_initial;
use crate::table::{Causality, Initial, ModelDescription, VarType, Variability, Variable};
use crate::write::{initial_unknown_indices, initial_unknowns, output_indices, output_unknowns};

/// Collects "what: document has X, table has Y" lines.
struct Diff(Vec<String>);

impl Diff {
    fn eq<T: PartialEq + std::fmt::Debug>(&mut self, what: &str, doc: T, table: T) {
        if doc != table {
            self.0
                .push(format!("{what}: document has {doc:?}, table has {table:?}"));
        }
    }
}

/// Bit-exact comparison of an optional Real (the writer omits non-finite values).
fn real_eq(d: &mut Diff, what: &str, doc: &Option<String>, table: Option<f64>) {
    let table = table.filter(|x| x.is_finite());
    match (doc.as_deref().map(parse_real), table) {
        (None, None) => {}
        (Some(Some(a)), Some(b)) if a.to_bits() == b.to_bits() => {}
        (got, _) => d.0.push(format!(
            "{what}: document has {:?} (= {got:?}), table has {table:?}",
            doc.as_deref()
        )),
    }
}

fn int_eq(d: &mut Diff, what: &str, doc: &Option<String>, table: Option<i32>) {
    let got = doc.as_deref().map(|s| s.trim().parse::<i32>().ok());
    if got != table.map(Some) {
        d.0.push(format!(
            "{what}: document has {:?}, table has {table:?}",
            doc.as_deref()
        ));
    }
}

impl ModelDescriptionDoc {
    /// `Ok` if this document is exactly what [`crate::to_xml`] writes for `md` (semantically:
    /// defaults applied, numbers compared bit for bit), otherwise every difference found.
    pub fn matches(&self, md: &ModelDescription) -> Result<(), Vec<String>> {
        let mut d = Diff(Vec::new());
        d.eq("fmiVersion", self.fmi_version.as_str(), "2.0");
        d.eq("modelName", self.model_name.as_str(), md.model_name);
        d.eq("guid", self.guid.clone(), guid(md));
        d.eq(
            "description",
            self.description.as_deref(),
            Some(md.description),
        );
        d.eq("author", self.author.as_deref(), Some(md.author));
        d.eq("version", self.version.as_deref(), Some(md.version));
        let non_empty = |s: &'static str| (!s.is_empty()).then_some(s);
        d.eq(
            "copyright",
            self.copyright.as_deref(),
            non_empty(md.copyright),
        );
        d.eq("license", self.license.as_deref(), non_empty(md.license));
        d.eq(
            "generationTool",
            self.generation_tool.as_deref(),
            Some(md.generation_tool),
        );
        d.eq(
            "variableNamingConvention",
            self.variable_naming_convention.as_deref(),
            Some("flat"),
        );
        d.eq(
            "numberOfEventIndicators",
            self.number_of_event_indicators.as_deref(),
            Some("0"),
        );
        d.eq("ModelExchange present", self.model_exchange, false);
        match &self.co_simulation {
            None => d.0.push("no CoSimulation element".into()),
            Some(cs) => {
                d.eq(
                    "CoSimulation@modelIdentifier",
                    cs.model_identifier.as_str(),
                    md.model_identifier,
                );
                d.eq("CoSimulation capabilities", cs.capabilities, CAPABILITIES);
            }
        }
        self.units_match(md, &mut d);
        d.eq(
            "LogCategories",
            self.log_categories
                .iter()
                .map(|c| (c.name.as_str(), c.description.as_deref()))
                .collect::<Vec<_>>(),
            md.log_categories
                .iter()
                .map(|c| (c.name, Some(c.description)))
                .collect(),
        );
        match &self.default_experiment {
            None => d.0.push("no DefaultExperiment element".into()),
            Some(de) => {
                let t = &md.default_experiment;
                let f = |x: Option<f64>| x.map(|x| x.to_bits());
                let fin = |x: f64| Some(x).filter(|x| x.is_finite());
                d.eq("startTime", f(de.start_time), f(fin(t.start_time)));
                d.eq("stopTime", f(de.stop_time), f(fin(t.stop_time)));
                d.eq("tolerance", f(de.tolerance), f(t.tolerance.and_then(fin)));
                d.eq("stepSize", f(de.step_size), f(fin(t.step_size)));
            }
        }
        d.eq(
            "number of ScalarVariables",
            self.variables.len(),
            md.variables.len(),
        );
        for (i, (dv, tv)) in self.variables.iter().zip(&md.variables).enumerate() {
            variable_match(&mut d, i + 1, dv, tv);
        }
        d.eq(
            "ModelStructure/Outputs",
            self.outputs.clone(),
            output_indices(md),
        );
        d.eq(
            "ModelStructure/Derivatives",
            self.derivatives.clone(),
            vec![],
        );
        d.eq(
            "ModelStructure/InitialUnknowns",
            self.initial_unknowns.clone(),
            initial_unknown_indices(md),
        );
        let want = |list: Vec<(u32, Option<Vec<u32>>)>| -> Vec<Option<Vec<u32>>> {
            list.into_iter().map(|(_, deps)| deps).collect()
        };
        d.eq(
            "ModelStructure/Outputs dependencies",
            self.output_dependencies.clone(),
            want(output_unknowns(md)),
        );
        d.eq(
            "ModelStructure/InitialUnknowns dependencies",
            self.initial_unknown_dependencies.clone(),
            want(initial_unknowns(md)),
        );
        if d.0.is_empty() {
            Ok(())
        } else {
            Err(d.0)
        }
    }

    fn units_match(&self, md: &ModelDescription, d: &mut Diff) {
        d.eq("number of Units", self.units.len(), md.units.len());
        for (du, tu) in self.units.iter().zip(&md.units) {
            let w = format!("Unit \"{}\"", tu.name);
            d.eq(&format!("{w} name"), du.name.as_str(), tu.name);
            d.eq(&format!("{w} has BaseUnit"), du.has_base_unit, true);
            d.eq(
                &format!("{w} BaseUnit exponents kg m s A K mol cd rad"),
                du.exponents,
                [tu.kg, tu.m, tu.s, tu.a, tu.k, tu.mol, tu.cd, tu.rad],
            );
            d.eq(
                &format!("{w} BaseUnit factor, offset"),
                (du.base_factor, du.base_offset),
                (1.0, 0.0),
            );
            d.eq(
                &format!("{w} DisplayUnits"),
                du.display_units
                    .iter()
                    .map(|x| (x.name.as_str(), x.factor.to_bits(), x.offset.to_bits()))
                    .collect::<Vec<_>>(),
                tu.display_units
                    .iter()
                    .map(|x| (x.name, x.factor.to_bits(), x.offset.to_bits()))
                    .collect(),
            );
        }
    }
}

fn variable_match(d: &mut Diff, index: usize, dv: &VariableDoc, tv: &Variable) {
    let w = format!("variable {index} \"{}\"", tv.name);
    d.eq(&format!("{w} name"), dv.name.as_str(), tv.name);
    d.eq(
        &format!("{w} valueReference"),
        dv.value_reference,
        tv.value_reference,
    );
    d.eq(
        &format!("{w} description"),
        dv.description.as_deref(),
        Some(tv.description),
    );
    let causality = Causality::from_xml(dv.causality.as_deref().unwrap_or("local"));
    let variability = Variability::from_xml(dv.variability.as_deref().unwrap_or("continuous"));
    d.eq(&format!("{w} causality"), causality, Some(tv.causality));
    d.eq(
        &format!("{w} variability"),
        variability,
        Some(tv.variability),
    );
    let initial: Option<Option<Initial>> = match &dv.initial {
        Some(s) => Some(Initial::from_xml(s)),
        None => causality
            .zip(variability)
            .map(|(c, v)| default_initial(c, v)),
    };
    d.eq(
        &format!("{w} initial (defaults applied)"),
        initial,
        Some(tv.effective_initial()),
    );
    d.eq(
        &format!("{w} type"),
        dv.type_name.as_str(),
        tv.var_type.type_name(),
    );
    match &tv.var_type {
        VarType::Real {
            start,
            min,
            max,
            unit,
            display_unit,
        } => {
            real_eq(d, &format!("{w} start"), &dv.start, *start);
            real_eq(d, &format!("{w} min"), &dv.min, *min);
            real_eq(d, &format!("{w} max"), &dv.max, *max);
            d.eq(&format!("{w} unit"), dv.unit.as_deref(), *unit);
            d.eq(
                &format!("{w} displayUnit"),
                dv.display_unit.as_deref(),
                *display_unit,
            );
        }
        VarType::Integer { start, min, max } => {
            int_eq(d, &format!("{w} start"), &dv.start, *start);
            int_eq(d, &format!("{w} min"), &dv.min, *min);
            int_eq(d, &format!("{w} max"), &dv.max, *max);
        }
        VarType::Boolean { start } => {
            let got = dv.start.as_deref().map(parse_bool);
            d.eq(&format!("{w} start"), got, start.map(Some));
        }
    }
    if !matches!(tv.var_type, VarType::Real { .. }) {
        d.eq(&format!("{w} unit"), dv.unit.as_deref(), None);
        d.eq(
            &format!("{w} displayUnit"),
            dv.display_unit.as_deref(),
            None,
        );
    }
    if matches!(tv.var_type, VarType::Boolean { .. }) {
        d.eq(&format!("{w} min"), dv.min.as_deref(), None);
        d.eq(&format!("{w} max"), dv.max.as_deref(), None);
    }
    d.eq(
        &format!("{w} unexpected attributes"),
        dv.other_attributes.clone(),
        vec![],
    );
}
