//! to_xml -> parse -> matches on the example table (every kind of variable), and
//! `matches` detects each kind of difference.

use model_description::example::example;
use model_description::*;

#[test]
fn example_round_trips() {
    let md = example();
    let xml = to_xml(&md);
    let doc = parse(&xml).unwrap();
    doc.matches(&md).unwrap();
    assert_eq!(doc.variables.len(), md.variables.len());
    assert_eq!(doc.guid, guid(&md));
    // Text with XML specials and a newline survives.
    assert_eq!(doc.description.as_deref(), Some(md.description));
    let la = doc.by_name("lateral_acceleration").unwrap();
    assert_eq!(
        la.description.as_deref(),
        Some("Lateral acceleration\nat the CG")
    );
    assert_eq!(
        doc.by_name("steer_max").unwrap().description.as_deref(),
        Some("Steer limit 'both axles'")
    );
}

#[test]
fn awkward_floats_round_trip_bit_exact() {
    let values = [
        1.0 / 3.0,
        -0.0,
        5e-324,
        1e-300,
        1.7976931348623157e308,
        -2.2250738585072014e-308,
        0.1 + 0.2,
        6.02214076e23,
        123456789.12345679,
    ];
    let mut md = example();
    for (i, x) in values.iter().enumerate() {
        md.variables.push(Variable {
            name: Box::leak(format!("p{i}").into_boxed_str()),
            value_reference: 1000 + i as u32,
            description: "awkward value",
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            var_type: VarType::Real {
                start: Some(*x),
                min: Some(*x),
                max: Some(*x),
                unit: None,
                display_unit: None,
            },
            dependencies: Default::default(),
        });
    }
    let doc = parse(&to_xml(&md)).unwrap();
    doc.matches(&md).unwrap();
    for (i, x) in values.iter().enumerate() {
        let v = doc.by_name(&format!("p{i}")).unwrap();
        let back: f64 = v.start.as_deref().unwrap().parse().unwrap();
        assert_eq!(back.to_bits(), x.to_bits(), "{x:?} -> {:?}", v.start);
    }
}

#[test]
fn non_finite_values_are_never_written() {
    let mut md = example();
    if let VarType::Real { max, .. } = &mut md.variables[10].var_type {
        *max = Some(f64::INFINITY);
    }
    let xml = to_xml(&md);
    assert!(!xml.to_lowercase().contains("inf"), "{xml}");
    assert!(!xml.contains("NaN"));
    // The writer omitted it, `validate` refuses it.
    assert!(validate(&md).is_err());
}

/// Replace exactly one occurrence of `from` in `xml`.
fn edit(xml: &str, from: &str, to: &str) -> String {
    assert_eq!(xml.matches(from).count(), 1, "{from} must occur once");
    xml.replace(from, to)
}

#[test]
fn matches_reports_each_kind_of_difference() {
    let md = example();
    let xml = to_xml(&md);
    let cases: Vec<(String, &str)> = vec![
        (
            edit(&xml, "start=\"8000.0\"", "start=\"8000.5\""),
            "\"m_s\" start",
        ),
        (edit(&xml, "max=\"100000.0\"", ""), "\"m_s\" max"),
        (
            edit(&xml, "name=\"roll_rate\"", "name=\"rollrate\""),
            "name",
        ),
        (
            edit(&xml, "valueReference=\"11\"", "valueReference=\"99\""),
            "valueReference",
        ),
        (
            edit(&xml, "description=\"Roll rate\"", "description=\"Roll\""),
            "description",
        ),
        (
            edit(
                &xml,
                "description=\"Tunable gain\" causality=\"parameter\" variability=\"tunable\"",
                "description=\"Tunable gain\" causality=\"parameter\" variability=\"fixed\"",
            ),
            "variability",
        ),
        (
            edit(
                &xml,
                "initial=\"approx\">\n      <Real unit=\"m/s2\"",
                "initial=\"exact\">\n      <Real unit=\"m/s2\"",
            ),
            "initial",
        ),
        (
            edit(&xml, "<Real unit=\"m/s2\"", "<Real unit=\"m\""),
            "unit",
        ),
        (
            edit(&xml, "unit=\"K\" displayUnit=\"degC\"", "unit=\"K\""),
            "displayUnit",
        ),
        (
            edit(
                &xml,
                "<Boolean start=\"true\"/>",
                "<Boolean start=\"false\"/>",
            ),
            "\"drc\" start",
        ),
        (
            edit(
                &xml,
                "<Integer min=\"0\" max=\"2\" start=\"2\"/>",
                "<Integer min=\"0\" max=\"2\" start=\"1\"/>",
            ),
            "\"controller\" start",
        ),
        (
            edit(&xml, "factor=\"57.29577951308232\"", "factor=\"57.3\""),
            "DisplayUnits",
        ),
        (
            edit(
                &xml,
                "<BaseUnit kg=\"1\" m=\"2\" s=\"-2\"/>",
                "<BaseUnit kg=\"1\" m=\"2\" s=\"-1\"/>",
            ),
            "exponents",
        ),
        (
            edit(&xml, "stopTime=\"15.0\"", "stopTime=\"10.0\""),
            "stopTime",
        ),
        (
            edit(&xml, "name=\"logAll\"", "name=\"logEverything\""),
            "LogCategories",
        ),
        (
            edit(
                &xml,
                "canSerializeFMUstate=\"true\"",
                "canSerializeFMUstate=\"false\"",
            ),
            "capabilities",
        ),
        (
            edit(
                &xml,
                "<CoSimulation modelIdentifier=\"Example\"",
                "<CoSimulation modelIdentifier=\"Other\"",
            ),
            "modelIdentifier",
        ),
        (
            xml.replacen(&guid(&md), "{00000000-0000-0000-0000-000000000000}", 1),
            "guid",
        ),
        (
            edit(&xml, "modelName=\"Example\"", "modelName=\"Ex\""),
            "modelName",
        ),
        (
            edit(
                &xml,
                "<Real unit=\"kg\" min=\"100.0\"",
                "<Real unit=\"kg\" nominal=\"1.0\" min=\"100.0\"",
            ),
            "unexpected attributes",
        ),
    ];
    for (bad, expect) in cases {
        let doc = parse(&bad).unwrap();
        let err = doc.matches(&md).expect_err(expect);
        assert!(
            err.iter().any(|e| e.contains(expect)),
            "expected a difference mentioning {expect:?}, got {err:#?}"
        );
    }
}

