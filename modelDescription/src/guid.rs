//! The GUID: a hash of the document itself, so any change of the table (a variable, a
//! default, a unit, a description) gives a new GUID and `fmi2Instantiate` rejects a
//! binary/XML mismatch.

use sha2::{Digest, Sha256};

use crate::table::ModelDescription;
use crate::write::{to_xml_with_guid, to_xml_with_guid_and_date};

/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from the first 16 bytes of the SHA-256 of
/// the document written with an empty `guid` attribute.
pub fn guid(md: &ModelDescription) -> String {
    let digest = Sha256::digest(to_xml_with_guid(md, "").as_bytes());
    let hex: String = digest[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The complete `modelDescription.xml` document for `md`, its GUID embedded.
pub fn to_xml(md: &ModelDescription) -> String {
    to_xml_with_guid(md, &guid(md))
}

/// [`to_xml`] with a `generationDateAndTime` attribute (`xs:dateTime`, e.g.
/// `2026-12-18T21:40:00Z`); the GUID is the same as without it.
pub fn to_xml_dated(md: &ModelDescription, date: &str) -> String {
    to_xml_with_guid_and_date(md, &guid(md), Some(date))
}
