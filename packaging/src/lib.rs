//! Packaging: build the model crates' shared libraries and zip each FMU
//! (`target/fmu/<modelIdentifier>.fmu`). The binary (`cargo run --release -p packaging`)
//! is a thin wrapper around [`run`].

mod archive;
mod build;
pub mod fmus;

use std::path::PathBuf;

pub use archive::{check_shared_object, entry_names, write_fmu, WrittenFmu, REQUIRED_EXPORTS};
pub use build::Workspace;
pub use fmus::FmuSpec;

/// Command-line options.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// Package only the FMU with this modelIdentifier.
    pub only: Option<String>,
    /// Output directory (default `<target>/fmu`).
    pub out: Option<PathBuf>,
    /// Skip the nested cargo build (use the existing shared objects).
    pub no_build: bool,
}

pub const USAGE: &str =
    "usage: cargo run --release -p packaging -- [--only MODEL_IDENTIFIER] [--out DIR] [--no-build]";

/// Parse `--only X`, `--out DIR`, `--no-build`, `--help`.
pub fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Options, String> {
    let mut o = Options::default();
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--only" => o.only = Some(it.next().ok_or("--only needs a model identifier")?),
            "--out" => o.out = Some(PathBuf::from(it.next().ok_or("--out needs a directory")?)),
            "--no-build" => o.no_build = true,
            "-h" | "--help" => return Err(USAGE.to_owned()),
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok(o)
}

/// The FMUs selected by `only` (all if `None`); an unknown identifier is an error that
/// lists the known ones.
pub fn select(all: Vec<FmuSpec>, only: Option<&str>) -> Result<Vec<FmuSpec>, String> {
    match only {
        None => Ok(all),
        Some(id) => {
            let known: Vec<&str> = all.iter().map(FmuSpec::model_identifier).collect();
            let chosen: Vec<FmuSpec> = all
                .iter()
                .copied()
                .filter(|s| s.model_identifier() == id)
                .collect();
            if chosen.is_empty() {
                Err(format!("unknown FMU {id:?}; known: {}", known.join(", ")))
            } else {
                Ok(chosen)
            }
        }
    }
}

/// Validate every selected table first (nothing is built or written if one fails), then
/// build the shared objects and write the archives.
pub fn run(ws: &Workspace, specs: &[FmuSpec], opts: &Options) -> Result<Vec<WrittenFmu>, String> {
    let mut problems = Vec::new();
    for s in specs {
        let md = (s.model_description)();
        if let Err(p) = model_description::validate(&md) {
            problems.push(format!(
                "{}: the variable table fails FMI 2.0 validation:\n  {}",
                md.model_identifier,
                p.join("\n  ")
            ));
        }
    }
    if !problems.is_empty() {
        return Err(problems.join("\n"));
    }
    if !opts.no_build {
        ws.build(specs)?;
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| ws.target_dir.join("fmu"));
    specs
        .iter()
        .map(|s| write_fmu(&(s.model_description)(), &ws.shared_object(s), &out))
        .collect()
}
