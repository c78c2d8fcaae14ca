//! The real FMUs: each model's table is valid; the packager's library function writes
//! each `.fmu` from the built shared object into a temp dir and the result checks out;
//! and the outputs of `cargo run --release -p packaging` in `<target>/fmu/` check out.
//! The last two need the release libraries / packaged FMUs: without them (or, for the
//! packaged FMUs, when they are stale: built from an older table, so another GUID) they
//! report SKIPPED, unless PACKAGING_REQUIRE_FMUS=1 (for a run right after packaging),
//! then they fail.

/// A SKIPPED notice on the real stderr (libtest captures `eprintln!`).
macro_rules! skipped {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod common;

use std::fs;

use packaging::{fmus, write_fmu, Toolchain, Workspace};

#[test]
fn every_model_table_is_valid() {
    for s in fmus::all() {
        let md = (s.model_description)();
        if let Err(p) = model_description::validate(&md) {
            panic!("{}:\n{}", md.model_identifier, p.join("\n"));
        }
        model_description::check_schema(&model_description::to_xml(&md)).unwrap();
        assert_eq!(s.model_identifier(), md.model_identifier);
    }
}

#[test]
fn package_built_libraries_into_temp_dir() {
    let ws = Workspace::from_env();
    let dir = tempfile::tempdir().unwrap();
    for s in fmus::all() {
        let so = ws.shared_object(&s, Toolchain::Portable);
        if !so.exists() {
            assert!(!common::require(), "{} missing", so.display());
            skipped!(
                "SKIPPED {}: {} not built",
                s.model_identifier(),
                so.display()
            );
            continue;
        }
        let md = (s.model_description)();
        let w = write_fmu(&md, &so, dir.path()).unwrap_or_else(|e| panic!("{e}"));
        common::verify_fmu(&w.path, &md, Some(&fs::read(&so).unwrap()), "");
    }
}

#[test]
fn packaged_outputs_match_the_tables() {
    let ws = Workspace::from_env();
    for s in fmus::all() {
        let path = ws.packaged_fmu(&s);
        if !path.exists() {
            assert!(!common::require(), "{} missing", path.display());
            skipped!("SKIPPED: {} not packaged yet", path.display());
            continue;
        }
        let md = (s.model_description)();
        let packaged_guid = common::packaged_guid(&path);
        if packaged_guid != model_description::guid(&md) && !common::require() {
            skipped!(
                "SKIPPED: {} is stale (GUID {packaged_guid}, table {}); re-run packaging",
                path.display(),
                model_description::guid(&md)
            );
            continue;
        }
        common::verify_fmu(
            &path,
            &md,
            None,
            " (stale? re-run `cargo run --release -p packaging`)",
        );
    }
}
