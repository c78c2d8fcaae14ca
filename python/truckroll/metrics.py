"""Per-run figures reported in docs/results.md, computed from a logged run (cosim.run_closed_loop).

Definitions (t_on: the scenario's disturbance onset; all windows are closed on the sample grid):
- peak_abs_ltr: max |LTR| over the whole run.
- mean_abs_ltr, rms_ltr: mean |LTR| and sqrt(mean LTR^2) over t >= t_on.
- lift_s: time with a wheel lifted (plant output wheel_lift), sum of the sample intervals where it is set.
- settling_s: LTR settling time after t_on with the band |LTR| < 0.05: the time from t_on to the first
  sample after which |LTR| stays inside the band to the end of the run, provided that final stretch
  lasts at least SETTLE_HOLD_S (1 s). If it never settles so, settling_s is the whole post-onset run
  length (t_end - t_on) and `settled` is False: a finite figure with a flag, never NaN.
- peak_abs_steer_deg: max |steer command of the controlled axle| (front for AFS, rear for ARS+DBC),
  as applied to the plant input; peak_steer_rate_deg_s: max |d/dt| of the plant's rate-limited actual
  steer of that axle (delta_f_actual / delta_r_actual, finite differences at the log step).
- overshoot_ltr: the largest LTR excursion after t_on in the direction in which the disturbance pushes
  it (scenario.ltr_push_sign: -1 in S1 and S2, where a +y wind and bank give LTR < 0 by the sign
  convention of the README; S3 mixes pushes, so there it is the direction of the largest |LTR|);
  undershoot_ltr: the largest excursion of the opposite sign (0 if none). The direction is fixed by
  the physics, not by the first sample: a controller that steers against the wind at once (DRC) makes
  the LTR jump the other way first through the steer's direct feedthrough.
- rms_y_err: sqrt(mean (Y - Y_ref)^2) over the whole run (S1/S2: Y_ref = 0, so it is the lateral drift).
- wind_force_est_rel_err: mean |F_w_hat - F_w| / mean |F_w| over t >= t_on + obs_settle (the observer's
  converged window; obs_settle = 2 s, > 25 observer time constants of Table 1's slowest pole -13 1/s);
  bank_est_err_deg: mean |theta_hat - theta| in deg over the same window.
  The denominator is floored at 1 N so a wind-free window gives a finite figure.
- S3 extras: peak rear steer and brake torques (commands), max |Y - Y_ref| after the lane change
  (t >= 5.5 s), final_y_err_m = max |Y - Y_ref| over the last 2 s, y_err_end_m = |Y - Y_ref| at the
  end of the run, lane_kept = final_y_err_m <= 1.75 m
  (half a 3.5 m lane): where the truck ends up, not how fast it caught up.
Every value is finite (floats, ints, bools and the two name strings).

The band, the hold, the observer window, the wind-force floor and the lane's half width and final
window are the closed-loop contract's `metrics` (contract/closed_loop.json), which the Rust driver's
metrics (tools/src/cosim.rs) read too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from truckroll.contract import CONTRACT

LTR_BAND: float = CONTRACT.metrics.ltr_band
SETTLE_HOLD_S: float = CONTRACT.metrics.settle_hold_s
LANE_HALF_WIDTH_M: float = CONTRACT.metrics.lane_half_width_m  # half of a 3.5 m lane
#: "in the lane": |Y - Y_ref| <= half a lane over the last 2 s of the run
LANE_FINAL_WINDOW_S: float = CONTRACT.metrics.lane_final_window_s
#: floor of the wind-force error's denominator [N]
WIND_FORCE_FLOOR_N: float = CONTRACT.metrics.wind_force_floor_n

#: the keys metrics.json must hold
REQUIRED_KEYS = (
    "scenario",
    "controller",
    "peak_abs_ltr",
    "mean_abs_ltr",
    "rms_ltr",
    "lift_s",
    "settling_s",
    "peak_abs_steer_deg",
    "rms_y_err",
    "wind_force_est_rel_err",
    "bank_est_err_deg",
)


def settling_time(
    t: np.ndarray, x: np.ndarray, t_on: float, band: float = LTR_BAND, hold: float = SETTLE_HOLD_S
) -> tuple:
    """(settling time after t_on, settled flag) of |x| < band; see the module docstring."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    m = t >= t_on - 1e-12
    tt, xx = t[m], np.abs(x[m])
    if tt.size == 0:
        return 0.0, False
    span = float(tt[-1] - t_on)
    out = np.nonzero(xx >= band)[0]
    if out.size == 0:
        return 0.0, span >= hold
    i = out[-1]
    if i + 1 >= tt.size:
        return span, False
    t_in = float(tt[i + 1])
    if tt[-1] - t_in < hold - 1e-9:
        return span, False
    return t_in - t_on, True


