//! A second, independent FMI 2.0 importer for the test-suite: the `fmi` crate (rust-fmi, import
//! side). It loads the packaged FMUs exactly as a third-party Rust tool would, runs them, and
//! writes every output at every communication point to a CSV that `tests/test_second_importer.py`
//! compares with the same run through fmpy.
//!
//! Usage:
//!   rust-import plant   PLANT.fmu OUT.csv [--stop S] [--step H] [--set-plant NAME=VALUE]...
//!   rust-import coupled PLANT.fmu CTRL.fmu OUT.csv [--stop S] [--step H]
//!                       [--set-plant NAME=VALUE]... [--set-ctrl NAME=VALUE]...
//!   rust-import abuse   FMU.fmu REPORT.txt
//!
//! `abuse` drives one FMU through refused calls (unknown value references, NaN inputs, bad
//! step sizes and communication points, corrupted serialized states) and the FMU-state round
//! trip, through this importer's API; each refusal must come back as an error, and the
//! instance must reset and run again. It is meant to run under valgrind's memcheck.
//!
//! `coupled` wires the two FMUs as the closed-loop contract's `coupling` says
//! (contract/closed_loop.json, compiled in; the README's "Coupling") and the harness couples them
//! (python/truckroll/cosim.py, Jacobi), in this order per communication step `t -> t + h` (the
//! Python side does exactly the same):
//!   1. read the plant's and the controller's outputs (at t)
//!   2. plant outputs -> controller inputs, `Y_ref` = 0; controller outputs -> plant inputs
//!   3. plant `doStep(t, h)`, then controller `doStep(t, h)`
//!   4. record plant and controller outputs (at t + h)
//!
//! Floats are written with Rust's shortest round-trip formatting, so the CSV carries the exact
//! bits of every value.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::process::ExitCode;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, Fmi2ModelDescription, ScalarVariableElement};
use fmi::traits::{FmiImport, FmiInstance, FmiStatus};

/// Prints the FMU's log messages (which the `fmi` crate forwards to the `log` facade) to stderr.
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() <= log::Level::Info
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            eprintln!("[{}] {}", r.level(), r.args());
        }
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

type Res<T> = Result<T, String>;

/// The type of a scalar variable, as far as this importer needs it.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Ty {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Debug)]
struct Var {
    name: String,
    vr: u32,
    ty: Ty,
}

/// One loaded and instantiated FMU with its output list.
struct Fmu {
    /// Kept alive: the extracted archive and the shared library live as long as this.
    _import: Fmi2Import,
    inst: InstanceCS,
    /// Every Real/Integer/Boolean variable by name.
    vars: HashMap<String, Var>,
    outputs: Vec<Var>,
    inputs: Vec<String>,
}

/// The variables of a model description by name (String variables are left out).
fn variables(md: &Fmi2ModelDescription) -> HashMap<String, Var> {
    md.get_model_variables()
        .filter_map(|sv| {
            let ty = match sv.elem {
                ScalarVariableElement::Real(_) => Ty::Real,
                ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                    Ty::Integer
                }
                ScalarVariableElement::Boolean(_) => Ty::Boolean,
                ScalarVariableElement::String => return None,
            };
            let v = Var {
                name: sv.name.clone(),
                vr: sv.value_reference,
                ty,
            };
            Some((sv.name.clone(), v))
        })
        .collect()
}

fn check<T, E: std::fmt::Debug>(what: &str, r: Result<T, E>) -> Res<T> {
    r.map_err(|e| format!("{what}: {e:?}"))
}

impl Fmu {
    fn load(path: &str, instance_name: &str) -> Res<Fmu> {
        let import: Fmi2Import =
            check("import", fmi::import::from_path(path)).map_err(|e| format!("{path}: {e}"))?;
        let md = import.model_description();
        let vars = variables(md);
        let outputs = md
            .get_model_variables()
            .filter(|v| v.causality == Causality::Output)
            .filter_map(|v| vars.get(&v.name).cloned())
            .collect();
        let inputs = md
            .get_model_variables()
            .filter(|v| v.causality == Causality::Input)
            .map(|v| v.name.clone())
            .collect();
        let inst = check(
            "instantiate_cs",
            import.instantiate_cs(instance_name, false, true),
        )?;
        Ok(Fmu {
            _import: import,
            inst,
            vars,
            outputs,
            inputs,
        })
    }

    fn var(&self, name: &str) -> Res<Var> {
        self.vars
            .get(name)
            .cloned()
            .ok_or_else(|| format!("no variable {name}"))
    }

