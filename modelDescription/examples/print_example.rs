//! Print the example table's modelDescription.xml (or `--html`: its documentation page).
fn main() {
    let md = model_description::example::example();
    if std::env::args().any(|a| a == "--html") {
        print!("{}", model_description::to_html(&md));
    } else {
        print!("{}", model_description::to_xml(&md));
    }
}
