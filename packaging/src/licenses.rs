//! `documentation/licenses/` of an FMU, generated from `cargo metadata`: the project's
//! licence text (the repository's `LICENSE`) and, for every crate whose code is in the
//! binary, its licence expression and the licence files it ships (`LICENSE*`, `LICENCE*`,
//! `COPYING*`, `COPYRIGHT*`, `NOTICE*`, `UNLICENSE*` next to its `Cargo.toml`, and its
//! `license-file`). Nothing here is kept by hand: a new dependency brings its texts along.
//!
//! "In the binary" means reachable from the model's package over normal (not dev, not
//! build) dependencies for `x86_64-unknown-linux-gnu` in cargo metadata's resolve, whose
//! features are those of the whole workspace: the list may hold a crate or two that the
//! features of the FMU build leave out (the safe side), never fewer. Procedural-macro crates run in the
//! compiler, but their expansions are compiled in, so they are listed too (their own
//! dependencies, such as syn, are not: none of their code reaches the binary).

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Deserialize;

use crate::build::TARGET;
use crate::Workspace;

/// The archive folder of the licence texts.
pub const LICENSE_DIR: &str = "documentation/licenses";

/// The repository file with the project's licence text.
pub const PROJECT_LICENSE_FILE: &str = "LICENSE";

/// The subset of `cargo metadata --format-version 1` read here.
#[derive(Debug, Deserialize)]
pub struct Metadata {
    pub packages: Vec<Package>,
    pub resolve: Option<Resolve>,
    pub workspace_members: Vec<String>,
}

#[derive(Debug, Deserialize)]
pub struct Package {
    pub id: String,
    pub name: String,
    pub version: String,
    pub license: Option<String>,
    pub license_file: Option<String>,
    pub manifest_path: PathBuf,
    pub targets: Vec<Target>,
}

#[derive(Debug, Deserialize)]
pub struct Target {
    pub kind: Vec<String>,
}

#[derive(Debug, Deserialize)]
pub struct Resolve {
    pub nodes: Vec<Node>,
}

#[derive(Debug, Deserialize)]
pub struct Node {
    pub id: String,
    pub deps: Vec<NodeDep>,
}

#[derive(Debug, Deserialize)]
pub struct NodeDep {
    pub pkg: String,
    pub dep_kinds: Vec<DepKind>,
}

#[derive(Debug, Deserialize)]
pub struct DepKind {
    /// `None` for a normal dependency, `"dev"` or `"build"` otherwise.
    pub kind: Option<String>,
}

/// One crate of an FMU's binary and its licence.
#[derive(Debug, Clone, PartialEq)]
pub struct CrateLicense {
    pub name: String,
    pub version: String,
    /// The SPDX expression of `Cargo.toml`'s `license` (or `None` if the crate gives
    /// only a `license-file`, or nothing).
    pub license: Option<String>,
    /// A procedural macro (runs in the compiler; its expansions are compiled in).
    pub proc_macro: bool,
    /// A crate of this workspace (covered by the project's licence).
    pub workspace: bool,
    /// The licence files the crate ships: (file name, contents).
    pub files: Vec<(String, Vec<u8>)>,
}

impl CrateLicense {
    /// The archive folder of this crate's files: `<LICENSE_DIR>/<name>-<version>`.
    pub fn dir(&self) -> String {
        format!("{LICENSE_DIR}/{}-{}", self.name, self.version)
    }
}

/// Run `cargo metadata` for the workspace (resolved for the FMU target).
pub fn metadata(ws: &Workspace) -> Result<Metadata, String> {
    let out = Command::new(&ws.cargo)
        .current_dir(&ws.root)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--locked",
            "--filter-platform",
            TARGET,
        ])
        .output()
        .map_err(|e| format!("cannot run cargo metadata: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo metadata failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("cargo metadata output: {e}"))
}

fn is_proc_macro(p: &Package) -> bool {
    p.targets
        .iter()
        .any(|t| t.kind.iter().any(|k| k == "proc-macro"))
}

/// Whether a file name is a licence text by the usual conventions.
pub fn is_license_file(name: &str) -> bool {
    let up = name.to_ascii_uppercase();
    [
        "LICENSE",
        "LICENCE",
        "COPYING",
        "COPYRIGHT",
        "NOTICE",
        "UNLICENSE",
    ]
    .iter()
    .any(|p| up.starts_with(p))
}

/// The licence files of the crate whose manifest is `manifest`, sorted by name.
fn license_files(
    manifest: &Path,
    license_file: Option<&str>,
) -> Result<Vec<(String, Vec<u8>)>, String> {
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let mut found: BTreeMap<String, PathBuf> = BTreeMap::new();
    let entries = fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if is_license_file(&name) && e.path().is_file() {
            found.insert(name, e.path());
        }
    }
    if let Some(lf) = license_file {
        let p = dir.join(lf);
        if p.is_file() {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| lf.to_owned());
            found.insert(name, p);
        }
    }
    found
        .into_iter()
        .map(|(name, path)| {
            fs::read(&path)
                .map(|b| (name, b))
                .map_err(|e| format!("cannot read {}: {e}", path.display()))
        })
        .collect()
}