    fn set_str(&mut self, name: &str, value: &str) -> Res<()> {
        let v = self.var(name)?;
        let bad = |e: String| format!("{name}={value}: {e}");
        match v.ty {
            Ty::Real => {
                let x: f64 = value.parse().map_err(|e| bad(format!("{e}")))?;
                self.set_real(&v, x)
            }
            Ty::Integer => {
                let x: i32 = value.parse().map_err(|e| bad(format!("{e}")))?;
                check(name, self.inst.set_integer(&[v.vr], &[x])).map(|_| ())
            }
            Ty::Boolean => {
                let x = match value {
                    "1" | "true" | "True" => 1,
                    "0" | "false" | "False" => 0,
                    _ => return Err(bad("not a Boolean".into())),
                };
                check(name, self.inst.set_boolean(&[v.vr], &[x])).map(|_| ())
            }
        }
    }

    fn set_real(&mut self, v: &Var, x: f64) -> Res<()> {
        check(&v.name, Common::set_real(&mut self.inst, &[v.vr], &[x])).map(|_| ())
    }

    fn get_real(&mut self, v: &Var) -> Res<f64> {
        let mut out = [0.0];
        check(&v.name, Common::get_real(&mut self.inst, &[v.vr], &mut out))?;
        Ok(out[0])
    }

    fn init(&mut self, sets: &[(String, String)]) -> Res<()> {
        for (k, v) in sets {
            self.set_str(k, v)?;
        }
        check(
            "enterInitializationMode",
            FmiInstance::enter_initialization_mode(&mut self.inst, None, 0.0, None),
        )?;
        check(
            "exitInitializationMode",
            FmiInstance::exit_initialization_mode(&mut self.inst),
        )?;
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64) -> Res<()> {
        check("doStep", self.inst.do_step(t, h, true)).map(|_| ())
    }

    /// Appends every output value, in model-description order, to `row`.
    fn record(&mut self, row: &mut String) -> Res<()> {
        for v in self.outputs.clone() {
            match v.ty {
                Ty::Real => {
                    let x = self.get_real(&v)?;
                    let _ = write!(row, ",{x:?}");
                }
                Ty::Integer => {
                    let mut o = [0];
                    check(&v.name, self.inst.get_integer(&[v.vr], &mut o))?;
                    let _ = write!(row, ",{}", o[0]);
                }
                Ty::Boolean => {
                    let mut o = [0];
                    check(&v.name, self.inst.get_boolean(&[v.vr], &mut o))?;
                    let _ = write!(row, ",{}", i32::from(o[0] != 0));
                }
            }
        }
        Ok(())
    }

    fn header(&self, prefix: &str, head: &mut String) {
        for v in &self.outputs {
            let _ = write!(head, ",{prefix}{}", v.name);
        }
    }
}

/// The closed-loop contract of the repository: its `coupling` is the one the Rust driver
/// (tools/src/contract.rs) and the fmpy harness (python/truckroll/contract.py) read too.
const CONTRACT: &str = include_str!("../../../contract/closed_loop.json");
const CONTRACT_PATH: &str = "contract/closed_loop.json";

/// What `coupled` takes from the contract: plant output -> controller input and controller
/// output -> plant input pairs, the reference input (set to 0) and the default step.
struct Wiring {
    plant_to_ctrl: Vec<(String, String)>,
    ctrl_to_plant: Vec<(String, String)>,
    reference_input: String,
    step: f64,
}

fn wiring() -> Res<Wiring> {
    let v: serde_json::Value =
        serde_json::from_str(CONTRACT).map_err(|e| format!("{CONTRACT_PATH}: {e}"))?;
    let c = &v["coupling"];
    let links = |key: &str| -> Res<Vec<(String, String)>> {
        let bad = || format!("{CONTRACT_PATH}: coupling.{key} is no list of [output, input] pairs");
        let list = c[key].as_array().ok_or_else(bad)?;
        list.iter()
            .map(|p| match p.as_array().map(|a| a.as_slice()) {
                Some([a, b]) => match (a.as_str(), b.as_str()) {
                    (Some(a), Some(b)) => Ok((a.to_string(), b.to_string())),
                    _ => Err(bad()),
                },
                _ => Err(bad()),
            })
            .collect()
    };
    Ok(Wiring {
        plant_to_ctrl: links("plant_to_controller")?,
        ctrl_to_plant: links("controller_to_plant")?,
        reference_input: c["reference_input"]
            .as_str()
            .ok_or(format!(
                "{CONTRACT_PATH}: coupling.reference_input is no name"
            ))?
            .to_string(),
        step: c["communication_step_s"].as_f64().ok_or(format!(
            "{CONTRACT_PATH}: coupling.communication_step_s is no number"
        ))?,
    })
}

