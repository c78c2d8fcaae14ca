//! The archives' metadata: the licences of every crate in each binary (against `cargo tree`,
//! an independent walk of the dependency graph, and the crates' own files), one author,
//! copyright and licence for every FMU, the commit-time stamp, and two packaging runs
//! writing byte-identical archives.
//!
//! The tests that package need the portable shared libraries (`make fmus` builds them):
//! without them they report SKIPPED, unless PACKAGING_REQUIRE_FMUS=1, then they fail.

mod common;

use std::collections::BTreeSet;
use std::fs::{self, File};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use packaging::{fmus, licenses, Toolchain, Workspace};

/// `(name, version)` of every package `cargo tree` prints for `package` with edge kinds
/// `edges` on the FMU target.
fn cargo_tree(ws: &Workspace, package: &str, edges: &str) -> BTreeSet<(String, String)> {
    let out = Command::new(&ws.cargo)
        .current_dir(&ws.root)
        .args(["tree", "--locked", "--prefix", "none", "--format", "{p}"])
        .args(["-e", edges, "--target", packaging::TARGET, "-p", package])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace();
            let name = it.next().unwrap().to_owned();
            let version = it.next().unwrap().trim_start_matches('v').to_owned();
            (name, version)
        })
        .collect()
}

fn read_entry(path: &Path, name: &str) -> Option<Vec<u8>> {
    let mut zip = zip::ZipArchive::new(File::open(path).unwrap()).unwrap();
    let mut f = zip.by_name(name).ok()?;
    let mut buf = Vec::new();
    f.read_to_end(&mut buf).unwrap();
    Some(buf)
}

#[test]
fn the_licence_list_is_the_dependency_graph() {
    let ws = Workspace::from_env();
    let meta = licenses::metadata(&ws).unwrap();
    for s in fmus::all() {
        let crates = licenses::crates_of(&meta, s.package).unwrap();
        let listed: BTreeSet<(String, String)> = crates
            .iter()
            .map(|c| (c.name.clone(), c.version.clone()))
            .collect();
        let linked: BTreeSet<(String, String)> = crates
            .iter()
            .filter(|c| !c.proc_macro)
            .map(|c| (c.name.clone(), c.version.clone()))
            .collect();
        // Without procedural macros (and what only they use): at least cargo tree's list
        // (cargo metadata resolves features for the whole workspace, so it may add a crate
        // that another member's features switch on; a superset is the safe side).
        let tree = cargo_tree(&ws, s.package, "normal,no-proc-macro");
        assert!(
            tree.is_subset(&linked),
            "{}: missing {:?}",
            s.package,
            tree.difference(&linked)
        );
        // Nothing beyond the workspace's normal dependency graph (no build or dev deps).
        let all = cargo_tree(&ws, s.package, "normal");
        let extra: Vec<_> = listed.difference(&all).collect();
        assert!(extra.len() <= 5, "{}: {extra:?}", s.package);
        for (name, _) in &extra {
            assert!(
                !["cc", "autocfg", "tempfile", "pkg-config"].contains(&name.as_str()),
                "{name}: a build or dev dependency"
            );
        }
        assert!(crates.iter().any(|c| c.proc_macro), "serde_derive at least");
        // The workspace crates are marked; every other crate ships its texts.
        for c in &crates {
            let member = [
                "fmi2",
                "model-description",
                "truck-params",
                "fmu-plant",
                "fmu-controller",
            ]
            .contains(&c.name.as_str());
            assert_eq!(c.workspace, member, "{}", c.name);
            assert!(c.license.is_some(), "{} has no licence expression", c.name);
            if !c.workspace {
                assert!(
                    !c.files.is_empty(),
                    "{} {}: no licence file",
                    c.name,
                    c.version
                );
            }
        }
    }
}

#[test]
fn a_crate_without_a_licence_file_is_recorded_as_such() {
    let c = licenses::CrateLicense {
        name: "bare".into(),
        version: "1.0.0".into(),
        license: Some("MIT".into()),
        proc_macro: false,
        workspace: false,
        files: Vec::new(),
    };
    let e = licenses::entries("X", "MIT", b"project text", &[c]);
    let names: Vec<&str> = e.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "documentation/licenses/LICENSE.txt",
            "documentation/licenses/README.txt"
        ]
    );
    let index = String::from_utf8(e[1].1.clone()).unwrap();
    assert!(index.contains("bare 1.0.0  MIT"), "{index}");
    assert!(index.contains("NO LICENCE FILE"), "{index}");
    assert_eq!(e[0].1, b"project text");
    for (name, yes) in [
        ("LICENSE-MIT", true),
        ("license.md", true),
        ("COPYING", true),
        ("UNLICENSE", true),
        ("NOTICE", true),
        ("README.md", false),
        ("Cargo.toml", false),
    ] {
        assert_eq!(licenses::is_license_file(name), yes, "{name}");
    }
}

