//! The `modelDescription.xml` reader (quick-xml events). Well-formedness is checked by
//! quick-xml (matching end tags, unique attributes) plus an explicit check for unclosed
//! elements; FMI structure errors (missing required attributes, non-numeric values, a
//! `ScalarVariable` without exactly one type element) are reported as errors. Elements
//! this project does not write (TypeDefinitions, annotations, ...) are skipped.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::capabilities::CoSimulationCapabilities;
use crate::doc::*;
use crate::number::{parse_bool, parse_real};

const TYPE_ELEMENTS: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

/// Parse `xml` into an owned [`ModelDescriptionDoc`].
pub fn parse(xml: &str) -> Result<ModelDescriptionDoc, String> {
    let xml = xml.strip_prefix('\u{feff}').unwrap_or(xml);
    let mut reader = Reader::from_str(xml);
    reader.config_mut().trim_text(true);
    let mut doc = ModelDescriptionDoc::default();
    let mut stack: Vec<String> = Vec::new();
    let mut saw_root = false;
    // Number of type elements seen in the current ScalarVariable.
    let mut type_elements = 0usize;
    loop {
        let pos = reader.buffer_position();
        let ev = reader
            .read_event()
            .map_err(|e| format!("XML error at byte {pos}: {e}"))?;
        match ev {
            Event::Start(e) => {
                let name = elem_name(&e)?;
                handle_element(
                    &mut doc,
                    &stack,
                    &name,
                    &e,
                    &mut saw_root,
                    &mut type_elements,
                )
                .map_err(|m| format!("<{name}> at byte {pos}: {m}"))?;
                stack.push(name);
            }
            Event::Empty(e) => {
                let name = elem_name(&e)?;
                handle_element(
                    &mut doc,
                    &stack,
                    &name,
                    &e,
                    &mut saw_root,
                    &mut type_elements,
                )
                .map_err(|m| format!("<{name}> at byte {pos}: {m}"))?;
                stack.push(name.clone());
                close_element(&doc, &stack, type_elements)?;
                stack.pop();
            }
            Event::End(_) => {
                close_element(&doc, &stack, type_elements)?;
                stack.pop();
            }
            Event::Text(t) => {
                let text = t.unescape().map_err(|e| format!("XML error: {e}"))?;
                if stack.is_empty() && !text.trim().is_empty() {
                    return Err("text outside the root element".into());
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(format!("unexpected end of document inside <{open}>"));
    }
    if !saw_root {
        return Err("no <fmiModelDescription> root element".into());
    }
    Ok(doc)
}

fn elem_name(e: &BytesStart) -> Result<String, String> {
    std::str::from_utf8(e.name().as_ref())
        .map(str::to_owned)
        .map_err(|err| format!("element name is not UTF-8: {err}"))
}

/// The attributes of `e` as owned (name, unescaped value) pairs.
fn attributes(e: &BytesStart) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| format!("bad attribute: {err}"))?;
        let key = std::str::from_utf8(a.key.as_ref())
            .map_err(|err| format!("attribute name is not UTF-8: {err}"))?
            .to_owned();
        let value = a
            .unescape_value()
            .map_err(|err| format!("attribute {key}: {err}"))?
            .into_owned();
        out.push((key, value));
    }
    Ok(out)
}

fn real_attr(key: &str, value: &str) -> Result<f64, String> {
    parse_real(value).ok_or_else(|| format!("attribute {key}=\"{value}\" is not an xs:double"))
}

fn int_attr<T: std::str::FromStr>(key: &str, value: &str) -> Result<T, String> {
    value
        .trim()
        .parse()
        .map_err(|_| format!("attribute {key}=\"{value}\" is not an integer"))
}

fn required(attrs: &[(String, String)], key: &str) -> Result<String, String> {
    attrs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.clone())
        .ok_or_else(|| format!("missing required attribute {key}"))
}

