//! JSON dump of the LQC design's discrete Riccati problem for the scipy oracle
//! (tests/test_oracles_scipy.py): A, B, Q, R, S of the DARE
//! A'PA - P - (A'PB + S)(R + B'PB)^-1(B'PA + S') + Q = 0 and our P and K. Default truck at
//! 55 km/h, Ts 0.05 s, Table 2 weights (Q1 10, Q2 5, R 2).
//! Run: cargo run --release -p rollover-tools --bin lqc_dump

use fmu_controller::linear_model::{input, LinearModel};
use fmu_controller::lqc::LqcDesign;
use fmu_controller::vehicle::Vehicle;
use nalgebra::DMatrix;
use serde_json::json;

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().cloned().collect())
        .collect()
}

fn main() -> Result<(), String> {
    let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6)?;
    let d = LqcDesign::new(&lm, input::DELTA_F, 0.05, 10.0, 5.0, 2.0)?;
    let out = json!({
        "ts": d.ts,
        "A": rows(&d.a), "B": rows(&d.b), "Q": rows(&d.q), "R": rows(&d.r), "S": rows(&d.s),
        "P": rows(&d.p), "K": rows(&d.k),
    });
    println!("{out}");
    Ok(())
}