#[test]
fn one_author_copyright_and_licence_for_every_fmu() {
    let ws = Workspace::from_env();
    let meta = licenses::metadata(&ws).unwrap();
    let tables: Vec<_> = fmus::all()
        .iter()
        .map(|s| (s.model_description)())
        .collect();
    let first = &tables[0];
    for md in &tables {
        assert_eq!(md.author, first.author);
        assert_eq!(md.copyright, first.copyright);
        assert_eq!(md.license, first.license);
        assert_eq!(md.generation_tool, first.generation_tool);
        assert!(md.copyright.starts_with("Copyright"), "{}", md.copyright);
    }
    // The licence is the workspace's, as every member package declares it.
    for p in meta
        .packages
        .iter()
        .filter(|p| meta.workspace_members.contains(&p.id))
    {
        let expr = p.license.as_deref().unwrap();
        assert!(
            first.license.starts_with(&format!("{expr} ")),
            "{}: {expr} vs {}",
            p.name,
            first.license
        );
    }
    // The project's text says the licence it claims.
    let text = fs::read_to_string(ws.root.join("LICENSE")).unwrap();
    assert!(text.starts_with("MIT License"), "{text}");
    assert!(first.license.starts_with("MIT "));
}

#[test]
fn the_date_is_formatted_as_an_xs_date_time() {
    // Oracle: values worked out by hand (and `date -u -d @N`).
    assert_eq!(
        packaging::stamp::xml_date_time(0).unwrap(),
        "1970-01-01T00:00:00Z"
    );
    assert_eq!(
        packaging::stamp::xml_date_time(1_797_376_026).unwrap(),
        "2026-12-15T23:07:06Z"
    );
    assert_eq!(
        packaging::stamp::xml_date_time(951_782_400).unwrap(),
        "2000-02-29T00:00:00Z"
    );
    let z = packaging::stamp::zip_date_time(Some(1_797_376_026));
    assert_eq!(
        (
            z.year(),
            z.month(),
            z.day(),
            z.hour(),
            z.minute(),
            z.second()
        ),
        (2026, 12, 15, 23, 7, 6)
    );
    // Before zip's epoch: its first second.
    assert_eq!(
        packaging::stamp::zip_date_time(Some(0)),
        zip::DateTime::default()
    );
}

/// Run the packaging binary with `--no-build --out <out>` and extra environment; `shell`
/// is put before the command (e.g. a umask).
fn package(out: &Path, shell: &str, env: &[(&str, &str)], unset: &[&str]) {
    let ws = Workspace::from_env();
    let exe = env!("CARGO_BIN_EXE_packaging");
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(format!("{shell} exec \"$0\" --no-build --out \"$1\""))
        .arg(exe)
        .arg(out)
        .current_dir(&ws.root)
        .env("CARGO_TARGET_DIR", &ws.target_dir);
    for (k, v) in env {
        cmd.env(k, v);
    }
    for k in unset {
        cmd.env_remove(k);
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "packaging failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn built() -> bool {
    let ws = Workspace::from_env();
    let missing: Vec<PathBuf> = fmus::all()
        .iter()
        .map(|s| ws.shared_object(s, Toolchain::Portable))
        .filter(|p| !p.exists())
        .collect();
    if missing.is_empty() {
        return true;
    }
    assert!(!common::require(), "{missing:?} missing");
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "SKIPPED: {missing:?} not built");
    false
}

fn git_commit_time() -> i64 {
    let ws = Workspace::from_env();
    let o = Command::new("git")
        .arg("-C")
        .arg(&ws.root)
        .args(["log", "-1", "--format=%ct"])
        .output()
        .unwrap();
    String::from_utf8(o.stdout).unwrap().trim().parse().unwrap()
}

/// `date -u -d @epoch +%Y-%m-%dT%H:%M:%SZ` (GNU date: an independent formatter).
fn gnu_date(epoch: i64) -> String {
    let o = Command::new("date")
        .args(["-u", "-d", &format!("@{epoch}"), "+%Y-%m-%dT%H:%M:%SZ"])
        .output()
        .unwrap();
    String::from_utf8(o.stdout).unwrap().trim().to_owned()
}

