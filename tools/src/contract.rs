//! The closed-loop contract (`contract/closed_loop.json` at the repository root), read once: the
//! coupling of the two FMUs, the communication step, the scenarios S1-S3 and the parameters of
//! the reported figures. The file is compiled in; python/truckroll/contract.py and
//! tests/rust-import read the same file, so the Rust driver, the fmpy harness and the second
//! importer cannot drift apart.
//!
//! Parameter values keep the file's order and types: a JSON number with a decimal point or an
//! exponent is an FMI Real, one without an Integer, `true`/`false` a Boolean.

use crate::cosim::Value;
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::LazyLock;

/// The file's text, as compiled in.
pub const CONTRACT_JSON: &str = include_str!("../../contract/closed_loop.json");

/// The contract's path in the repository (for messages).
pub const CONTRACT_PATH: &str = "contract/closed_loop.json";

/// (output, input) pairs, in the file's order.
pub type Links = Vec<(String, String)>;

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
pub struct Contract {
    pub version: u32,
    pub coupling: Coupling,
    pub sensor_noise: BTreeMap<String, SensorNoise>,
    pub scenarios: BTreeMap<String, Scenario>,
    pub paper_controller: PaperController,
    pub metrics: MetricParams,
}

/// The controller parameters of the paper rows (`LQC_paper`, `MPC_paper`): the paper's
/// configuration where the controller's defaults differ from it.
#[derive(Debug, Clone, Deserialize)]
pub struct PaperController {
    pub params: Params,
}

/// Which output feeds which input, and how the two FMUs step.
#[derive(Debug, Clone, Deserialize)]
pub struct Coupling {
    /// "jacobi": both FMUs' outputs are read at t_k, then both step to t_k + h.
    pub scheme: String,
    pub communication_step_s: f64,
    pub plant_to_controller: Links,
    pub road_relative_sensors: RoadRelative,
    pub controller_to_plant: Links,
    /// The controller input the lateral reference drives.
    pub reference_input: String,
}

/// The road-relative sensor variant of the plant -> controller coupling.
#[derive(Debug, Clone, Deserialize)]
pub struct RoadRelative {
    /// The `obs_model` values that take these sensors.
    pub obs_models: Vec<i32>,
    /// (plant output, controller input): replaces the default link to the same input.
    pub plant_to_controller: Links,
}

/// A named sensor-noise setting.
#[derive(Debug, Clone, Deserialize)]
pub struct SensorNoise {
    pub plant: Params,
}

/// One scenario.
#[derive(Debug, Clone, Deserialize)]
pub struct Scenario {
    pub title: String,
    pub duration_s: f64,
    /// When the disturbance starts [s].
    pub t_onset_s: f64,
    /// Sign of the LTR the disturbance causes (None: mixed pushes).
    pub ltr_push_sign: Option<f64>,
    /// The plant's disturbance-profile parameters.
    pub plant: Params,
    /// The name of an entry of the contract's `sensor_noise`.
    pub sensor_noise: String,
    /// Controller parameters of every row in this scenario.
    pub controller: Params,
    /// The Q-filters of the paper's rows, per controller kind ("lqc", "mpc", "off").
    pub paper_qfilters: BTreeMap<String, Params>,
    pub y_ref: Profile,
    #[serde(default)]
    pub y_ref_variants: BTreeMap<String, Profile>,
}

/// A lateral reference Y_ref(t) [m].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Profile {
    /// Y_ref = 0.
    Zero,
    /// Minimum-jerk (quintic) transition 0 -> amplitude over [t0, t0 + duration].
    MinJerk {
        t0: f64,
        duration: f64,
        amplitude: f64,
    },
    /// Raised cosine 0 -> amplitude over [t0, t0 + duration].
    RaisedCosine {
        t0: f64,
        duration: f64,
        amplitude: f64,
    },
}

impl Profile {
    pub fn eval(&self, t: f64) -> f64 {
        match *self {
            Profile::Zero => 0.0,
            Profile::MinJerk {
                t0,
                duration,
                amplitude,
            } => {
                let s = ((t - t0) / duration).clamp(0.0, 1.0);
                amplitude * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
            }
            Profile::RaisedCosine {
                t0,
                duration,
                amplitude,
            } => {
                if t < t0 {
                    0.0
                } else if t > t0 + duration {
                    amplitude
                } else {
                    amplitude / 2.0 * (1.0 - (std::f64::consts::PI * (t - t0) / duration).cos())
                }
            }
        }
    }

    /// When the reference reaches its final value [s] (None for [`Profile::Zero`]).
    pub fn end(&self) -> Option<f64> {
        match *self {
            Profile::Zero => None,
            Profile::MinJerk { t0, duration, .. } | Profile::RaisedCosine { t0, duration, .. } => {
                Some(t0 + duration)
            }
        }
    }
}

/// The parameters of the reported figures.
#[derive(Debug, Clone, Copy, Deserialize)]
pub struct MetricParams {
    /// |LTR| band of the settling time.
    pub ltr_band: f64,
    /// How long |LTR| must stay in the band to count as settled [s].
    pub settle_hold_s: f64,
    /// Start of the observer's converged window after the onset [s].
    pub obs_settle_s: f64,
    /// Floor of the wind-force error's denominator [N].
    pub wind_force_floor_n: f64,
    /// Half a lane [m]: S3's "lane kept" bound.
    pub lane_half_width_m: f64,
    /// The final window over which the lane is judged [s].
    pub lane_final_window_s: f64,
}

/// Named parameter values in the file's order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params(pub Vec<(String, Value)>);

