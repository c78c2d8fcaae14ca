//! FMI 2.0 variable table types, `modelDescription.xml` writer and reader.
//!
//! Public API (stable; other crates depend on these names):
//! - [`to_xml`]: the complete `modelDescription.xml` text, GUID included.
//! - [`guid`]: the GUID, a hash of the document generated without it.
//! - [`validate`]: the FMI 2.0 consistency rules a table must satisfy before packaging
//!   (including the declared `ModelStructure` dependencies, [`Dependencies`]).
//! - [`parse`]: read a `modelDescription.xml` back into a [`ModelDescriptionDoc`], and
//!   [`ModelDescriptionDoc::matches`] to compare it with a table.
//! - [`check_schema`]: an independent check of a document against the FMI 2.0 XSD
//!   structure and fmpy's validation rules.
//! - [`to_html`]: the `documentation/index.html` page.
//! - [`rows`]: a model's variable table as rows with accessors (the model description, get/set
//!   dispatch and start values from one declaration).
//! - [`check_vr_list`]: a table against a committed list of value references (stable by
//!   declaration).
pub mod capabilities;
mod dependencies;
pub mod doc;
pub mod example;
mod guid;
mod html;
mod matches;
pub mod number;
mod read;
pub mod rows;
pub mod rules;
mod schema;
pub mod table;
mod validate;
mod vr_list;
mod write;

pub use capabilities::{CoSimulationCapabilities, CAPABILITIES};
pub use doc::ModelDescriptionDoc;
pub use guid::{guid, to_xml, to_xml_dated};
pub use html::{to_html, to_html_with, Section};
pub use read::parse;
pub use schema::check_schema;
pub use table::*;
pub use validate::validate;
pub use vr_list::{check_vr_list, parse_vr_list, VrRow};
pub use write::{
    dependency_indices, initial_unknown_indices, initial_unknowns, output_indices, output_unknowns,
    to_xml_with_guid, to_xml_with_guid_and_date,
};
