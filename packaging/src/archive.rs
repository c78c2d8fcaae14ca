//! Writing one `.fmu`: a deflate zip with `modelDescription.xml`,
//! `binaries/linux64/<modelIdentifier>.so`, `documentation/index.html` and the caller's
//! further files ([`Extras`]: licences, figures, the reference result).
//!
//! Reproducible: the same inputs give the same bytes, whatever the machine's time, umask,
//! locale or directory order: the entries are written in a fixed order (the three FMI
//! entries, then the extras sorted by path) with fixed permissions (0644, the binary 0755)
//! and one fixed modification time ([`Extras::zip_time`]: the commit time).

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use model_description::{
    guid, to_html_with, to_xml, to_xml_dated, validate, ModelDescription, Section,
};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// The FMI 2.0 entry points the shared object must export (co-simulation subset plus the
/// common functions). Checked before packaging by looking for each NUL-terminated name in
/// the file (a cheap guard against a library built without the export macro, not a
/// full ELF symbol-table parse).
pub const REQUIRED_EXPORTS: [&str; 8] = [
    "fmi2GetVersion",
    "fmi2GetTypesPlatform",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2DoStep",
    "fmi2GetReal",
    "fmi2SetReal",
];

/// What was written.
#[derive(Debug, Clone)]
pub struct WrittenFmu {
    pub path: PathBuf,
    pub size: u64,
    pub guid: String,
    pub model_identifier: String,
}

/// What an FMU carries besides its model description and binary.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// `generationDateAndTime` (`xs:dateTime`); none if `None`.
    pub date: Option<String>,
    /// The modification time of every entry (default: 1980-01-01 00:00, zip's epoch).
    pub zip_time: DateTime,
    /// Sections of `documentation/index.html` after the model table.
    pub sections: Vec<Section>,
    /// Further entries: (archive path, contents).
    pub files: Vec<(String, Vec<u8>)>,
}

/// Archive paths inside an FMU for `model_identifier`.
pub fn entry_names(model_identifier: &str) -> [String; 3] {
    [
        "modelDescription.xml".to_owned(),
        format!("binaries/linux64/{model_identifier}.so"),
        "documentation/index.html".to_owned(),
    ]
}

/// Refuse a shared object that is not an ELF file or lacks an FMI export.
pub fn check_shared_object(bytes: &[u8]) -> Result<(), String> {
    if !bytes.starts_with(b"\x7fELF") {
        return Err("not an ELF shared object".into());
    }
    // One pass: every NUL-terminated string that starts with "fmi2".
    let mut found = std::collections::HashSet::new();
    let mut i = 0;
    while let Some(off) = bytes[i..].windows(4).position(|w| w == b"fmi2") {
        let start = i + off;
        let len = bytes[start..].iter().position(|&b| b == 0);
        if let Some(len) = len {
            found.insert(&bytes[start..start + len]);
        }
        i = start + 4;
    }
    let missing: Vec<&str> = REQUIRED_EXPORTS
        .iter()
        .filter(|name| !found.contains(name.as_bytes()))
        .copied()
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!("missing FMI exports: {}", missing.join(", ")))
    }
}

/// Validate `md` and write `<out_dir>/<modelIdentifier>.fmu` with the binary read from
/// `shared_object` and no extras. See [`write_fmu_with`].
pub fn write_fmu(
    md: &ModelDescription,
    shared_object: &Path,
    out_dir: &Path,
) -> Result<WrittenFmu, String> {
    write_fmu_with(md, shared_object, out_dir, &Extras::default())
}

/// Validate `md` and write `<out_dir>/<modelIdentifier>.fmu` with the binary read from
/// `shared_object` and `extras`. The archive is written next to its final name and renamed,
/// so a failed run never leaves a half-written `.fmu`. Deterministic (see the module doc).
pub fn write_fmu_with(
    md: &ModelDescription,
    shared_object: &Path,
    out_dir: &Path,
    extras: &Extras,
) -> Result<WrittenFmu, String> {
    validate(md).map_err(|problems| {
        format!(
            "{}: the variable table fails FMI 2.0 validation:\n  {}",
            md.model_identifier,
            problems.join("\n  ")
        )
    })?;
    let so = fs::read(shared_object)
        .map_err(|e| format!("cannot read {}: {e}", shared_object.display()))?;
    check_shared_object(&so).map_err(|e| format!("{}: {e}", shared_object.display()))?;
    fs::create_dir_all(out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;

    let path = out_dir.join(format!("{}.fmu", md.model_identifier));
    let tmp = out_dir.join(format!(".{}.fmu.partial", md.model_identifier));
    let xml = match &extras.date {
        Some(d) => to_xml_dated(md, d),
        None => to_xml(md),
    };
    let html = to_html_with(md, extras.date.as_deref(), &extras.sections);
    let [xml_name, so_name, html_name] = entry_names(md.model_identifier);
    let mut files: Vec<(&str, &[u8], u32)> = vec![
        (&xml_name, xml.as_bytes(), 0o644),
        (&so_name, so.as_slice(), 0o755),
        (&html_name, html.as_bytes(), 0o644),
    ];
    let mut more: Vec<&(String, Vec<u8>)> = extras.files.iter().collect();
    more.sort_by(|a, b| a.0.cmp(&b.0));
    for (name, data) in more {
        if files.iter().any(|(n, _, _)| *n == name.as_str()) {
            return Err(format!("{}: two entries named {name}", md.model_identifier));
        }
        files.push((name, data, 0o644));
    }
    let result = (|| -> Result<(), String> {
        let file =
            File::create(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
        let mut zip = ZipWriter::new(file);
        let opts = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(extras.zip_time);
        for (name, data, mode) in files {
            zip.start_file(name, opts.unix_permissions(mode))
                .map_err(|e| format!("zip {name}: {e}"))?;
            zip.write_all(data)
                .map_err(|e| format!("zip {name}: {e}"))?;
        }
        zip.finish().map_err(|e| format!("zip: {e}"))?;
        fs::rename(&tmp, &path).map_err(|e| format!("cannot rename to {}: {e}", path.display()))
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    let size = fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    Ok(WrittenFmu {
        path,
        size,
        guid: guid(md),
        model_identifier: md.model_identifier.to_owned(),
    })
}
