//! The reference result inside each FMU, laid out as the FMI project's Reference FMUs carry
//! theirs (the `org.fmi-standard.fmi-ls-ref` layered standard): `extra/org.fmi-standard.
//! fmi-ls-ref/fmi-ls-manifest.xml` names `<modelIdentifier>_out.csv`, the outputs of the
//! default experiment, here with the inputs of `<modelIdentifier>_in.csv` (both FMUs have
//! inputs; an importer replays them from that file).
//!
//! Both results come from one closed-loop run of the two models themselves, in this
//! process, through the same [`fmi2::Model`] calls the FMI layer makes: the default
//! experiment (0 to 15 s, communication step 0.01 s) of the default truck and the default
//! controller, coupled as [`crate::coupling::LINKS`] says (Jacobi: at each communication
//! point every input is set from the other model's outputs at that point, then both step),
//! with a 220 km/h side wind from 2 s on through the plant's `wind_speed` input. The
//! communication points are `t_k = start + k h` and each step is `t_(k+1) - t_k`, as fmpy's
//! `simulate_fmu` computes them, so replaying an `_in.csv` with fmpy gives the `_out.csv`
//! bit for bit (tests/test_reference_results.py checks that against the packaged FMUs).
//! Deterministic: the models are (the sensor noise is seeded), and the numbers are written
//! as the shortest text that reads back to the same double.

use std::fmt::Write as _;

use fmi2::{InstanceInfo, LogLevel, Logger, Model};
use model_description::{Causality, ModelDescription, VarType, Variable};

use crate::coupling::{Side, LINKS};

/// The archive folder of the reference result.
pub const REF_DIR: &str = "extra/org.fmi-standard.fmi-ls-ref";

/// Outputs left out of the reference: their values are not a function of the inputs
/// (`solve_time` is the MPC's wall-clock time per solve).
pub const NOT_REPRODUCIBLE: [&str; 1] = ["solve_time"];

/// The side wind of the reference run: 220 km/h from `WIND_T0` on [m/s].
pub const WIND_SPEED: f64 = 220.0 / 3.6;
/// When the side wind starts [s].
pub const WIND_T0: f64 = 2.0;

/// One recorded signal: its name and one value per communication point.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: &'static str,
    pub values: Vec<f64>,
    /// How the values are written: Real (shortest round trip), Integer or Boolean (0/1).
    pub kind: ColumnKind,
}

/// The scalar type of a [`Column`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    Real,
    Integer,
    Boolean,
}

/// The inputs and outputs of one FMU over the reference run.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub time: Vec<f64>,
    pub inputs: Vec<Column>,
    pub outputs: Vec<Column>,
}

impl Trace {
    /// The column called `name` (input or output).
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.inputs
            .iter()
            .chain(&self.outputs)
            .find(|c| c.name == name)
    }
}

/// Both traces of the reference run.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    pub plant: Trace,
    pub controller: Trace,
}

/// Collects the models' messages; an error message fails the run.
struct Collect(Vec<String>);

impl Logger for Collect {
    fn log(&mut self, level: LogLevel, msg: &str) {
        if level == LogLevel::Error {
            self.0.push(msg.to_owned());
        }
    }
}

/// One model instance addressed by variable names.
struct Sim<M: Model> {
    m: M,
    md: ModelDescription,
    inputs: Vec<Variable>,
    outputs: Vec<Variable>,
}

fn kind_of(v: &Variable) -> ColumnKind {
    match v.var_type {
        VarType::Real { .. } => ColumnKind::Real,
        VarType::Integer { .. } => ColumnKind::Integer,
        VarType::Boolean { .. } => ColumnKind::Boolean,
    }
}

