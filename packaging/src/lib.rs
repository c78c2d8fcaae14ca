//! Packaging: build the model crates' shared libraries and zip each FMU
//! (`target/fmu/<modelIdentifier>.fmu`). The binary (`cargo run --release -p packaging`)
//! is a thin wrapper around [`run`].
//!
//! Each FMU carries, besides `modelDescription.xml` and `binaries/linux64/<id>.so`:
//! `documentation/index.html` (the variable tables, how to connect it to a truck, the
//! reference result), `documentation/closed_loop.svg` and `documentation/result.svg`,
//! `documentation/licenses/` ([`licenses`]) and the reference result under
//! `extra/org.fmi-standard.fmi-ls-ref/` ([`reference`]). Two runs on one commit write
//! byte-identical archives: the one time stamp is the commit's ([`stamp`]).

mod archive;
mod build;
pub mod coupling;
pub mod docpage;
pub mod fmus;
pub mod licenses;
pub mod reference;
pub mod stamp;
pub mod svg;

use std::collections::HashMap;
use std::fs;
use std::path::PathBuf;

pub use archive::{
    check_shared_object, entry_names, write_fmu, write_fmu_with, Extras, WrittenFmu,
    REQUIRED_EXPORTS,
};
pub use build::{Toolchain, Workspace, PORTABLE_GLIBC, PROFILE, TARGET};
pub use fmus::FmuSpec;

use coupling::Side;

/// Command-line options.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// Package only the FMU with this modelIdentifier.
    pub only: Option<String>,
    /// Output directory (default `<target>/fmu`).
    pub out: Option<PathBuf>,
    /// Skip the nested cargo build (use the existing shared objects).
    pub no_build: bool,
    /// Link with the host's toolchain and glibc instead of the portable zig build.
    pub native: bool,
}

impl Options {
    /// The toolchain these options select.
    pub fn toolchain(&self) -> Toolchain {
        if self.native {
            Toolchain::Native
        } else {
            Toolchain::Portable
        }
    }
}

pub const USAGE: &str = "usage: cargo run --release -p packaging -- [--only MODEL_IDENTIFIER] \
[--out DIR] [--no-build] [--native]";

/// Parse `--only X`, `--out DIR`, `--no-build`, `--native`, `--help`.
pub fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Options, String> {
    let mut o = Options::default();
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--only" => o.only = Some(it.next().ok_or("--only needs a model identifier")?),
            "--out" => o.out = Some(PathBuf::from(it.next().ok_or("--out needs a directory")?)),
            "--no-build" => o.no_build = true,
            "--native" => o.native = true,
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
        ws.build(specs, opts.toolchain())?;
        ws.strip(specs, opts.toolchain())?;
    }
    let out = opts.out.clone().unwrap_or_else(|| ws.fmu_dir());
    let extras = extras(ws, specs)?;
    specs
        .iter()
        .map(|s| {
            let md = (s.model_description)();
            let so = ws.shared_object(s, opts.toolchain());
            write_fmu_with(&md, &so, &out, &extras[md.model_identifier])
        })
        .collect()
}

/// The panels of `documentation/result.svg` for each side of the loop.
fn panels(side: Side) -> Vec<svg::Panel> {
    let p = |name, label, factor| svg::Panel {
        name,
        label,
        factor,
    };
    let deg = 180.0 / std::f64::consts::PI;
    match side {
        Side::Plant => vec![
            p("LTR", "LTR (load transfer ratio) [-]", 1.0),
            p("roll_angle", "roll_angle [deg]", deg),
            p("wind_speed_total", "wind_speed_total [km/h]", 3.6),
            p(
                "delta_f_actual",
                "delta_f_actual (front road-wheel steer) [deg]",
                deg,
            ),
        ],
        Side::Controller => vec![
            p("delta_f_cmd", "delta_f_cmd [deg]", deg),
            p("LTR_est", "LTR_est [-]", 1.0),
            p("wind_force_est", "wind_force_est [kN]", 1e-3),
            p("bank_angle_est", "bank_angle_est [deg]", deg),
        ],
    }
}

/// Everything each FMU of `specs` carries besides its model description and binary: the
/// date, the licences, and for the FMUs of the loop the coupling documentation, the
/// figures and the reference result (one closed-loop run shared by both).
pub fn extras(ws: &Workspace, specs: &[FmuSpec]) -> Result<HashMap<&'static str, Extras>, String> {
    let stamp = stamp::source_date(&ws.root)?;
    match &stamp {
        Some(s) => eprintln!("packaging: time stamp {} ({})", s.epoch, s.source),
        None => {
            eprintln!("packaging: no SOURCE_DATE_EPOCH and no git commit: no generationDateAndTime")
        }
    }
    let date = stamp.map(|s| stamp::xml_date_time(s.epoch)).transpose()?;
    let zip_time = stamp::zip_date_time(stamp.map(|s| s.epoch));
    let meta = licenses::metadata(ws)?;
    let license_path = ws.root.join(licenses::PROJECT_LICENSE_FILE);
    let project_license = fs::read(&license_path).map_err(|e| {
        format!(
            "cannot read the project licence {}: {e}",
            license_path.display()
        )
    })?;
    let loop_run = if specs.iter().any(|s| s.side.is_some()) {
        Some(reference::closed_loop::<
            fmu_plant::TruckPlant,
            fmu_controller::RolloverController,
        >()?)
    } else {
        None
    };
    let all = fmus::all();
    let table = |side: Side| {
        all.iter()
            .find(|s| s.side == Some(side))
            .map(|s| (s.model_description)())
            .ok_or_else(|| format!("no FMU for {side:?}"))
    };
    let mut out = HashMap::new();
    for s in specs {
        let md = (s.model_description)();
        let crates = licenses::crates_of(&meta, s.package)?;
        let expr = crates
            .iter()
            .find(|c| c.name == s.package)
            .and_then(|c| c.license.clone())
            .ok_or_else(|| format!("{}: no licence in Cargo.toml", s.package))?;
        let mut files = licenses::entries(md.model_identifier, &expr, &project_license, &crates);
        let mut sections = Vec::new();
        if let (Some(side), Some(run)) = (s.side, &loop_run) {
            let trace = match side {
                Side::Plant => &run.plant,
                Side::Controller => &run.controller,
            };
            files.extend(reference::entries(md.model_identifier, trace));
            let plot = svg::plot(
                &format!("{}: reference result", md.model_identifier),
                &trace.time,
                &panels(side),
                |name| trace.column(name).map(|c| c.values.as_slice()),
            );
            files.push((
                format!("documentation/{}", docpage::RESULT_SVG),
                plot.into_bytes(),
            ));
            files.push((
                format!("documentation/{}", docpage::CLOSED_LOOP_SVG),
                svg::closed_loop(coupling::COMMUNICATION_STEP).into_bytes(),
            ));
            sections = docpage::sections(&md, &table(Side::Plant)?, &table(Side::Controller)?);
        }
        out.insert(
            md.model_identifier,
            Extras {
                date: date.clone(),
                zip_time,
                sections,
                files,
            },
        );
    }
    Ok(out)
}
