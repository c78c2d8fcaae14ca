//! Prints one JSON document with MPC problems and our solutions, for the independent cross-check
//! `tests/test_mpc_qp_crosscheck.py` (which rebuilds each QP in numpy, in the delta-u formulation, and
//! solves it with another QP solver).
//!
//! Problems: the controller's real AFS model (`fmu_controller::linear_model` at 55 km/h, discretized at
//! Ts, inputs `[delta_f]`, disturbances `[F_w, theta, P_b]`, outputs `[LTR, phi]`) with the Table 2
//! settings and variants that make the soft LTR limit bind (feasible) or fail (slack > 0), and the
//! 3-input ARS+DBC fixture model (`rollover_tools::fixture`). Each case is solved twice: with the default Clarabel
//! tuning (what the controller runs) and with tight tolerances (1e-10, to check the formulation itself).
//!
//! `cargo run --release -p rollover-tools --bin mpc_dump`

use fmu_controller::c2d::c2d;
use fmu_controller::linear_model::{input, LinearModel};
use fmu_controller::mpc::{Mpc, MpcInput, MpcSettings, PredictionModel, SolverTuning};
use fmu_controller::vehicle::Vehicle;
use nalgebra::{DMatrix, DVector};
use rollover_tools::fixture::{afs_settings, ars_dbc_model, ars_dbc_settings, TruckParams};
use serde_json::{json, Value};