impl<M: Model> Sim<M> {
    fn new(name: &str) -> Self {
        let md = M::model_description();
        let pick = |c: Causality| -> Vec<Variable> {
            md.variables
                .iter()
                .filter(|v| v.causality == c && !NOT_REPRODUCIBLE.contains(&v.name))
                .cloned()
                .collect()
        };
        let (inputs, outputs) = (pick(Causality::Input), pick(Causality::Output));
        let m = M::new(&InstanceInfo {
            instance_name: name.to_owned(),
            resource_location: String::new(),
        });
        Sim {
            m,
            md,
            inputs,
            outputs,
        }
    }

    fn get(&self, v: &Variable) -> Result<f64, String> {
        let vr = v.value_reference;
        let x = match kind_of(v) {
            ColumnKind::Real => self.m.get_real(vr),
            ColumnKind::Integer => self.m.get_integer(vr).map(f64::from),
            ColumnKind::Boolean => self.m.get_boolean(vr).map(|b| f64::from(u8::from(b))),
        };
        x.ok_or_else(|| format!("{}: cannot read {}", self.md.model_identifier, v.name))
    }

    fn value(&self, name: &str) -> Result<f64, String> {
        let v = self
            .md
            .by_name(name)
            .ok_or_else(|| format!("{}: no variable {name}", self.md.model_identifier))?
            .clone();
        self.get(&v)
    }

    fn set(&mut self, name: &str, x: f64) -> Result<(), String> {
        let v = self
            .md
            .by_name(name)
            .ok_or_else(|| format!("{}: no variable {name}", self.md.model_identifier))?;
        self.m.set_real(v.value_reference, x)
    }

    fn record(&self, trace: &mut Trace) -> Result<(), String> {
        for (vars, cols) in [
            (&self.inputs, &mut trace.inputs),
            (&self.outputs, &mut trace.outputs),
        ] {
            for (v, c) in vars.iter().zip(cols.iter_mut()) {
                c.values.push(self.get(v)?);
            }
        }
        Ok(())
    }

    fn empty_trace(&self) -> Trace {
        let cols = |vars: &[Variable]| -> Vec<Column> {
            vars.iter()
                .map(|v| Column {
                    name: v.name,
                    values: Vec::new(),
                    kind: kind_of(v),
                })
                .collect()
        };
        Trace {
            time: Vec::new(),
            inputs: cols(&self.inputs),
            outputs: cols(&self.outputs),
        }
    }
}

/// The wind input of the reference run at `t`.
pub fn wind_at(t: f64) -> f64 {
    if t >= WIND_T0 {
        WIND_SPEED
    } else {
        0.0
    }
}

/// Run the closed loop of models `P` (the truck) and `C` (the controller) over the
/// plant's default experiment.
pub fn closed_loop<P: Model, C: Model>() -> Result<ClosedLoop, String> {
    let mut plant = Sim::<P>::new("plant");
    let mut ctrl = Sim::<C>::new("controller");
    let de = plant.md.default_experiment.clone();
    let (t0, h) = (de.start_time, de.step_size);
    let n = ((de.stop_time - t0) / h).round() as usize;
    let mut log = Collect(Vec::new());
    plant.m.exit_initialization(t0, &mut log)?;
    ctrl.m.exit_initialization(t0, &mut log)?;
    let mut pt = plant.empty_trace();
    let mut ct = ctrl.empty_trace();
    for k in 0..=n {
        let t = t0 + k as f64 * h;
        // Every input from the other model's outputs at t (Jacobi), then record, then step.
        let mut to_ctrl = Vec::new();
        let mut to_plant = Vec::new();
        for l in LINKS {
            match l.from {
                Side::Plant => to_ctrl.push((l.to_var, plant.value(l.from_var)?)),
                Side::Controller => to_plant.push((l.to_var, ctrl.value(l.from_var)?)),
            }
        }
        for (name, x) in to_ctrl {
            ctrl.set(name, x)?;
        }
        for (name, x) in to_plant {
            plant.set(name, x)?;
        }
        plant.set("wind_speed", wind_at(t))?;
        pt.time.push(t);
        ct.time.push(t);
        plant.record(&mut pt)?;
        ctrl.record(&mut ct)?;
        if k == n {
            break;
        }
        let step = (t0 + (k + 1) as f64 * h) - t;
        ctrl.m.do_step(t, step, &mut log)?;
        plant.m.do_step(t, step, &mut log)?;
        if !log.0.is_empty() {
            return Err(format!("reference run, t = {t}: {}", log.0.join("; ")));
        }
    }
    Ok(ClosedLoop {
        plant: pt,
        controller: ct,
    })
}

