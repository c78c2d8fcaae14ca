//! `write_fmu` on the example table (independent of the model crates): layout, content,
//! refusals.

mod common;

use std::fs;

use model_description::example::example;
use model_description::{Causality, Variability};
use packaging::{write_fmu, REQUIRED_EXPORTS};

/// Bytes that pass the packager's shared-object check: an ELF magic number and the
/// NUL-terminated export names. (The archive logic is what is tested here; the real
/// libraries are checked in `real_fmus.rs`.)
fn elf_like() -> Vec<u8> {
    let mut b = b"\x7fELF\x02\x01\x01\0".to_vec();
    for n in REQUIRED_EXPORTS {
        b.extend_from_slice(n.as_bytes());
        b.push(0);
    }
    b.extend((0..5000u32).map(|i| (i * 7919 % 251) as u8));
    b
}

#[test]
fn writes_a_complete_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let so = dir.path().join("libexample.so");
    fs::write(&so, elf_like()).unwrap();
    let md = example();
    let out = dir.path().join("out");
    let w = write_fmu(&md, &so, &out).unwrap();
    assert_eq!(w.path, out.join("Example.fmu"));
    assert_eq!(w.size, fs::metadata(&w.path).unwrap().len());
    assert_eq!(w.guid, model_description::guid(&md));
    common::verify_fmu(&w.path, &md, Some(&elf_like()), "");
    // No temporary file left behind.
    let left: Vec<_> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("Example.fmu")]);
    // Deterministic: the same inputs give the same bytes.
    let first = fs::read(&w.path).unwrap();
    write_fmu(&md, &so, &out).unwrap();
    assert!(first == fs::read(&w.path).unwrap());
}

#[test]
fn refuses_an_invalid_table() {
    let dir = tempfile::tempdir().unwrap();
    let so = dir.path().join("libexample.so");
    fs::write(&so, elf_like()).unwrap();
    let mut md = example();
    let v = md
        .variables
        .iter_mut()
        .find(|v| v.causality == Causality::Parameter)
        .unwrap();
    v.variability = Variability::Continuous;
    let name = v.name;
    let err = write_fmu(&md, &so, dir.path()).unwrap_err();
    assert!(
        err.contains("fails FMI 2.0 validation") && err.contains(name),
        "{err}"
    );
    assert!(!dir.path().join("Example.fmu").exists());
}

#[test]
fn refuses_a_bad_binary() {
    let dir = tempfile::tempdir().unwrap();
    let md = example();
    let so = dir.path().join("lib.so");
    fs::write(&so, b"not an ELF").unwrap();
    assert!(write_fmu(&md, &so, dir.path())
        .unwrap_err()
        .contains("not an ELF"));
    let mut b = elf_like();
    let at = b.windows(10).position(|w| w == b"fmi2DoStep").unwrap();
    b[at] = b'X';
    fs::write(&so, &b).unwrap();
    let err = write_fmu(&md, &so, dir.path()).unwrap_err();
    assert!(err.contains("missing FMI exports: fmi2DoStep"), "{err}");
    let missing = dir.path().join("nope.so");
    assert!(write_fmu(&md, &missing, dir.path())
        .unwrap_err()
        .contains("cannot read"));
    assert!(!dir.path().join("Example.fmu").exists());
}

#[test]
fn arguments() {
    let p = |v: &[&str]| packaging::parse_args(v.iter().map(|s| s.to_string()));
    assert_eq!(p(&[]).unwrap(), packaging::Options::default());
    assert_eq!(p(&[]).unwrap().toolchain(), packaging::Toolchain::Portable);
    let o = p(&[
        "--only",
        "TruckPlant",
        "--out",
        "/tmp/x",
        "--no-build",
        "--native",
    ])
    .unwrap();
    assert_eq!(o.only.as_deref(), Some("TruckPlant"));
    assert_eq!(o.out.as_deref(), Some(std::path::Path::new("/tmp/x")));
    assert!(o.no_build);
    assert_eq!(o.toolchain(), packaging::Toolchain::Native);
    assert!(p(&["--only"]).is_err());
    assert!(p(&["--bogus"]).is_err());
    let all = packaging::fmus::all();
    let ids: Vec<_> = all.iter().map(|s| s.model_identifier()).collect();
    assert_eq!(ids, ["TruckPlant", "RolloverController"]);
    let one = packaging::select(all.clone(), Some("RolloverController")).unwrap();
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].package, "fmu-controller");
    let err = packaging::select(all, Some("Truck")).unwrap_err();
    assert!(err.contains("TruckPlant, RolloverController"), "{err}");
}

fn invalid_example() -> model_description::ModelDescription {
    let mut md = example();
    md.variables[1].description = "";
    md
}

fn workspace_in(dir: &std::path::Path) -> packaging::Workspace {
    packaging::Workspace {
        cargo: "cargo-that-must-not-run".into(),
        root: dir.to_path_buf(),
        target_dir: dir.join("target"),
    }
}

/// The example table as an FMU of the `model-description` package (the crate that
/// provides it: its licences are those of a real package of this workspace).
fn example_spec() -> packaging::FmuSpec {
    packaging::FmuSpec {
        package: "model-description",
        lib_name: "example",
        model_description: example,
        side: None,
    }
}

#[test]
fn run_writes_every_selected_fmu() {
    let dir = tempfile::tempdir().unwrap();
    // The real workspace (cargo metadata, LICENSE) with the output in a temporary folder.
    let ws = packaging::Workspace {
        target_dir: dir.path().join("target"),
        ..packaging::Workspace::from_env()
    };
    let spec = example_spec();
    let native = ws.shared_object(&spec, packaging::Toolchain::Native);
    assert_eq!(
        native,
        dir.path().join("target/fmu-release/stripped/libexample.so")
    );
    let so = ws.shared_object(&spec, packaging::Toolchain::Portable);
    assert_eq!(
        so,
        dir.path()
            .join("target/x86_64-unknown-linux-gnu/fmu-release/stripped/libexample.so")
    );
    fs::create_dir_all(so.parent().unwrap()).unwrap();
    fs::write(&so, elf_like()).unwrap();
    let opts = packaging::Options {
        no_build: true,
        ..Default::default()
    };
    let written = packaging::run(&ws, &[spec], &opts).unwrap();
    assert_eq!(written.len(), 1);
    assert_eq!(written[0].path, dir.path().join("target/fmu/Example.fmu"));
    common::verify_fmu(&written[0].path, &example(), Some(&elf_like()), "");
    // Outside the closed loop: licences, but no reference result and no coupling figure.
    let names = common::entry_list(&written[0].path);
    assert!(names.contains(&"documentation/licenses/README.txt".to_owned()));
    assert!(names.contains(&"documentation/licenses/LICENSE.txt".to_owned()));
    assert!(names.iter().all(|n| !n.starts_with("extra/")), "{names:?}");
    assert!(!names.contains(&"documentation/closed_loop.svg".to_owned()));
}

#[test]
fn run_refuses_before_building_when_a_table_is_invalid() {
    let dir = tempfile::tempdir().unwrap();
    let ws = workspace_in(dir.path());
    let good = example_spec();
    let bad = packaging::FmuSpec {
        model_description: invalid_example,
        ..good
    };
    // Not `no_build`: if validation did not stop it, the bogus cargo would be run and
    // the error would be about that instead.
    let err = packaging::run(&ws, &[good, bad], &packaging::Options::default()).unwrap_err();
    assert!(err.contains("fails FMI 2.0 validation"), "{err}");
    assert!(err.contains("\"steer\": description is missing"), "{err}");
    assert!(!dir.path().join("target").exists());
}