def lift_time(t: np.ndarray, lift: np.ndarray) -> float:
    """Time with the flag set: sum over samples k with lift[k] of (t[k+1] - t[k]) (last sample: the
    previous interval)."""
    t = np.asarray(t, float)
    lift = np.asarray(lift) > 0.5
    if t.size < 2:
        return 0.0
    dt = np.diff(t)
    dt = np.append(dt, dt[-1])
    return float(np.sum(dt[lift]))


def rms(x: np.ndarray) -> float:
    x = np.asarray(x, float)
    return float(math.sqrt(np.mean(x * x))) if x.size else 0.0


def excursions(t: np.ndarray, x: np.ndarray, t_on: float, push_sign: float | None = None) -> tuple:
    """(overshoot, undershoot) after t_on: the largest excursion in the disturbance's direction
    `push_sign` (+1/-1) and the largest against it. push_sign None: the direction of the largest
    |x| after t_on."""
    m = np.asarray(t) >= t_on - 1e-12
    xx = np.asarray(x, float)[m]
    if xx.size == 0:
        return 0.0, 0.0
    if push_sign is None:
        d = math.copysign(1.0, xx[int(np.argmax(np.abs(xx)))])
    else:
        d = math.copysign(1.0, push_sign)
    over = float(max(0.0, np.max(d * xx)))
    under = float(max(0.0, np.max(-d * xx)))
    return over, under