#[test]
fn two_packaging_runs_write_identical_bytes() {
    if !built() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    // Different umask, time zone, locale and working conditions; the stamp from git.
    package(&a, "umask 022;", &[("TZ", "UTC")], &["SOURCE_DATE_EPOCH"]);
    package(
        &b,
        "umask 077;",
        &[("TZ", "Pacific/Chatham"), ("LC_ALL", "C")],
        &["SOURCE_DATE_EPOCH"],
    );
    let when = 1_000_000_000; // 2001-09-09T01:46:40Z
    package(&c, "", &[("SOURCE_DATE_EPOCH", "1000000000")], &[]);
    for s in fmus::all() {
        let file = format!("{}.fmu", s.model_identifier());
        let (fa, fb, fc) = (a.join(&file), b.join(&file), c.join(&file));
        let bytes_a = fs::read(&fa).unwrap();
        assert!(bytes_a == fs::read(&fb).unwrap(), "{file}: two runs differ");
        let xml =
            |p: &Path| String::from_utf8(read_entry(p, "modelDescription.xml").unwrap()).unwrap();
        let doc_a = model_description::parse(&xml(&fa)).unwrap();
        assert_eq!(
            doc_a.generation_date_and_time.as_deref(),
            Some(gnu_date(git_commit_time()).as_str()),
            "{file}: the date is the last commit's"
        );
        let doc_c = model_description::parse(&xml(&fc)).unwrap();
        assert_eq!(
            doc_c.generation_date_and_time.as_deref(),
            Some(gnu_date(when).as_str()),
            "{file}: SOURCE_DATE_EPOCH wins"
        );
        // The date changes the archive but not the GUID (nor anything but the stamps).
        assert_eq!(doc_a.guid, doc_c.guid);
        assert!(bytes_a != fs::read(&fc).unwrap());
        let mut zip = zip::ZipArchive::new(File::open(&fc).unwrap()).unwrap();
        for i in 0..zip.len() {
            let f = zip.by_index(i).unwrap();
            let t = f.last_modified().unwrap();
            assert_eq!(
                (
                    t.year(),
                    t.month(),
                    t.day(),
                    t.hour(),
                    t.minute(),
                    t.second()
                ),
                (2001, 9, 9, 1, 46, 40),
                "{}",
                f.name()
            );
            let mode = f.unix_mode().unwrap() & 0o777;
            let want = if f.name().starts_with("binaries/") {
                0o755
            } else {
                0o644
            };
            assert_eq!(mode, want, "{}", f.name());
        }
    }
}

#[test]
fn packaged_licences_are_the_crates_own_files() {
    let ws = Workspace::from_env();
    let meta = licenses::metadata(&ws).unwrap();
    let project = fs::read(ws.root.join("LICENSE")).unwrap();
    for s in fmus::all() {
        let path = ws.packaged_fmu(&s);
        if !path.exists() {
            assert!(!common::require(), "{} missing", path.display());
            continue;
        }
        assert_eq!(
            read_entry(&path, "documentation/licenses/LICENSE.txt").as_deref(),
            Some(project.as_slice())
        );
        let index =
            String::from_utf8(read_entry(&path, "documentation/licenses/README.txt").unwrap())
                .unwrap();
        let names = common::entry_list(&path);
        // Oracle from the binary itself: every crate whose source path is in the library
        // (panic locations name their files) has its licence listed.
        let so = read_entry(
            &path,
            &format!("binaries/linux64/{}.so", s.model_identifier()),
        )
        .unwrap();
        let text = String::from_utf8_lossy(&so);
        let mut in_binary = BTreeSet::new();
        for (at, _) in text.match_indices("registry/src/") {
            let rest = &text[at + "registry/src/".len()..];
            if let Some(krate) = rest.split('/').nth(1) {
                in_binary.insert(krate.to_owned());
            }
        }
        assert!(in_binary.len() >= 2, "{in_binary:?}");
        for k in &in_binary {
            assert!(
                names
                    .iter()
                    .any(|n| n.starts_with(&format!("documentation/licenses/{k}/"))),
                "{}: {k} is in the binary but has no licence folder",
                s.model_identifier()
            );
        }
        let mut expected_files = BTreeSet::new();
        for p in meta.packages.iter().filter(|p| {
            licenses::crates_of(&meta, s.package)
                .unwrap()
                .iter()
                .any(|c| c.name == p.name && c.version == p.version && !c.workspace)
        }) {
            let lic = p.license.as_deref().unwrap();
            assert!(
                index.contains(&format!("{} {}", p.name, p.version)) && index.contains(lic),
                "{}: README.txt lacks {} {} ({lic})",
                s.model_identifier(),
                p.name,
                p.version
            );
            let dir = p.manifest_path.parent().unwrap();
            for e in fs::read_dir(dir).unwrap().flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if licenses::is_license_file(&n) && e.path().is_file() {
                    let entry = format!("documentation/licenses/{}-{}/{n}", p.name, p.version);
                    assert_eq!(
                        read_entry(&path, &entry),
                        Some(fs::read(e.path()).unwrap()),
                        "{entry}"
                    );
                    expected_files.insert(entry);
                }
            }
        }
        let packed: BTreeSet<String> = names
            .into_iter()
            .filter(|n| n.starts_with("documentation/licenses/") && n.matches('/').count() == 3)
            .collect();
        assert_eq!(packed, expected_files, "{}", s.model_identifier());
    }
}