struct Args {
    mode: String,
    fmus: Vec<String>,
    out: String,
    stop: f64,
    step: f64,
    set_plant: Vec<(String, String)>,
    set_ctrl: Vec<(String, String)>,
}

fn parse_args() -> Res<Args> {
    let mut it = std::env::args().skip(1);
    let mode = it.next().ok_or("missing mode (plant | coupled)")?;
    let n_fmus = match mode.as_str() {
        "plant" => 1,
        "coupled" => 2,
        "abuse" => 1,
        m => return Err(format!("unknown mode {m}")),
    };
    let mut pos = Vec::new();
    let (mut stop, mut step) = (3.0, wiring()?.step);
    let (mut set_plant, mut set_ctrl) = (Vec::new(), Vec::new());
    while let Some(a) = it.next() {
        let mut val = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--stop" => stop = val()?.parse().map_err(|e| format!("--stop: {e}"))?,
            "--step" => step = val()?.parse().map_err(|e| format!("--step: {e}"))?,
            "--set-plant" | "--set-ctrl" => {
                let kv = val()?;
                let (k, v) = kv
                    .split_once('=')
                    .ok_or(format!("{kv}: expected NAME=VALUE"))?;
                let pair = (k.to_string(), v.to_string());
                if a == "--set-plant" {
                    set_plant.push(pair)
                } else {
                    set_ctrl.push(pair)
                }
            }
            _ => pos.push(a),
        }
    }
    if pos.len() != n_fmus + 1 {
        return Err(format!(
            "{mode}: expected {n_fmus} FMU path(s) and an output CSV"
        ));
    }
    let out = pos.pop().unwrap_or_default();
    Ok(Args {
        mode,
        fmus: pos,
        out,
        stop,
        step,
        set_plant,
        set_ctrl,
    })
}

/// Expect a refusal: `Err` from the call.
fn refused<T, E>(what: &str, r: Result<T, E>, report: &mut String) -> Res<()> {
    match r {
        Err(_) => {
            let _ = writeln!(report, "refused as expected: {what}");
            Ok(())
        }
        Ok(_) => Err(format!("{what} was accepted")),
    }
}

fn abuse(a: &Args) -> Res<()> {
    let mut f = Fmu::load(&a.fmus[0], "abuse")?;
    let mut report = String::new();
    let real_in = f
        .vars
        .values()
        .find(|v| v.ty == Ty::Real && f.inputs.contains(&v.name))
        .cloned()
        .ok_or("no Real input")?;
    let restart = |f: &mut Fmu| -> Res<()> {
        check("reset", Common::reset(&mut f.inst))?;
        f.init(&[])?;
        for k in 0..3 {
            f.step(k as f64 * 0.01, 0.01)?;
        }
        Ok(())
    };
    f.init(&[])?;
    for k in 0..5 {
        f.step(k as f64 * 0.01, 0.01)?;
    }
    let t = 0.05;
    refused(
        "GetReal(unknown vr)",
        Common::get_real(&mut f.inst, &[u32::MAX], &mut [0.0]),
        &mut report,
    )?;
    restart(&mut f)?;
    refused(
        "SetReal(NaN)",
        Common::set_real(&mut f.inst, &[real_in.vr], &[f64::NAN]),
        &mut report,
    )?;
    restart(&mut f)?;
    refused(
        "DoStep(h = 0)",
        f.inst.do_step(0.03, 0.0, true),
        &mut report,
    )?;
    restart(&mut f)?;
    refused(
        "DoStep(h < 0)",
        f.inst.do_step(0.03, -0.01, true),
        &mut report,
    )?;
    restart(&mut f)?;
    refused(
        "DoStep(wrong t)",
        f.inst.do_step(t + 1.0, 0.01, true),
        &mut report,
    )?;
    restart(&mut f)?;

    // FMU state: get, serialize, run, deserialize, replay; then corrupted bytes.
    let s = check("get_fmu_state", f.inst.get_fmu_state())?;
    let bytes = check("serialize", f.inst.serialize_fmu_state(&s))?;
    let probe = f
        .outputs
        .iter()
        .find(|v| v.ty == Ty::Real)
        .cloned()
        .ok_or("no Real output")?;
    let mut first = Vec::new();
    for k in 3..23 {
        f.step(k as f64 * 0.01, 0.01)?;
        first.push(f.get_real(&probe)?);
    }
    let s2 = check("deserialize", f.inst.deserialize_fmu_state(&bytes))?;
    check("set_fmu_state", f.inst.set_fmu_state(&s2).ok())?;
    for (i, k) in (3..23).enumerate() {
        f.step(k as f64 * 0.01, 0.01)?;
        let x = f.get_real(&probe)?;
        if x.to_bits() != first[i].to_bits() {
            return Err(format!(
                "replay after deserialize differs at step {k}: {x} vs {}",
                first[i]
            ));
        }
    }
    let _ = writeln!(
        report,
        "state round trip replays bit for bit ({} bytes)",
        bytes.len()
    );
    for pos in [0, bytes.len() / 2, bytes.len() - 1] {
        let mut bad = bytes.clone();
        bad[pos] ^= 0x5a;
        refused(
            &format!("deserialize(byte {pos} flipped)"),
            f.inst.deserialize_fmu_state(&bad),
            &mut report,
        )?;
        restart(&mut f)?;
    }
    refused(
        "deserialize(truncated)",
        f.inst.deserialize_fmu_state(&bytes[..bytes.len() / 2]),
        &mut report,
    )?;
    restart(&mut f)?;
    std::fs::write(&a.out, report).map_err(|e| format!("{}: {e}", a.out))?;
    eprintln!(
        "abuse: every refusal came back as an error; report in {}",
        a.out
    );
    Ok(())
}