/// A Real as the shortest text that reads back to the same double (exponent form for very
/// small or large magnitudes).
pub fn real_text(x: f64) -> String {
    let a = x.abs();
    if x != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A CSV with a `time` column and `cols`, one row per communication point.
pub fn csv(time: &[f64], cols: &[Column]) -> String {
    let mut s = String::from("time");
    for c in cols {
        s.push(',');
        s.push_str(c.name);
    }
    s.push('\n');
    for (i, t) in time.iter().enumerate() {
        s.push_str(&real_text(*t));
        for c in cols {
            s.push(',');
            let x = c.values[i];
            match c.kind {
                ColumnKind::Real => s.push_str(&real_text(x)),
                ColumnKind::Integer | ColumnKind::Boolean => {
                    let _ = write!(s, "{}", x as i64);
                }
            }
        }
        s.push('\n');
    }
    s
}

/// The `fmi-ls-manifest.xml` of the reference result of `model_identifier`.
pub fn manifest(model_identifier: &str) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
<fmiReferences\n    xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n    \
xmlns:fmi-ls=\"http://fmi-standard.org/fmi-ls-manifest\"\n    \
fmi-ls:fmi-ls-name=\"org.fmi-standard.fmi-ls-ref\"\n    fmi-ls:fmi-ls-version=\"1.0.0-alpha.1\">\n    \
<Related type=\"text/csv\" source=\"{id}_in.csv\" role=\"input\" description=\"Inputs of the reference result: \
the closed loop of TruckPlant and RolloverController (documentation/index.html)\"/>\n    \
<Related type=\"text/csv\" source=\"{id}_out.csv\" role=\"result\" description=\"Output of the default \
experiment with the inputs of {id}_in.csv\"/>\n</fmiReferences>\n",
        id = model_identifier
    )
}

/// The archive entries of one FMU's reference result (manifest, `_in.csv`, `_out.csv`).
pub fn entries(model_identifier: &str, trace: &Trace) -> Vec<(String, Vec<u8>)> {
    vec![
        (
            format!("{REF_DIR}/fmi-ls-manifest.xml"),
            manifest(model_identifier).into_bytes(),
        ),
        (
            format!("{REF_DIR}/{model_identifier}_in.csv"),
            csv(&trace.time, &trace.inputs).into_bytes(),
        ),
        (
            format!("{REF_DIR}/{model_identifier}_out.csv"),
            csv(&trace.time, &trace.outputs).into_bytes(),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_text_reads_back_to_the_same_double() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            -2.5e-7,
            1e-300,
            6.02e23,
            std::f64::consts::PI,
            61.111111111111114,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            let t = real_text(x);
            assert_eq!(
                t.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{x} -> {t}"
            );
        }
        assert_eq!(real_text(0.25), "0.25");
        assert_eq!(real_text(2.5e-7), "2.5e-7");
    }

    #[test]
    fn csv_layout() {
        let cols = [
            Column {
                name: "a",
                values: vec![0.5, -1.0],
                kind: ColumnKind::Real,
            },
            Column {
                name: "on",
                values: vec![1.0, 0.0],
                kind: ColumnKind::Boolean,
            },
        ];
        assert_eq!(csv(&[0.0, 0.01], &cols), "time,a,on\n0,0.5,1\n0.01,-1,0\n");
    }
}