fn optional(attrs: &[(String, String)], key: &str) -> Option<String> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
}

fn handle_element(
    doc: &mut ModelDescriptionDoc,
    stack: &[String],
    name: &str,
    e: &BytesStart,
    saw_root: &mut bool,
    type_elements: &mut usize,
) -> Result<(), String> {
    let path: Vec<&str> = stack.iter().map(String::as_str).collect();
    match (path.as_slice(), name) {
        ([], "fmiModelDescription") => {
            if *saw_root {
                return Err("second root element".into());
            }
            *saw_root = true;
            let a = attributes(e)?;
            doc.fmi_version = required(&a, "fmiVersion")?;
            doc.model_name = required(&a, "modelName")?;
            doc.guid = required(&a, "guid")?;
            doc.description = optional(&a, "description");
            doc.author = optional(&a, "author");
            doc.version = optional(&a, "version");
            doc.copyright = optional(&a, "copyright");
            doc.license = optional(&a, "license");
            doc.generation_tool = optional(&a, "generationTool");
            doc.generation_date_and_time = optional(&a, "generationDateAndTime");
            doc.variable_naming_convention = optional(&a, "variableNamingConvention");
            doc.number_of_event_indicators = optional(&a, "numberOfEventIndicators");
        }
        ([], other) => {
            return Err(format!(
                "root element must be fmiModelDescription, not {other}"
            ))
        }
        (["fmiModelDescription"], child) => {
            doc.element_order.push(child.to_owned());
            match child {
                "ModelExchange" => doc.model_exchange = true,
                "CoSimulation" => doc.co_simulation = Some(co_simulation(e)?),
                "DefaultExperiment" => {
                    let mut de = DefaultExperimentDoc::default();
                    for (k, v) in attributes(e)? {
                        let x = Some(real_attr(&k, &v)?);
                        match k.as_str() {
                            "startTime" => de.start_time = x,
                            "stopTime" => de.stop_time = x,
                            "tolerance" => de.tolerance = x,
                            "stepSize" => de.step_size = x,
                            _ => return Err(format!("unknown attribute {k}")),
                        }
                    }
                    doc.default_experiment = Some(de);
                }
                _ => {}
            }
        }
        ([_, "UnitDefinitions"], "Unit") => doc.units.push(UnitDoc {
            name: required(&attributes(e)?, "name")?,
            base_factor: 1.0,
            ..UnitDoc::default()
        }),
        ([_, "UnitDefinitions", "Unit"], "BaseUnit") => {
            let unit = doc.units.last_mut().ok_or("BaseUnit outside Unit")?;
            unit.has_base_unit = true;
            for (k, v) in attributes(e)? {
                let slot = match k.as_str() {
                    "kg" => 0,
                    "m" => 1,
                    "s" => 2,
                    "A" => 3,
                    "K" => 4,
                    "mol" => 5,
                    "cd" => 6,
                    "rad" => 7,
                    "factor" => {
                        unit.base_factor = real_attr(&k, &v)?;
                        continue;
                    }
                    "offset" => {
                        unit.base_offset = real_attr(&k, &v)?;
                        continue;
                    }
                    _ => return Err(format!("unknown attribute {k}")),
                };
                unit.exponents[slot] = int_attr(&k, &v)?;
            }
        }
        ([_, "UnitDefinitions", "Unit"], "DisplayUnit") => {
            let a = attributes(e)?;
            let unit = doc.units.last_mut().ok_or("DisplayUnit outside Unit")?;
            unit.display_units.push(DisplayUnitDoc {
                name: required(&a, "name")?,
                factor: match optional(&a, "factor") {
                    Some(v) => real_attr("factor", &v)?,
                    None => 1.0,
                },
                offset: match optional(&a, "offset") {
                    Some(v) => real_attr("offset", &v)?,
                    None => 0.0,
                },
            });
        }
        ([_, "LogCategories"], "Category") => {
            let a = attributes(e)?;
            doc.log_categories.push(LogCategoryDoc {
                name: required(&a, "name")?,
                description: optional(&a, "description"),
            });
        }
        ([_, "ModelVariables"], "ScalarVariable") => {
            *type_elements = 0;
            let a = attributes(e)?;
            required(&a, "name")?;
            required(&a, "valueReference")?;
            let mut v = VariableDoc::default();
            for (k, val) in a {
                match k.as_str() {
                    "name" => v.name = val,
                    "valueReference" => v.value_reference = int_attr(&k, &val)?,
                    "description" => v.description = Some(val),
                    "causality" => v.causality = Some(val),
                    "variability" => v.variability = Some(val),
                    "initial" => v.initial = Some(val),
                    _ => v.other_attributes.push(format!("ScalarVariable@{k}={val}")),
                }
            }
            doc.variables.push(v);
        }
        ([_, "ModelVariables", "ScalarVariable"], t) if TYPE_ELEMENTS.contains(&t) => {
            *type_elements += 1;
            let v = doc
                .variables
                .last_mut()
                .ok_or("type element outside ScalarVariable")?;
            v.type_name = t.to_owned();
            for (k, val) in attributes(e)? {
                match k.as_str() {
                    "start" => v.start = Some(val),
                    "min" => v.min = Some(val),
                    "max" => v.max = Some(val),
                    "unit" => v.unit = Some(val),
                    "displayUnit" => v.display_unit = Some(val),
                    _ => v.other_attributes.push(format!("{t}@{k}={val}")),
                }
            }
        }
        ([_, "ModelStructure", list], "Unknown") => {
            let attrs = attributes(e)?;
            let index: u32 = int_attr("index", &required(&attrs, "index")?)?;
            let deps = optional(&attrs, "dependencies")
                .map(|text| {
                    text.split_whitespace()
                        .map(|d| int_attr::<u32>("dependencies", d))
                        .collect::<Result<Vec<u32>, String>>()
                })
                .transpose()?;
            match *list {
                "Outputs" => {
                    doc.outputs.push(index);
                    doc.output_dependencies.push(deps);
                }
                "Derivatives" => doc.derivatives.push(index),
                "InitialUnknowns" => {
                    doc.initial_unknowns.push(index);
                    doc.initial_unknown_dependencies.push(deps);
                }
                other => return Err(format!("Unknown inside {other}")),
            }
        }
        _ => {}
    }
    Ok(())
}