/// The crates in the binary of workspace package `package`, sorted by name and version
/// (the workspace's own crates included, marked, without files: the project's licence
/// covers them).
pub fn crates_of(md: &Metadata, package: &str) -> Result<Vec<CrateLicense>, String> {
    let by_id: HashMap<&str, &Package> = md.packages.iter().map(|p| (p.id.as_str(), p)).collect();
    let resolve = md
        .resolve
        .as_ref()
        .ok_or("cargo metadata has no dependency resolution")?;
    let nodes: HashMap<&str, &Node> = resolve.nodes.iter().map(|n| (n.id.as_str(), n)).collect();
    let root = md
        .packages
        .iter()
        .find(|p| p.name == package && md.workspace_members.contains(&p.id))
        .ok_or_else(|| format!("package {package} is not in the workspace"))?;
    let mut seen: BTreeSet<&str> = BTreeSet::new();
    let mut stack = vec![root.id.as_str()];
    while let Some(id) = stack.pop() {
        if !seen.insert(id) {
            continue;
        }
        let pkg = by_id
            .get(id)
            .ok_or_else(|| format!("unknown package {id}"))?;
        if is_proc_macro(pkg) {
            continue; // its dependencies run in the compiler only
        }
        let node = nodes.get(id).ok_or_else(|| format!("{id} not resolved"))?;
        for d in &node.deps {
            if d.dep_kinds.iter().any(|k| k.kind.is_none()) {
                stack.push(d.pkg.as_str());
            }
        }
    }
    let mut out = Vec::new();
    for id in seen {
        let p = by_id[id];
        let workspace = md.workspace_members.iter().any(|m| m == id);
        let files = if workspace {
            Vec::new()
        } else {
            license_files(&p.manifest_path, p.license_file.as_deref())?
        };
        out.push(CrateLicense {
            name: p.name.clone(),
            version: p.version.clone(),
            license: p.license.clone(),
            proc_macro: is_proc_macro(p),
            workspace,
            files,
        });
    }
    out.sort_by(|a, b| (&a.name, &a.version).cmp(&(&b.name, &b.version)));
    Ok(out)
}

/// The `documentation/licenses/` entries of one FMU: `README.txt` (the index),
/// `LICENSE.txt` (the project's licence, from `project_license`) and one folder per
/// third-party crate with its files. Sorted by archive path.
pub fn entries(
    model_identifier: &str,
    project_license_expr: &str,
    project_license: &[u8],
    crates: &[CrateLicense],
) -> Vec<(String, Vec<u8>)> {
    let mut index = String::new();
    let _ = writeln!(
        index,
        "Licences of {model_identifier}.fmu\n\n\
         The project (the crates marked \"this project\" below): {project_license_expr}, \
         text in LICENSE.txt.\n\
         Every other crate whose code is in binaries/linux64 follows, with the licence \
         expression its Cargo.toml declares and the licence files it ships (in the folder \
         <crate>-<version>/). Generated from `cargo metadata` when the FMU was packaged.\n\
         \"proc-macro\": a procedural macro, run by the compiler; its expansions are in \
         the binary. (Features are resolved for the whole workspace, so a crate or two may \
         be listed that this binary's features leave out.)\n\
         The binary also links the GNU C library (libc.so.6, libm.so.6, ...) of the \
         machine it runs on: LGPL-2.1-or-later, dynamically linked, not shipped here.\n"
    );
    let third: Vec<&CrateLicense> = crates.iter().filter(|c| !c.workspace).collect();
    let _ = writeln!(
        index,
        "{} crates of this project, {} third-party crates.\n",
        crates.len() - third.len(),
        third.len()
    );
    let w = crates
        .iter()
        .map(|c| c.name.len() + c.version.len() + 1)
        .max()
        .unwrap_or(0);
    for c in crates {
        let id = format!("{} {}", c.name, c.version);
        let lic = c.license.as_deref().unwrap_or("(no licence expression)");
        let files = if c.workspace {
            "this project: LICENSE.txt".to_owned()
        } else if c.files.is_empty() {
            "NO LICENCE FILE in the published crate: only the expression applies".to_owned()
        } else {
            let names: Vec<&str> = c.files.iter().map(|(n, _)| n.as_str()).collect();
            format!("{}-{}/: {}", c.name, c.version, names.join(", "))
        };
        let pm = if c.proc_macro { " [proc-macro]" } else { "" };
        let _ = writeln!(index, "{id:<w$}  {lic}{pm}\n{:<w$}  {files}", "");
    }
    let mut out = vec![
        (format!("{LICENSE_DIR}/README.txt"), index.into_bytes()),
        (
            format!("{LICENSE_DIR}/LICENSE.txt"),
            project_license.to_vec(),
        ),
    ];
    for c in third {
        for (name, bytes) in &c.files {
            out.push((format!("{}/{name}", c.dir()), bytes.clone()));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}
