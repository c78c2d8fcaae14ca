//! Fixed-step classical Runge-Kutta (RK4) sub-stepping over a communication step.
//!
//! The inputs are held over the communication step [t, t + h]; the built-in profiles are
//! evaluated at each stage time. Sub-steps of `internal_step`; the last one is shortened so
//! the step lands exactly on t + h, which makes any communication step size work.

use crate::dynamics::{evaluate, State, NX};
use crate::params::Params;
use crate::road::RoadHistory;
use crate::Inputs;

fn axpy(x: &State, a: f64, k: &State) -> State {
    let mut y = *x;
    for i in 0..NX {
        y[i] += a * k[i];
    }
    y
}

/// One classical RK4 step of size dt from (t, x):
/// x+ = x + dt/6 (k1 + 2 k2 + 2 k3 + k4).
pub fn rk4_step(
    p: &Params,
    u: &Inputs,
    road: &RoadHistory,
    t: f64,
    x: &State,
    dt: f64,
) -> Result<State, String> {
    let k1 = evaluate(p, u, road, t, x)?.dx;
    let k2 = evaluate(p, u, road, t + 0.5 * dt, &axpy(x, 0.5 * dt, &k1))?.dx;
    let k3 = evaluate(p, u, road, t + 0.5 * dt, &axpy(x, 0.5 * dt, &k2))?.dx;
    let k4 = evaluate(p, u, road, t + dt, &axpy(x, dt, &k3))?.dx;
    let mut y = *x;
    for i in 0..NX {
        y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(format!("state became non-finite at t = {}", t + dt));
    }
    Ok(y)
}

/// Advance x from t to t + h with n = ceil(h / internal_step - 1e-9) RK4 sub-steps: sub-step
/// k covers [t + k dt, t + (k+1) dt] (no accumulated rounding) and the last one ends exactly
/// at t + h (shortened, or longer by at most 1e-9 dt).
pub fn advance(
    p: &Params,
    u: &Inputs,
    road: &RoadHistory,
    t: f64,
    h: f64,
    x: &mut State,
) -> Result<(), String> {
    if !(h.is_finite() && h > 0.0) {
        return Err(format!(
            "communication step must be finite and > 0 (got {h})"
        ));
    }
    let dt = p.internal_step;
    let n = ((h / dt - 1e-9).ceil() as u64).max(1);
    let mut state = *x;
    for k in 0..n {
        let t0 = t + k as f64 * dt;
        let t1 = if k + 1 == n {
            t + h
        } else {
            t + (k + 1) as f64 * dt
        };
        state = rk4_step(p, u, road, t0, &state, t1 - t0)?;
    }
    *x = state;
    Ok(())
}
