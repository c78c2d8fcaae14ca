//! The writer's output against the fmi2ModelDescription.xsd structure and fmpy's rules
//! (via the independent `check_schema`), and well-formedness by a second XML parser
//! (Python's expat) when python3 is installed.

/// A SKIPPED notice on the real stderr (libtest captures `eprintln!`).
macro_rules! skipped {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

use std::io::Write;
use std::process::{Command, Stdio};

use model_description::example::example;
use model_description::*;

#[test]
fn example_document_satisfies_schema_rules() {
    check_schema(&to_xml(&example())).unwrap();
}

#[test]
fn document_is_well_formed_for_expat() {
    let xml = to_xml(&example());
    let script = "import sys, xml.dom.minidom as m\n\
d = m.parseString(sys.stdin.buffer.read())\n\
r = d.documentElement\n\
print(r.tagName, len(r.getElementsByTagName('ScalarVariable')), r.getAttribute('guid'))\n\
print(repr(d.getElementsByTagName('ScalarVariable')[6].getAttribute('description')))";
    let child = Command::new("python3")
        .args(["-c", script])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(mut child) = child else {
        skipped!("SKIPPED: python3 not available for the expat cross-check");
        return;
    };
    child
        .stdin
        .take()
        .unwrap()
        .write_all(xml.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let md = example();
    assert_eq!(
        text,
        format!(
            "fmiModelDescription {} {}\n'Lateral acceleration\\nat the CG'\n",
            md.variables.len(),
            guid(&md)
        )
    );
}

fn expect_problem(xml: &str, needle: &str) {
    let p = check_schema(xml).expect_err(needle);
    assert!(
        p.iter().any(|m| m.contains(needle)),
        "want {needle:?} in {p:#?}"
    );
}

#[test]
fn schema_check_catches_structural_errors() {
    let xml = to_xml(&example());
    let de_start = xml.find("  <DefaultExperiment").unwrap();
    let de_end = de_start + xml[de_start..].find('\n').unwrap() + 1;
    let de = &xml[de_start..de_end];
    // DefaultExperiment moved before LogCategories: wrong order.
    let moved =
        xml.replacen(de, "", 1)
            .replacen("  <LogCategories>", &format!("{de}  <LogCategories>"), 1);
    expect_problem(&moved, "not allowed here");
    expect_problem(
        &xml.replacen("numberOfEventIndicators", "numberOfEvents", 1),
        "not in the schema",
    );
    expect_problem(
        &xml.replacen("stepSize=\"0.01\"", "stepSize=\"inf\"", 1),
        "not a valid value",
    );
    expect_problem(
        &xml.replacen("start=\"8000.0\"", "start=\"8,000\"", 1),
        "not a valid value",
    );
    expect_problem(
        &xml.replacen(
            "<Integer min=\"0\" max=\"2\" start=\"2\"/>",
            "<Integer min=\"0\" max=\"2\" start=\"2.0\"/>",
            1,
        ),
        "not a valid value",
    );
    expect_problem(
        &xml.replacen("causality=\"parameter\"", "causality=\"param\"", 1),
        "not a valid value",
    );
    expect_problem(
        &xml.replacen(
            "<CoSimulation modelIdentifier=\"Example\"",
            "<CoSimulation",
            1,
        ),
        "modelIdentifier missing",
    );
    expect_problem(
        &xml.replacen(
            "canGetAndSetFMUstate=\"true\"",
            "canGetAndSetFMUState=\"true\"",
            1,
        ),
        "not in the schema",
    );
    expect_problem(
        &xml.replacen("<BaseUnit kg=\"1\"/>", "<BaseUnit kg=\"1.0\"/>", 1),
        "not a valid value",
    );
    expect_problem(
        &xml.replacen("<Boolean start=\"true\"/>", "<Boolean start=\"TRUE\"/>", 1),
        "not a valid value",
    );
    // fmpy rules
    expect_problem(
        &xml.replacen(
            "<Real unit=\"rad/s\" start=\"0.0\"/>",
            "<Real unit=\"rad/s\"/>",
            1,
        ),
        "no start value",
    );
    expect_problem(
        &xml.replacen(
            "<Real unit=\"kg\"/>",
            "<Real unit=\"kg\" start=\"1.0\"/>",
            1,
        ),
        "initial calculated with a start",
    );
    expect_problem(
        &xml.replacen("<Real unit=\"s\"/>", "<Real unit=\"s\" start=\"0.0\"/>", 1),
        "independent with a start",
    );
    expect_problem(
        &xml.replacen("<Real unit=\"kg\" min", "<Real unit=\"lb\" min", 1),
        "not defined",
    );
    let init_start = xml.find("<InitialUnknowns>").unwrap();
    let dropped = format!(
        "{}{}",
        &xml[..init_start],
        xml[init_start..].replacen("<Unknown index=\"5\"/>", "", 1)
    );
    expect_problem(&dropped, "InitialUnknowns");
    let out_start = xml.find("<Outputs>").unwrap();
    let dropped = format!(
        "{}{}",
        &xml[..out_start],
        xml[out_start..].replacen("<Unknown index=\"5\"/>", "", 1)
    );
    expect_problem(&dropped, "Outputs");
    expect_problem(
        &xml.replacen("<Unknown index=\"5\"/>", "<Unknown index=\"500\"/>", 1),
        "out of range",
    );
    expect_problem(&xml.replacen("</ModelVariables>", "", 1), "not well formed");
}

/// A table broken in a way fmpy's validation checks is flagged both by `validate`
/// (on the table) and by `check_schema` (on the written document).
#[test]
fn validate_and_schema_agree_on_fmpy_rules() {
    type Edit = fn(&mut ModelDescription);
    let cases: [(&str, Edit); 5] = [
        ("input without start", |m| {
            m.variables[1].var_type = VarType::Real {
                start: None,
                min: None,
                max: None,
                unit: Some("rad"),
                display_unit: None,
            }
        }),
        ("output with start, initial calculated", |m| {
            m.variables[4].var_type = VarType::Real {
                start: Some(0.0),
                min: None,
                max: None,
                unit: Some("rad"),
                display_unit: None,
            }
        }),
        ("parameter continuous", |m| {
            m.variables[10].variability = Variability::Continuous
        }),
        ("boolean continuous", |m| {
            m.variables[8].variability = Variability::Continuous
        }),
        ("unknown display unit", |m| {
            m.variables[1].var_type = VarType::Real {
                start: Some(0.0),
                min: None,
                max: None,
                unit: Some("rad"),
                display_unit: Some("grad"),
            }
        }),
    ];
    for (what, f) in cases {
        let mut md = example();
        f(&mut md);
        assert!(validate(&md).is_err(), "validate accepted: {what}");
        assert!(
            check_schema(&to_xml(&md)).is_err(),
            "check_schema accepted: {what}"
        );
    }
}
