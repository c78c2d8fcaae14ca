//! Opening and checking a written `.fmu`.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use model_description::{check_schema, guid, parse, ModelDescription};
use packaging::{check_shared_object, entry_names};
use zip::CompressionMethod;

/// `PACKAGING_REQUIRE_FMUS` set (and not 0): a missing or stale built library or archive fails
/// the test instead of skipping it (`make fmus-check`).
#[allow(dead_code)] // not used by every test file
pub fn require() -> bool {
    std::env::var_os("PACKAGING_REQUIRE_FMUS").is_some_and(|v| v != "0")
}

/// Every entry name of the archive at `path`, in archive order.
#[allow(dead_code)] // not used by every test file
pub fn entry_list(path: &Path) -> Vec<String> {
    let zip = zip::ZipArchive::new(File::open(path).unwrap()).unwrap();
    zip.file_names().map(str::to_owned).collect()
}

/// Open `path` and check: the three FMI entries first, in order, every other entry under
/// `documentation/` or `extra/` (forward slashes, all deflated),
/// the XML parses back, `matches` the table and satisfies the schema rules, its GUID is
/// `guid(md)`, the binary is an ELF with the FMI exports (and equals `so` if given), and
/// the documentation lists every variable.
#[allow(dead_code)] // not used by every test file
pub fn verify_fmu(path: &Path, md: &ModelDescription, so: Option<&[u8]>, hint: &str) {
    let mut zip = zip::ZipArchive::new(File::open(path).unwrap()).unwrap();
    let names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index_raw(i).unwrap().name().to_owned())
        .collect();
    let expected = entry_names(md.model_identifier).to_vec();
    assert_eq!(
        names[..3],
        expected[..],
        "{}: archive layout",
        path.display()
    );
    for n in &names[3..] {
        assert!(
            (n.starts_with("documentation/") || n.starts_with("extra/"))
                && !n.contains('\\')
                && !n.contains(".."),
            "{}: unexpected entry {n}",
            path.display()
        );
    }
    for i in 0..zip.len() {
        let f = zip.by_index_raw(i).unwrap();
        assert_eq!(f.compression(), CompressionMethod::Deflated, "{}", f.name());
    }
    let mut read = |name: &str| {
        let mut f = zip.by_name(name).unwrap();
        assert_eq!(f.compression(), CompressionMethod::Deflated, "{name}");
        let mut buf = Vec::new();
        f.read_to_end(&mut buf).unwrap();
        buf
    };
    let [xml_name, so_name, html_name] = entry_names(md.model_identifier);
    let xml = String::from_utf8(read(&xml_name)).unwrap();
    let doc = parse(&xml).unwrap();
    if let Err(d) = doc.matches(md) {
        panic!(
            "{}: XML differs from the table{hint}:\n{}",
            path.display(),
            d.join("\n")
        );
    }
    assert_eq!(doc.guid, guid(md));
    if let Err(p) = check_schema(&xml) {
        panic!("{}: schema problems:\n{}", path.display(), p.join("\n"));
    }
    let bin = read(&so_name);
    check_shared_object(&bin).unwrap();
    if let Some(so) = so {
        assert!(
            bin == so,
            "binary in the archive differs from the source file"
        );
    }
    let html = String::from_utf8(read(&html_name)).unwrap();
    assert!(html.contains(&guid(md)));
    for v in &md.variables {
        assert!(
            html.contains(&format!("<code>{}</code>", v.name)),
            "documentation lacks {}",
            v.name
        );
    }
}

/// The `guid` attribute of the packaged `modelDescription.xml`.
#[allow(dead_code)] // used by real_fmus.rs, not by archive.rs
pub fn packaged_guid(path: &Path) -> String {
    let mut zip = zip::ZipArchive::new(File::open(path).unwrap()).unwrap();
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    parse(&xml).unwrap().guid
}