def compute(
    run: Mapping[str, np.ndarray], scenario, controller_name: str, plant_steer_rate_max: float | None = None
) -> dict[str, object]:
    """The metrics dict of one run (keys REQUIRED_KEYS plus extras)."""
    t = np.asarray(run["time"], float)
    ltr = np.asarray(run["LTR"], float)
    t_on = float(scenario.t_onset)
    post = t >= t_on - 1e-12
    ars = getattr(scenario, "actuation", 1) == 2

    settle, settled = settling_time(t, ltr, t_on)
    over, under = excursions(t, ltr, t_on, getattr(scenario, "ltr_push_sign", None))

    steer_cmd = np.asarray(run.get("cmd_delta_r" if ars else "cmd_delta_f", np.zeros_like(t)), float)
    act_name = "delta_r_actual" if ars else "delta_f_actual"
    steer_act = np.asarray(run.get(act_name, steer_cmd), float)
    if not ars and act_name not in run and "delta_f_driver" in run:
        steer_act = steer_act + np.asarray(run["delta_f_driver"], float)
    rate = np.abs(np.diff(steer_act)) / np.diff(t) if t.size > 1 else np.zeros(1)

    y = np.asarray(run["Y"], float)
    yref = np.asarray(run.get("Y_ref", np.zeros_like(t)), float)
    yerr = y - yref

    w0 = t_on + float(scenario.obs_settle)
    win = t >= w0 - 1e-12
    if not win.any():  # a shortened run: the whole post-onset part
        w0, win = t_on, post
    fw = np.asarray(run["wind_force"], float)
    fw_hat = np.asarray(run.get("wind_force_est", np.zeros_like(t)), float)
    th = np.asarray(run["bank_angle"], float)
    th_hat = np.asarray(run.get("bank_angle_est", np.zeros_like(t)), float)
    fw_den = max(float(np.mean(np.abs(fw[win]))), WIND_FORCE_FLOOR_N)
    fw_rel = float(np.mean(np.abs(fw_hat[win] - fw[win]))) / fw_den
    bank_err = math.degrees(float(np.mean(np.abs(th_hat[win] - th[win]))))

    yaw = np.asarray(run["yaw_rate"], float)
    m: dict[str, object] = {
        "scenario": scenario.name,
        "controller": controller_name,
        "peak_abs_ltr": float(np.max(np.abs(ltr))),
        "mean_abs_ltr": float(np.mean(np.abs(ltr[post]))),
        "rms_ltr": rms(ltr[post]),
        "lift_s": lift_time(t, run["wheel_lift"]),
        "settling_s": float(settle),
        "settled": bool(settled),
        "peak_abs_steer_deg": math.degrees(float(np.max(np.abs(steer_cmd)))),
        "rms_y_err": rms(yerr),
        "wind_force_est_rel_err": fw_rel,
        "bank_est_err_deg": bank_err,
        # extras
        "peak_steer_rate_deg_s": math.degrees(float(np.max(rate))) if rate.size else 0.0,
        "overshoot_ltr": over,
        "undershoot_ltr": under,
        "final_ltr": float(ltr[-1]),
        "peak_yaw_rate_deg_s": math.degrees(float(np.max(np.abs(yaw)))),
        "final_heading_deg": math.degrees(float(run["heading"][-1])),
        "final_Y_m": float(y[-1]),
        "peak_abs_ay": float(np.max(np.abs(run["lateral_acceleration"]))),
        "obs_window_s": [float(w0), float(t[-1])],
        "wind_force_mean_N": float(np.mean(np.abs(fw[win]))),
    }
    if ars:
        tb_l = np.asarray(run.get("cmd_brake_torque_rl", np.zeros_like(t)), float)
        tb_r = np.asarray(run.get("cmd_brake_torque_rr", np.zeros_like(t)), float)
        lc_end = scenario.lane_change_end if scenario.lane_change_end is not None else t[-1]
        after = t >= lc_end - 1e-12
        after_err = float(np.max(np.abs(yerr[after]))) if after.any() else float(abs(yerr[-1]))
        last = t >= t[-1] - LANE_FINAL_WINDOW_S - 1e-12
        final_err = float(np.max(np.abs(yerr[last])))
        m.update(
            {
                "peak_rear_steer_deg": math.degrees(float(np.max(np.abs(steer_cmd)))),
                "peak_brake_rl_Nm": float(np.max(np.abs(tb_l))),
                "peak_brake_rr_Nm": float(np.max(np.abs(tb_r))),
                "min_brake_Nm": float(min(np.min(tb_l), np.min(tb_r))),
                "max_y_err_after_lc_m": after_err,
                "final_y_err_m": final_err,
                "y_err_end_m": float(abs(yerr[-1])),
                "lane_kept": bool(final_err <= LANE_HALF_WIDTH_M),
                "peak_abs_y_err_m": float(np.max(np.abs(yerr))),
            }
        )
    if "solver_status" in run:
        st = np.asarray(run["solver_status"])
        m["solver_failures"] = int(np.sum(st < 0))
    if "solve_time" in run:
        m["max_solve_time_ms"] = 1e3 * float(np.max(run["solve_time"]))
    return m


def all_finite(m: Mapping[str, object]) -> bool:
    """True if every numeric value (lists included) is finite."""
    for v in m.values():
        vals = v if isinstance(v, (list, tuple)) else [v]
        for x in vals:
            if isinstance(x, (bool, str)):
                continue
            if x is None or not math.isfinite(float(x)):
                return False
    return True
