//! The GUID is a hash of the document: stable for the same table, different for any
//! change, embedded by `to_xml`.

use std::collections::HashSet;

use model_description::example::example;
use model_description::*;
use sha2::{Digest, Sha256};

fn is_guid_format(g: &str) -> bool {
    let b = g.as_bytes();
    b.len() == 38
        && b[0] == b'{'
        && b[37] == b'}'
        && g[1..37].char_indices().all(|(i, c)| {
            if [8, 13, 18, 23].contains(&i) {
                c == '-'
            } else {
                c.is_ascii_hexdigit() && !c.is_ascii_uppercase()
            }
        })
}

#[test]
fn guid_is_sha256_of_document_without_guid() {
    let md = example();
    let g = guid(&md);
    assert!(is_guid_format(&g), "{g}");
    // Independent recomputation: the document with guid="" hashed here.
    let xml = to_xml(&md);
    let blank = xml.replacen(&format!("guid=\"{g}\""), "guid=\"\"", 1);
    assert_eq!(blank, to_xml_with_guid(&md, ""));
    let digest = Sha256::digest(blank.as_bytes());
    let hex: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    assert_eq!(g.replace(['{', '}', '-'], ""), hex);
    assert_eq!(parse(&xml).unwrap().guid, g);
}

#[test]
fn guid_is_stable() {
    let a = guid(&example());
    let b = guid(&example());
    assert_eq!(a, b);
    assert_eq!(to_xml(&example()), to_xml(&example()));
}

#[test]
fn guid_changes_with_any_change() {
    type Edit = fn(&mut ModelDescription);
    let edits: Vec<(&str, Edit)> = vec![
        ("model name", |m| m.model_name = "Example2"),
        ("identifier", |m| m.model_identifier = "Example2"),
        ("description", |m| m.description = "other"),
        ("author", |m| m.author = "someone"),
        ("version", |m| m.version = "0.1.1"),
        ("generation tool", |m| m.generation_tool = "x"),
        ("copyright", |m| m.copyright = "Copyright (c) someone else"),
        ("license", |m| m.license = "Apache-2.0"),
        ("unit exponent", |m| m.units[1].s = -2),
        ("display unit factor", |m| {
            m.units[0].display_units[0].factor = 57.3
        }),
        ("display unit offset", |m| {
            m.units[7].display_units[0].offset = -273.0
        }),
        ("log category", |m| m.log_categories[0].description = "errs"),
        ("stop time", |m| m.default_experiment.stop_time = 16.0),
        ("step size", |m| m.default_experiment.step_size = 0.02),
        ("tolerance", |m| m.default_experiment.tolerance = None),
        ("variable name", |m| m.variables[1].name = "steer2"),
        ("value reference", |m| m.variables[1].value_reference = 99),
        ("variable description", |m| m.variables[1].description = "x"),
        ("causality", |m| {
            m.variables[4].causality = Causality::Local;
        }),
        ("variability", |m| {
            m.variables[12].variability = Variability::Fixed
        }),
        ("initial", |m| {
            m.variables[4].initial = Some(Initial::Approx)
        }),
        ("start value in last bit", |m| {
            if let VarType::Real { start, .. } = &mut m.variables[10].var_type {
                *start = Some(f64::from_bits(8000f64.to_bits() + 1));
            }
        }),
        ("min", |m| {
            if let VarType::Real { min, .. } = &mut m.variables[10].var_type {
                *min = Some(99.0);
            }
        }),
        ("integer max", |m| {
            if let VarType::Integer { max, .. } = &mut m.variables[13].var_type {
                *max = Some(3);
            }
        }),
        ("boolean start", |m| {
            m.variables[14].var_type = VarType::Boolean { start: Some(false) }
        }),
        ("display unit removed", |m| {
            if let VarType::Real { display_unit, .. } = &mut m.variables[1].var_type {
                *display_unit = None;
            }
        }),
        ("order", |m| m.variables.swap(1, 2)),
        ("variable removed", |m| {
            m.variables.pop();
        }),
    ];
    let mut seen = HashSet::new();
    let base = guid(&example());
    seen.insert(base.clone());
    for (what, f) in edits {
        let mut md = example();
        f(&mut md);
        let g = guid(&md);
        assert!(is_guid_format(&g));
        assert_ne!(g, base, "GUID unchanged after changing {what}");
        assert!(
            seen.insert(g),
            "GUID after changing {what} equals an earlier one"
        );
    }
}

#[test]
fn the_generation_date_is_written_but_not_hashed() {
    let md = example();
    let dated = model_description::to_xml_dated(&md, "2026-12-18T21:40:00Z");
    let doc = model_description::parse(&dated).unwrap();
    assert_eq!(
        doc.generation_date_and_time.as_deref(),
        Some("2026-12-18T21:40:00Z")
    );
    assert_eq!(doc.guid, guid(&md));
    assert_eq!(doc.copyright.as_deref(), Some(md.copyright));
    assert_eq!(doc.license.as_deref(), Some(md.license));
    doc.matches(&md).unwrap();
    model_description::check_schema(&dated).unwrap();
    // Without the date the document is the undated one, attribute for attribute.
    assert_eq!(
        dated.replace(" generationDateAndTime=\"2026-12-18T21:40:00Z\"", ""),
        to_xml(&md)
    );
    // An empty copyright or licence is left out, not written empty.
    let mut bare = example();
    bare.copyright = "";
    bare.license = "";
    let xml = to_xml(&bare);
    assert!(
        !xml.contains("copyright=") && !xml.contains("license="),
        "{xml}"
    );
    model_description::parse(&xml)
        .unwrap()
        .matches(&bare)
        .unwrap();
}