impl Params {
    /// (name, value) pairs borrowing the names.
    pub fn pairs(&self) -> Vec<(&str, Value)> {
        self.0.iter().map(|(n, v)| (n.as_str(), *v)).collect()
    }
}

impl<'de> Deserialize<'de> for Params {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Params, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Params;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object of parameter names to numbers or booleans")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Params, A::Error> {
                let mut out = Vec::new();
                while let Some((name, v)) = m.next_entry::<String, serde_json::Value>()? {
                    let value = match &v {
                        serde_json::Value::Bool(b) => Value::Bool(*b),
                        serde_json::Value::Number(n) if n.is_f64() => {
                            Value::Real(n.as_f64().unwrap_or(f64::NAN))
                        }
                        serde_json::Value::Number(n) => match n.as_i64().map(i32::try_from) {
                            Some(Ok(i)) => Value::Int(i),
                            _ => return Err(de::Error::custom(format!("{name}: {n} is no i32"))),
                        },
                        other => {
                            return Err(de::Error::custom(format!(
                                "{name}: {other} is no parameter value"
                            )))
                        }
                    };
                    out.push((name, value));
                }
                Ok(Params(out))
            }
        }
        d.deserialize_map(V)
    }
}

impl Contract {
    /// Parse a contract text (the compiled-in one: [`contract`]).
    pub fn parse(text: &str) -> Result<Contract, String> {
        let c: Contract =
            serde_json::from_str(text).map_err(|e| format!("{CONTRACT_PATH}: {e}"))?;
        c.check()?;
        Ok(c)
    }

    fn check(&self) -> Result<(), String> {
        if self.coupling.scheme != "jacobi" {
            return Err(format!(
                "{CONTRACT_PATH}: coupling.scheme {:?}: only \"jacobi\" is implemented",
                self.coupling.scheme
            ));
        }
        for (name, s) in &self.scenarios {
            if !self.sensor_noise.contains_key(&s.sensor_noise) {
                return Err(format!(
                    "{CONTRACT_PATH}: scenario {name}: no sensor_noise entry {:?}",
                    s.sensor_noise
                ));
            }
        }
        Ok(())
    }

    /// A scenario by name ("S1", "S2", "S3").
    pub fn scenario(&self, name: &str) -> Result<&Scenario, String> {
        self.scenarios
            .get(name)
            .ok_or_else(|| format!("{CONTRACT_PATH}: no scenario {name:?}"))
    }

    /// A scenario's sensor noise as plant parameters.
    pub fn noise_of(&self, s: &Scenario) -> &Params {
        // `check` made sure the entry exists
        &self.sensor_noise[&s.sensor_noise].plant
    }
}

static CONTRACT: LazyLock<Result<Contract, String>> =
    LazyLock::new(|| Contract::parse(CONTRACT_JSON));

/// The compiled-in contract. Panics with the parse error if the file is malformed (the unit test
/// below and every closed-loop test would fail first).
pub fn contract() -> &'static Contract {
    match &*CONTRACT {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

/// A scenario of the compiled-in contract; panics naming it if there is none.
pub fn scenario(name: &str) -> &'static Scenario {
    match contract().scenario(name) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contract_parses() {
        let c = Contract::parse(CONTRACT_JSON).unwrap();
        assert_eq!(c.coupling.plant_to_controller.len(), 8);
        assert_eq!(c.coupling.controller_to_plant.len(), 4);
        assert_eq!(
            c.scenarios.keys().collect::<Vec<_>>(),
            ["S1", "S2", "S3"].iter().collect::<Vec<_>>()
        );
        // every road-relative link replaces a default one
        for (_, input) in &c.coupling.road_relative_sensors.plant_to_controller {
            assert!(c
                .coupling
                .plant_to_controller
                .iter()
                .any(|(_, i)| i == input));
        }
    }

    #[test]
    fn types_follow_the_number_syntax() {
        let p: Params =
            serde_json::from_str(r#"{"a": 1, "b": 1.0, "c": 1e-3, "d": true}"#).unwrap();
        assert_eq!(
            p.0,
            vec![
                ("a".to_string(), Value::Int(1)),
                ("b".to_string(), Value::Real(1.0)),
                ("c".to_string(), Value::Real(1e-3)),
                ("d".to_string(), Value::Bool(true)),
            ]
        );
    }

    #[test]
    fn a_malformed_contract_is_a_clear_error() {
        let e = Contract::parse("{\"version\": 1}").unwrap_err();
        assert!(
            e.starts_with(CONTRACT_PATH) && e.contains("coupling"),
            "{e}"
        );
        let bad = CONTRACT_JSON.replace("\"jacobi\"", "\"gauss_seidel\"");
        assert!(Contract::parse(&bad).unwrap_err().contains("jacobi"));
    }

    #[test]
    fn profiles() {
        let mj = Profile::MinJerk {
            t0: 0.5,
            duration: 5.0,
            amplitude: 10.0,
        };
        assert_eq!(mj.eval(0.0), 0.0);
        assert_eq!(mj.eval(3.0), 5.0);
        assert_eq!(mj.eval(9.0), 10.0);
        assert_eq!(mj.end(), Some(5.5));
        let rc = Profile::RaisedCosine {
            t0: 0.5,
            duration: 3.0,
            amplitude: 10.0,
        };
        assert_eq!(rc.eval(0.4), 0.0);
        assert!((rc.eval(2.0) - 5.0).abs() < 1e-12);
        assert_eq!(rc.eval(3.6), 10.0);
    }
}
