//! JSON dump of the disturbance-observer design for the scipy oracle
//! (tests/test_oracles_scipy.py), default truck at 55 km/h, for both observer variants: the
//! paper's 6-state observer (Table 1 poles, the default) and the 7-state one with the roll-rate
//! bias state (extra pole -10); and the absolute-roll model (`obs_model` 1, fmu-controller/src/observer/abs_roll.rs,
//! 8 states, extra poles -1 and -8 at the parameter defaults). For each: the continuous augmented pair (A_a, C_a) of
//! eqs. 26-27 with its gain and poles, and the discrete predictor observer for h = 0.01 s
//! (A_d, C_a, requested poles exp(lambda h), gain L_h).
//! Run: cargo run --release -p rollover-tools --bin dob_dump

use fmu_controller::linear_model::LinearModel;
use fmu_controller::observer::place::place;
use fmu_controller::observer::{ObsOptions, ObserverDesign};
use fmu_controller::vehicle::Vehicle;
use nalgebra::{Complex, DMatrix};
use serde_json::{json, Value};

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().cloned().collect())
        .collect()
}

fn variant(lm: &LinearModel, opts: ObsOptions, h: f64) -> Result<Value, String> {
    let pairs = [(-18.0, 6.0), (-15.0, 5.0), (-13.0, 4.0)];
    let poles = ObserverDesign::pole_list(&pairs, opts, -10.0);
    let d = ObserverDesign::new(lm, &poles, opts)?;
    let dd = d.discretize(h)?;
    let pc: Vec<Complex<f64>> = poles.iter().map(|&(r, i)| Complex::new(r, i)).collect();
    // continuous gain: eig(A_a - L_c C_a) = the poles
    let lc = place(&d.a.transpose(), &d.c.transpose(), &pc)?.transpose();
    let zp: Vec<[f64; 2]> = pc
        .iter()
        .map(|p| {
            let z = (p * h).exp();
            [z.re, z.im]
        })
        .collect();
    Ok(json!({
        "continuous": {
            "A": rows(&d.a), "C": rows(&d.c), "L": rows(&lc),
            "poles": poles.iter().map(|&(r, i)| [r, i]).collect::<Vec<_>>(),
        },
        "discrete": {
            "A": rows(&dd.ad), "C": rows(&d.c), "L": rows(&dd.l), "poles": zp,
        },
    }))
}

fn main() -> Result<(), String> {
    let h = 0.01;
    let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6)?;
    let out = json!({
        "vx": lm.vx,
        "h": h,
        "measurements": ["p", "phi", "r", "a_y"],
        "paper": {
            "state": ["beta", "r", "phi", "p", "F_w [kN]", "theta"],
            "design": variant(&lm, ObsOptions::default(), h)?,
        },
        "abs_roll": {
            "state": ["beta", "r", "phi_abs", "p_abs", "F_w [kN]", "theta", "theta'", "theta''"],
            "design": variant(&lm, ObsOptions {
                abs_roll: true,
                bank_rate_tau: 0.1,
                bank_rate_pole: -1.0,
                bank_accel_pole: -8.0,
                ..ObsOptions::default()
            }, h)?,
        },
        "gyro_bias": {
            "state": ["beta", "r", "phi", "p", "F_w [kN]", "theta", "b_p"],
            "design": variant(&lm, ObsOptions {
                gyro_bias: true,
                ..ObsOptions::default()
            }, h)?,
        },
    });
    println!("{out}");
    Ok(())
}