fn rows(m: &DMatrix<f64>) -> Value {
    let r: Vec<Vec<f64>> = (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect();
    json!(r)
}

fn vec_json(v: &DVector<f64>) -> Value {
    json!(v.iter().copied().collect::<Vec<f64>>())
}

/// The real AFS prediction model: ZOH of `x' = A x + B_f delta_f + B_w w` at `ts`; outputs
/// `y = [LTR, phi]` with the LTR feedthrough from the steer and the disturbances.
fn afs_real(ts: f64) -> Result<PredictionModel, String> {
    let lm = LinearModel::new(&Vehicle::default_truck(), 55.0 / 3.6)?;
    let nw = lm.bw.ncols();
    let mut bcat = DMatrix::zeros(4, 1 + nw);
    bcat.column_mut(0).copy_from(&lm.b.column(input::DELTA_F));
    bcat.view_mut((0, 1), (4, nw)).copy_from(&lm.bw);
    let (ad, bd) = c2d(&lm.a, &bcat, ts);
    let mut c = DMatrix::zeros(2, 4);
    c.row_mut(0).copy_from(&lm.c_ltr.row(0));
    c[(1, 2)] = 1.0;
    let mut d = DMatrix::zeros(2, 1);
    d[(0, 0)] = lm.d_ltr[(0, input::DELTA_F)];
    let mut f = DMatrix::zeros(2, nw);
    f.row_mut(0).copy_from(&lm.dw_ltr.row(0));
    Ok(PredictionModel {
        a: ad,
        b: bd.columns(0, 1).into_owned(),
        e: bd.columns(1, nw).into_owned(),
        c,
        d,
        f,
    })
}

struct Case {
    name: &'static str,
    x0: Vec<f64>,
    w: Vec<f64>,
    u_prev: Vec<f64>,
    y_ref: Vec<f64>,
    u_offset: Vec<f64>,
}

fn solve_json(mpc: &mut Mpc, c: &Case) -> Value {
    let x0 = DVector::from_vec(c.x0.clone());
    let w = DVector::from_vec(c.w.clone());
    let u_prev = DVector::from_vec(c.u_prev.clone());
    let y_ref = DVector::from_vec(c.y_ref.clone());
    let off = DVector::from_vec(c.u_offset.clone());
    let (out, seq) = mpc.solve_sequence(&MpcInput {
        x0: &x0,
        w: &w,
        u_prev: &u_prev,
        y_ref: &y_ref,
        u_offset: &off,
    });
    json!({
        "status": format!("{:?}", out.status),
        "iterations": out.iterations,
        "u_first": vec_json(&out.u),
        "u_sequence": vec_json(&seq),
        "slack": out.slack,
    })
}

fn problem(
    name: &str,
    source: &str,
    model: &PredictionModel,
    settings: &MpcSettings,
    cases: &[Case],
) -> Result<Value, String> {
    let tight = SolverTuning {
        tol: 1e-10,
        ..SolverTuning::clarabel_defaults()
    };
    let mut def = Mpc::new(model.clone(), settings.clone())?;
    let mut tig = Mpc::with_tuning(model.clone(), settings.clone(), tight.clone())?;
    let cs: Vec<Value> = cases
        .iter()
        .map(|c| {
            json!({
                "name": c.name,
                "x0": c.x0, "w": c.w, "u_prev": c.u_prev, "y_ref": c.y_ref, "u_offset": c.u_offset,
                "default": solve_json(&mut def, c),
                "tight": solve_json(&mut tig, c),
            })
        })
        .collect();
    Ok(json!({
        "name": name,
        "source": source,
        "model": {
            "a": rows(&model.a), "b": rows(&model.b), "e": rows(&model.e),
            "c": rows(&model.c), "d": rows(&model.d), "f": rows(&model.f),
        },
        "settings": serde_json::to_value(settings).map_err(|e| e.to_string())?,
        "tuning_default": serde_json::to_value(SolverTuning::default()).map_err(|e| e.to_string())?,
        "tuning_tight": serde_json::to_value(&tight).map_err(|e| e.to_string())?,
        "cases": cs,
    }))
}

fn run() -> Result<Value, String> {
    let p = TruckParams::default();
    let fw220 = p.wind_force(220.0 / 3.6);
    let fw36 = p.wind_force(36.0 / 3.6);
    // The fast-steer cases: a 180 km/h step (59 kN on the fixture's C_y S = 35.2 m^2), which the
    // fast steer holds at |LTR| 0.03 with zero slack (the soft limit binds) but not at 0.02.
    let fw180 = p.wind_force(180.0 / 3.6);
    let deg = 1f64.to_radians();
    let afs = afs_real(0.05)?;
    let s = afs_settings();
    let table2 = [
        Case {
            name: "light_wind_small_roll",
            x0: vec![0.0, 0.0, -0.002, 0.0],
            w: vec![p.wind_force(8.0), 0.0, 0.0],
            u_prev: vec![0.001],
            y_ref: vec![0.0, 0.0],
            u_offset: vec![0.0],
        },
        Case {
            name: "wind_step_rate_bound_active",
            x0: vec![0.0; 4],
            w: vec![fw220, 0.0, 0.0],
            u_prev: vec![0.0],
            y_ref: vec![0.0, 0.0],
            u_offset: vec![0.0],
        },
        Case {
            name: "input_bound_active_with_offset",
            x0: vec![0.0; 4],
            w: vec![fw220, 2.0 * deg, 0.0],
            u_prev: vec![4.0 * deg],
            y_ref: vec![0.0, 0.0],
            u_offset: vec![15.0 * deg],
        },
        Case {
            name: "rolled_state_slack_active",
            x0: vec![0.0, 0.0, -0.2, -0.5],
            w: vec![fw220, 0.0, 0.0],
            u_prev: vec![0.0],
            y_ref: vec![0.0, 0.0],
            u_offset: vec![0.0],
        },
    ];
    // the same cases with one slack per horizon point (the controller's default)
    let mut s_pp = s.clone();
    s_pp.per_point_slack = true;
    let mut fast = s.clone();
    fast.du_max = vec![2.0];
    fast.soft_limits = vec![(0, 0.03)];
    let mut fast_tight = fast.clone();
    fast_tight.soft_limits = vec![(0, 0.02)];
    let step_case = || Case {
        name: "wind_step_fast_steer",
        x0: vec![0.0; 4],
        w: vec![fw180, 0.0, 0.0],
        u_prev: vec![0.0],
        y_ref: vec![0.0, 0.0],
        u_offset: vec![0.0],
    };
    let ars = ars_dbc_model(&p, 0.05);
    let ars_cases = [
        Case {
            name: "lane_change_start",
            x0: vec![0.0; 6],
            w: vec![5.0 * deg, fw36, 10.0 * deg],
            u_prev: vec![0.0; 3],
            y_ref: vec![10.0, 0.0],
            u_offset: vec![0.0; 3],
        },
        Case {
            name: "lane_change_midway",
            x0: vec![0.01, 0.05, -0.02, 0.01, 0.05, 4.0],
            w: vec![8.0 * deg, fw36, 10.0 * deg],
            u_prev: vec![2.0 * deg, 0.5, -0.3],
            y_ref: vec![10.0, 0.0],
            u_offset: vec![0.0; 3],
        },
    ];
    let src_real = "fmu_controller::linear_model::LinearModel at 55 km/h, ZOH at Ts";
    let src_fix = "rollover_tools::fixture::ars_dbc_model (brakes in kN m)";
    Ok(json!({
        "problems": [
            problem("afs_table2", src_real, &afs, &s, &table2)?,
            problem("afs_table2_per_point_slack", src_real, &afs, &s_pp, &table2)?,
            problem("afs_fast_steer_ltr_0.03", src_real, &afs, &fast, &[step_case()])?,
            problem("afs_fast_steer_ltr_0.02", src_real, &afs, &fast_tight, &[step_case()])?,
            problem("ars_dbc_table3", src_fix, &ars, &ars_dbc_settings(), &ars_cases)?,
        ]
    }))
}

fn main() {
    match run() {
        Ok(v) => println!("{v}"),
        Err(e) => {
            eprintln!("mpc_dump: {e}");
            std::process::exit(1);
        }
    }
}