/// Checks when an element closes; `stack` still contains it.
fn close_element(
    doc: &ModelDescriptionDoc,
    stack: &[String],
    type_elements: usize,
) -> Result<(), String> {
    let path: Vec<&str> = stack.iter().map(String::as_str).collect();
    if let [_, "ModelVariables", "ScalarVariable"] = path.as_slice() {
        if type_elements != 1 {
            let name = doc.variables.last().map(|v| v.name.as_str()).unwrap_or("?");
            return Err(format!(
                "ScalarVariable \"{name}\" has {type_elements} type elements, expected 1"
            ));
        }
    }
    Ok(())
}

fn co_simulation(e: &BytesStart) -> Result<CoSimulationDoc, String> {
    let a = attributes(e)?;
    let mut caps = CoSimulationCapabilities::SCHEMA_DEFAULT;
    for (k, v) in &a {
        match k.as_str() {
            "modelIdentifier" => {}
            "maxOutputDerivativeOrder" => caps.max_output_derivative_order = int_attr(k, v)?,
            _ => {
                let b = parse_bool(v).ok_or_else(|| format!("{k}=\"{v}\" is not xs:boolean"))?;
                if !caps.set_flag(k, b) {
                    return Err(format!("unknown attribute {k}"));
                }
            }
        }
    }
    Ok(CoSimulationDoc {
        model_identifier: required(&a, "modelIdentifier")?,
        capabilities: caps,
    })
}