fn run(a: &Args) -> Res<()> {
    if a.mode == "abuse" {
        return abuse(a);
    }
    let mut plant = Fmu::load(&a.fmus[0], "plant")?;
    plant.init(&a.set_plant)?;
    let mut ctrl = match a.fmus.get(1) {
        Some(p) => {
            let mut c = Fmu::load(p, "ctrl")?;
            c.init(&a.set_ctrl)?;
            Some(c)
        }
        None => None,
    };
    let mut wiring_in = Vec::new();
    let mut wiring_out = Vec::new();
    let mut y_ref = None;
    if let Some(c) = &ctrl {
        let w = wiring()?;
        for (p, q) in &w.plant_to_ctrl {
            wiring_in.push((plant.var(p)?, c.var(q)?));
        }
        for (q, p) in &w.ctrl_to_plant {
            wiring_out.push((c.var(q)?, plant.var(p)?));
        }
        y_ref = Some(c.var(&w.reference_input)?);
    }

    let mut csv = String::from("time");
    plant.header("", &mut csv);
    if let Some(c) = &ctrl {
        c.header("ctrl.", &mut csv);
    }
    csv.push('\n');

    let n = (a.stop / a.step).round() as usize;
    let record = |t: f64, plant: &mut Fmu, ctrl: &mut Option<Fmu>, csv: &mut String| {
        let mut row = format!("{t:?}");
        plant.record(&mut row)?;
        if let Some(c) = ctrl {
            c.record(&mut row)?;
        }
        csv.push_str(&row);
        csv.push('\n');
        Res::Ok(())
    };
    record(0.0, &mut plant, &mut ctrl, &mut csv)?;
    for k in 0..n {
        // The communication point as the Python side computes it: k * h (no accumulation).
        let t = k as f64 * a.step;
        if let Some(c) = ctrl.as_mut() {
            // Jacobi: both FMUs' outputs at t are read before either steps
            let mut to_ctrl = Vec::with_capacity(wiring_in.len());
            for (p, q) in &wiring_in {
                to_ctrl.push((q, plant.get_real(p)?));
            }
            let mut to_plant = Vec::with_capacity(wiring_out.len());
            for (q, p) in &wiring_out {
                to_plant.push((p, c.get_real(q)?));
            }
            for (q, x) in to_ctrl {
                c.set_real(q, x)?;
            }
            if let Some(y) = &y_ref {
                c.set_real(y, 0.0)?;
            }
            for (p, x) in to_plant {
                plant.set_real(p, x)?;
            }
        }
        plant.step(t, a.step)?;
        if let Some(c) = ctrl.as_mut() {
            c.step(t, a.step)?;
        }
        record((k + 1) as f64 * a.step, &mut plant, &mut ctrl, &mut csv)?;
    }
    std::fs::write(&a.out, csv).map_err(|e| format!("{}: {e}", a.out))?;
    eprintln!("{}: {} steps written to {}", a.mode, n, a.out);
    Ok(())
}

fn main() -> ExitCode {
    let _ = log::set_logger(&LOGGER).map(|()| log::set_max_level(log::LevelFilter::Info));
    match parse_args().and_then(|a| run(&a)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rust-import: {e}");
            ExitCode::FAILURE
        }
    }
}
