//! FMI 2.0 variable table types, `modelDescription.xml` writer and reader.
//!
//! Public API (stable; other crates depend on these names):
//! - [`to_xml`]: the complete `modelDescription.xml` text, GUID included.
//! - [`guid`]: the GUID, a hash of the document generated without it.
//! - [`parse`]: read a `modelDescription.xml` back into a [`ModelDescriptionDoc`].
pub mod table;
pub use table::*;

/// The complete `modelDescription.xml` document for `md` (GUID included).
/// PLACEHOLDER: replaced by the quick-xml writer.
pub fn to_xml(md: &ModelDescription) -> String {
    format!("<fmiModelDescription modelName=\"{}\"/>", md.model_name)
}

/// The GUID of `md`: derived from the generated document, so any change of the table
/// changes it. PLACEHOLDER: replaced by the real hash.
pub fn guid(md: &ModelDescription) -> String {
    format!("{{{}}}", md.model_identifier)
}
