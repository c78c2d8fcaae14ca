//! The part of `modelDescription.xml` the fuzzer needs: GUID, model identifier, log
//! categories and every ScalarVariable (value reference, type, causality, variability,
//! min/max/start). Parsed with quick-xml, independently of the project's own reader.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// The FMI 2.0 base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// One ScalarVariable.
#[derive(Debug, Clone)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    pub causality: String,
    pub variability: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub start: Option<f64>,
}

impl Var {
    /// May it be set in `state` (FMI 2.0 sec. 4.2.4 as the layer documents it)?
    pub fn settable(&self, state: crate::exec::St) -> bool {
        use crate::exec::St;
        if self.variability == "constant" {
            return false;
        }
        match self.causality.as_str() {
            "input" => true,
            "parameter" => {
                self.variability == "tunable" || matches!(state, St::Instantiated | St::Init)
            }
            _ => false,
        }
    }
}

/// The parsed description.
#[derive(Debug, Clone)]
pub struct Md {
    pub guid: String,
    pub model_identifier: String,
    pub categories: Vec<String>,
    pub vars: Vec<Var>,
}

fn attr(e: &BytesStart, key: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key.as_bytes())
        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
}

fn num(e: &BytesStart, key: &str) -> Option<f64> {
    attr(e, key).and_then(|v| match v.as_str() {
        "true" => Some(1.0),
        "false" => Some(0.0),
        s => s.parse().ok(),
    })
}

impl Md {
    pub fn parse(xml: &str) -> Result<Md, String> {
        let mut r = Reader::from_str(xml);
        let mut md = Md {
            guid: String::new(),
            model_identifier: String::new(),
            categories: Vec::new(),
            vars: Vec::new(),
        };
        let mut current: Option<Var> = None;
        loop {
            let ev = r
                .read_event()
                .map_err(|e| format!("modelDescription.xml: {e}"))?;
            match ev {
                Event::Eof => break,
                Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                    b"fmiModelDescription" => md.guid = attr(&e, "guid").unwrap_or_default(),
                    b"CoSimulation" => {
                        md.model_identifier = attr(&e, "modelIdentifier").unwrap_or_default()
                    }
                    b"Category" => md.categories.extend(attr(&e, "name")),
                    b"ScalarVariable" => {
                        current = Some(Var {
                            name: attr(&e, "name").unwrap_or_default(),
                            vr: attr(&e, "valueReference")
                                .and_then(|v| v.parse().ok())
                                .ok_or("ScalarVariable without valueReference")?,
                            kind: Kind::Real,
                            causality: attr(&e, "causality").unwrap_or("local".into()),
                            variability: attr(&e, "variability").unwrap_or("continuous".into()),
                            min: None,
                            max: None,
                            start: None,
                        })
                    }
                    t @ (b"Real" | b"Integer" | b"Boolean" | b"String" | b"Enumeration") => {
                        if let Some(v) = current.as_mut() {
                            v.kind = match t {
                                b"Real" => Kind::Real,
                                b"Boolean" => Kind::Boolean,
                                b"String" => Kind::String,
                                _ => Kind::Integer,
                            };
                            v.min = num(&e, "min");
                            v.max = num(&e, "max");
                            v.start = num(&e, "start");
                        }
                    }
                    _ => {}
                },
                Event::End(e) if e.name().as_ref() == b"ScalarVariable" => {
                    md.vars.extend(current.take())
                }
                _ => {}
            }
        }
        if md.guid.is_empty() || md.model_identifier.is_empty() || md.vars.is_empty() {
            return Err(
                "modelDescription.xml: no guid, CoSimulation modelIdentifier or variables".into(),
            );
        }
        Ok(md)
    }

    /// The variables of one type.
    pub fn of(&self, kind: Kind) -> impl Iterator<Item = &Var> {
        self.vars.iter().filter(move |v| v.kind == kind)
    }

    /// The variable with this type and value reference.
    pub fn typed(&self, vr: u32, kind: Kind) -> Option<&Var> {
        self.vars.iter().find(|v| v.vr == vr && v.kind == kind)
    }
}