#[test]
fn outputs_edit_is_detected() {
    // The first output (index 5) removed from ModelStructure/Outputs.
    let md = example();
    let xml = to_xml(&md);
    let start = xml.find("<Outputs>").unwrap();
    let bad = format!(
        "{}{}",
        &xml[..start],
        xml[start..].replacen("<Unknown index=\"5\"/>", "", 1)
    );
    let err = parse(&bad).unwrap().matches(&md).unwrap_err();
    assert!(
        err.iter().any(|e| e.contains("ModelStructure/Outputs")),
        "{err:?}"
    );
}

#[test]
fn parse_rejects_malformed_documents() {
    let xml = to_xml(&example());
    let bad = [
        xml.replacen("</ModelVariables>", "", 1), // unclosed element
        xml.replacen("</ScalarVariable>", "</Scalar>", 1), // mismatched end tag
        xml[..xml.len() / 2].to_string(),         // truncated
        xml.replacen("valueReference=\"11\"", "valueReference=\"eleven\"", 1),
        xml.replacen("valueReference=\"11\"", "", 1),
        xml.replacen("<Real unit=\"rad/s\" start=\"0.0\"/>", "", 1), // no type element
        xml.replacen(
            "<Real unit=\"rad/s\" start=\"0.0\"/>",
            "<Real unit=\"rad/s\" start=\"0.0\"/><Integer/>",
            1,
        ),
        xml.replacen(
            "fmiVersion=\"2.0\"",
            "fmiVersion=\"2.0\" fmiVersion=\"2.0\"",
            1,
        ),
        xml.replacen("stepSize=\"0.01\"", "stepSize=\"fast\"", 1),
        xml.replacen(
            "canGetAndSetFMUstate=\"true\"",
            "canGetAndSetFMUstate=\"yes\"",
            1,
        ),
        xml.replacen("fmiModelDescription", "fmuDescription", 1),
        String::new(),
    ];
    for (i, b) in bad.iter().enumerate() {
        assert!(parse(b).is_err(), "case {i} parsed");
    }
}

/// A document written by hand in another style (single quotes, omitted optional
/// attributes, annotations, a BOM) parses with the schema defaults.
#[test]
fn parses_foreign_style_document() {
    let xml = "\u{feff}<?xml version='1.0' encoding='UTF-8'?>\n\
<!-- hand written -->\n\
<fmiModelDescription fmiVersion='2.0' modelName='M' guid='{g}'>\n\
 <CoSimulation modelIdentifier='M' canGetAndSetFMUstate='1'><SourceFiles><File name='a.c'/></SourceFiles></CoSimulation>\n\
 <UnitDefinitions><Unit name='rad'><BaseUnit rad='1'/><DisplayUnit name='deg' factor='57.29577951308232'/></Unit></UnitDefinitions>\n\
 <TypeDefinitions><SimpleType name='T'><Real unit='rad'/></SimpleType></TypeDefinitions>\n\
 <VendorAnnotations><Tool name='x'><Unit name='ignored'/></Tool></VendorAnnotations>\n\
 <ModelVariables>\n\
  <ScalarVariable name='a' valueReference='7'><Real declaredType='T' nominal='2'/><Annotations/></ScalarVariable>\n\
  <ScalarVariable name='b' valueReference='8' causality='output' variability='discrete'><Integer/></ScalarVariable>\n\
 </ModelVariables>\n\
 <ModelStructure><Outputs><Unknown index='2' dependencies=''/></Outputs></ModelStructure>\n\
</fmiModelDescription>";
    let doc = parse(xml).unwrap();
    assert_eq!(doc.model_name, "M");
    assert_eq!(doc.guid, "{g}");
    assert_eq!(doc.description, None);
    let cs = doc.co_simulation.as_ref().unwrap();
    assert!(cs.capabilities.can_get_and_set_fmu_state);
    assert!(!cs.capabilities.can_serialize_fmu_state);
    assert_eq!(doc.units.len(), 1);
    assert_eq!(doc.units[0].exponents, [0, 0, 0, 0, 0, 0, 0, 1]);
    assert_eq!(doc.units[0].display_units[0].offset, 0.0);
    assert_eq!(doc.variables.len(), 2);
    assert_eq!(doc.variables[0].causality, None);
    assert_eq!(doc.variables[0].type_name, "Real");
    assert_eq!(
        doc.variables[0].other_attributes,
        ["Real@declaredType=T", "Real@nominal=2"]
    );
    assert_eq!(doc.variables[1].type_name, "Integer");
    assert_eq!(doc.outputs, [2]);
    assert_eq!(
        doc.element_order,
        [
            "CoSimulation",
            "UnitDefinitions",
            "TypeDefinitions",
            "VendorAnnotations",
            "ModelVariables",
            "ModelStructure"
        ]
    );
}
