//! The declared `ModelStructure` dependencies: written as 1-based indices, read back, matched
//! against the table, checked by `validate` (only inputs for an output, only knowns for an
//! initial unknown, only names of the table) and by the independent schema check.

use model_description::example::example;
use model_description::*;

fn index_of(md: &ModelDescription, name: &str) -> u32 {
    md.variables.iter().position(|v| v.name == name).unwrap() as u32 + 1
}

fn with_deps(
    output: Option<Vec<&'static str>>,
    initial: Option<Vec<&'static str>>,
) -> ModelDescription {
    let mut md = example();
    let v = md
        .variables
        .iter_mut()
        .find(|v| v.name == "roll_angle")
        .unwrap();
    v.dependencies = Dependencies { output, initial };
    md
}

#[test]
fn declared_dependencies_are_written_read_back_and_matched() {
    let md = with_deps(Some(vec!["steer"]), Some(vec!["m_s", "steer"]));
    validate(&md).unwrap();
    let xml = to_xml(&md);
    let (out, init) = (index_of(&md, "roll_angle"), index_of(&md, "roll_angle"));
    let steer = index_of(&md, "steer");
    let mut sorted = vec![index_of(&md, "m_s"), steer];
    sorted.sort();
    let text = |v: &[u32]| {
        v.iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    assert!(
        xml.contains(&format!(
            "<Unknown index=\"{out}\" dependencies=\"{steer}\"/>"
        )),
        "{xml}"
    );
    assert!(
        xml.contains(&format!(
            "<Unknown index=\"{init}\" dependencies=\"{}\"/>",
            text(&sorted)
        )),
        "{xml}"
    );
    let doc = parse(&xml).unwrap();
    doc.matches(&md).unwrap();
    check_schema(&xml).unwrap();
    // an empty list is written as dependencies="" (no dependence), an undeclared one not at all
    let none = with_deps(Some(vec![]), None);
    let xml = to_xml(&none);
    assert!(
        xml.contains(&format!("<Unknown index=\"{out}\" dependencies=\"\"/>")),
        "{xml}"
    );
    let doc = parse(&xml).unwrap();
    doc.matches(&none).unwrap();
    // a document whose dependencies differ from the table does not match
    assert!(doc.matches(&md).is_err());
}

#[test]
fn broken_dependency_declarations_are_reported() {
    let cases: Vec<(&str, ModelDescription)> = vec![
        (
            "output dependency \"m_s\"",
            with_deps(Some(vec!["m_s"]), None),
        ),
        ("not a variable", with_deps(Some(vec!["nope"]), None)),
        (
            "listed twice",
            with_deps(Some(vec!["steer", "steer"]), None),
        ),
        (
            "initial dependency \"roll_rate\"",
            with_deps(None, Some(vec!["roll_rate"])),
        ),
    ];
    for (want, md) in cases {
        let errs = validate(&md).unwrap_err();
        assert!(errs.iter().any(|e| e.contains(want)), "{want}: {errs:?}");
    }
    let mut md = example();
    let p = md.variables.iter_mut().find(|v| v.name == "m_s").unwrap();
    p.dependencies.output = Some(vec![]);
    let errs = validate(&md).unwrap_err();
    assert!(
        errs.iter().any(|e| e.contains("only outputs declare")),
        "{errs:?}"
    );
}

#[test]
fn the_schema_check_refuses_an_output_depending_on_a_parameter() {
    let md = example();
    let xml = to_xml(&md);
    let out = index_of(&md, "roll_angle");
    let m_s = index_of(&md, "m_s");
    let bad = xml.replacen(
        &format!("<Unknown index=\"{out}\"/>"),
        &format!("<Unknown index=\"{out}\" dependencies=\"{m_s}\"/>"),
        1,
    );
    assert_ne!(bad, xml);
    let errs = check_schema(&bad).unwrap_err();
    assert!(
        errs.iter().any(|e| e.contains("has causality parameter")),
        "{errs:?}"
    );
}
