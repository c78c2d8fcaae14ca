//! The value references against the committed list `value_references.csv` (generated once from the
//! released tables): a value reference, once given, never changes or goes to another variable.

#[test]
fn value_references_match_the_committed_list() {
    let list = include_str!("../value_references.csv");
    let errors = model_description::check_vr_list(&fmu_plant::variables::model_description(), list);
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn a_moved_value_reference_is_caught() {
    let mut md = fmu_plant::variables::model_description();
    md.variables[0].value_reference += 100_000;
    let list = include_str!("../value_references.csv");
    assert!(!model_description::check_vr_list(&md, list).is_empty());
}
