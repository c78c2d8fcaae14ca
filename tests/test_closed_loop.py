"""The paper's claims (docs/results.md), each a test, on the packaged FMUs coupled with fmpy.

Each claim is judged for two configurations: the controller's shipped defaults (rows "LQC" and
"MPC": the truck-IMU Kalman observer, offset-free MPC) and the paper's (rows "LQC_paper" and
"MPC_paper": Tables 1-3, the paper's observer on road-relative sensors, eq. 44, eq. 40's DRC, the
scenario's Q-filters; harness.scenarios.PAPER_PARAMS). LQC_noDRC is printed by `test_results_table`.
The figures are in each assertion message and printed (pytest -s).

Tolerances, stated once and not tuned:
- "settles": |LTR| < 0.05 for good, at least the last 1 s of the run (metrics.settling_time).
- DOB convergence (claim 4): mean |F_w_hat - F_w| within 10 % of mean |F_w| and mean |theta_hat -
  theta| within 0.5 deg (theta: the bank under the front axle, the plant's `bank_angle`), over the window from 2 s after the disturbance onset to the end. These are
  what a wind-force/bank estimate for a rollover controller must achieve to be useful (the paper's
  "within the accuracy of the wind measurement"), with the sensor noise of paper sec. 3.5 on.
- S3 "misses the lane": |Y - Y_ref| beyond half a 3.5 m lane at some time in the last 2 s of the run.

A claim that does not reproduce with our faithful implementation is marked `not_reproduced`
(xfail, strict: the test still asserts the claim, and turns red if it starts to hold, so the mark
cannot go stale), with the figures we measure in the reason. docs/results.md discusses each.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckroll import metrics, runs
from truckroll.cosim import fmu_defaults
from truckroll.scenarios import CONTROLLERS, SCENARIOS

pytestmark = pytest.mark.slow

CONTROLLED = ("LQC", "MPC")
#: (LQC row, MPC row) per configuration
CONFIGS = {"defaults": ("LQC", "MPC"), "paper": ("LQC_paper", "MPC_paper")}


def not_reproduced(figures: str):
    """The paper's claim does not hold here; `figures` are what we measure (docs/results.md)."""
    return pytest.mark.xfail(strict=True, reason=f"paper claim not reproduced: {figures}")


@pytest.fixture(scope="module")
def get(plant_fmu, controller_fmu):
    def _get(scenario, controller):
        return runs.get(plant_fmu, controller_fmu, scenario, controller)

    return _get


def _fig(m, *keys):
    return ", ".join(f"{k}={m[k]:.4g}" if isinstance(m[k], float) else f"{k}={m[k]}" for k in keys)


# ---------------------------------------------------------------- claim 1 (S1, Fig. 7)


def test_s1_uncontrolled_truck_lifts_its_wheels(get):
    _, m = get("S1", "OFF")
    msg = _fig(m, "peak_abs_ltr", "lift_s", "mean_abs_ltr")
    print("S1 OFF:", msg)
    assert m["peak_abs_ltr"] > 1.0, msg
    assert m["lift_s"] > 0.0, msg


@pytest.mark.parametrize(
    "ctrl",
    (
        "LQC",
        "MPC",
        pytest.param("LQC_paper", marks=not_reproduced(
            "the paper's LQC keeps |LTR| at 0.59 but does not settle: 0.05 < |LTR| until the end (its bank "
            "estimate is 2.5 deg off with no bank, so it holds a lean)")),
        "MPC_paper",
    ),
)
def test_s1_controller_keeps_ltr_below_one_and_brings_it_to_zero(get, ctrl):
    _, m = get("S1", ctrl)
    msg = _fig(
        m,
        "peak_abs_ltr",
        "lift_s",
        "settling_s",
        "settled",
        "final_ltr",
        "peak_abs_steer_deg",
        "peak_steer_rate_deg_s",
        "peak_yaw_rate_deg_s",
        "final_heading_deg",
    )
    print(f"S1 {ctrl}:", msg)
    assert m["peak_abs_ltr"] < 1.0, msg
    assert m["lift_s"] == 0.0, msg
    assert m["settled"], msg
    assert abs(m["final_ltr"]) < metrics.LTR_BAND, msg


@pytest.mark.parametrize(
    "config",
    (
        pytest.param("defaults", marks=not_reproduced(
            "defaults: MPC 9.0 s vs LQC 1.4 s (the MPC's LTR creeps along the 0.05 band; LQC with R 100 "
            "settles fast)")),
        "paper",
    ),
)
def test_s1_mpc_settles_faster_than_lqc(get, config):
    lqc_row, mpc_row = CONFIGS[config]
    _, lqc = get("S1", lqc_row)
    _, mpc = get("S1", mpc_row)
    msg = (
        f"{config}: settling MPC {mpc['settling_s']:.2f} s (settled {mpc['settled']}) vs LQC "
        f"{lqc['settling_s']:.2f} s (settled {lqc['settled']})"
    )
    print("S1:", msg)
    assert mpc["settled"], msg
    assert (not lqc["settled"]) or mpc["settling_s"] < lqc["settling_s"], msg


@pytest.mark.parametrize(
    "config",
    (
        pytest.param("defaults", marks=not_reproduced("defaults: peak LTR in the wind direction MPC 0.46 vs LQC 0.32")),
        pytest.param("paper", marks=not_reproduced("paper: MPC 0.56 vs LQC 0.45")),
    ),
)
def test_s1_mpc_overshoots_less_than_lqc(get, config):
    """Overshoot: the LTR excursion in the direction the wind pushes it (metrics.excursions). That is
    the paper's reading: in its sign convention the uncontrolled LTR goes to +1.25, so its "overshoot"
    is the excursion with the disturbance and its "under-shoot" (which DRC is said to revise in LQC)
    the rebound against it; both are printed."""
    lqc_row, mpc_row = CONFIGS[config]
    _, lqc = get("S1", lqc_row)
    _, mpc = get("S1", mpc_row)
    msg = (
        f"{config}: overshoot MPC {mpc['overshoot_ltr']:.3f} vs LQC {lqc['overshoot_ltr']:.3f}; "
        f"undershoot MPC {mpc['undershoot_ltr']:.3f} vs LQC {lqc['undershoot_ltr']:.3f}"
    )
    print("S1:", msg)
    assert mpc["overshoot_ltr"] < lqc["overshoot_ltr"], msg


# ---------------------------------------------------------------- claim 2 (S2, Fig. 8)


@pytest.mark.parametrize(
    "config",
    (
        pytest.param("defaults", marks=not_reproduced(
            "defaults: mean|LTR| MPC 0.112 vs LQC 0.090 (both a sixth of OFF's 0.73: with a bank estimate "
            "within a degree the LQC does as well)")),
        pytest.param("paper", marks=not_reproduced(
            "paper: MPC 0.98 vs LQC 0.64, both lift (bank estimate 13-18 deg off)")),
    ),
)
def test_s2_mpc_mean_ltr_at_least_30_percent_below_lqc(get, config):
    lqc_row, mpc_row = CONFIGS[config]
    _, lqc = get("S2", lqc_row)
    _, mpc = get("S2", mpc_row)
    _, off = get("S2", "OFF")
    ratio = mpc["mean_abs_ltr"] / lqc["mean_abs_ltr"]
    msg = (
        f"{config}: mean|LTR| MPC {mpc['mean_abs_ltr']:.4f}, LQC {lqc['mean_abs_ltr']:.4f} (ratio {ratio:.3f}, "
        f"needs <= 0.70), OFF {off['mean_abs_ltr']:.4f}"
    )
    print("S2:", msg)
    assert mpc["mean_abs_ltr"] <= 0.7 * lqc["mean_abs_ltr"], msg


# ---------------------------------------------------------------- claim 4 (DOB)


def _dob_msg(scenario, ctrl, m):
    return (
        f"{scenario} {ctrl}: wind force error {m['wind_force_est_rel_err']:.2%} of mean |F_w| "
        f"{m['wind_force_mean_N'] / 1e3:.1f} kN (tol 10 %), bank error {m['bank_est_err_deg']:.3f} deg "
        f"(tol 0.5 deg), window {m['obs_window_s']} s"
    )


_PAPER_S2_FW = not_reproduced("paper observer, S2: wind-force error 28 % (LQC_paper) and 47 % (MPC_paper)")


@pytest.mark.parametrize(
    "scenario,ctrl",
    [("S1", c) for c in ("LQC", "MPC", "LQC_paper", "MPC_paper")]
    + [("S2", "LQC"), ("S2", "MPC")]
    + [pytest.param("S2", c, marks=_PAPER_S2_FW) for c in ("LQC_paper", "MPC_paper")],
)
def test_dob_wind_force_estimate_converges(get, scenario, ctrl):
    _, m = get(scenario, ctrl)
    msg = _dob_msg(scenario, ctrl, m)
    print(msg)
    assert m["wind_force_est_rel_err"] <= 0.10, msg


_S2_BANK = not_reproduced(
    "defaults, S2: mean bank error 0.68 (LQC) / 0.72 deg (MPC) against the front axle's bank: the "
    "body sees the bank averaged over both axles, the rear a wheelbase later (0.23 s at 55 km/h), and "
    "the 2 Hz bank changes within that")
_PAPER_BANK = not_reproduced(
    "paper observer: S1 2.5 / 3.3 deg with no bank at all (the 0.1 deg/s gyro mean and the linear "
    "model in a 0.7 g turn), S2 13 / 18 deg (the bank's roll acceleration read as bank)")


@pytest.mark.parametrize(
    "scenario,ctrl",
    [("S1", "LQC"), ("S1", "MPC")]
    + [pytest.param("S2", c, marks=_S2_BANK) for c in ("LQC", "MPC")]
    + [pytest.param(s, c, marks=_PAPER_BANK) for s in ("S1", "S2") for c in ("LQC_paper", "MPC_paper")],
)
def test_dob_bank_estimate_converges(get, scenario, ctrl):
    _, m = get(scenario, ctrl)
    msg = _dob_msg(scenario, ctrl, m)
    print(msg)
    assert m["bank_est_err_deg"] <= 0.5, msg


# ---------------------------------------------------------------- claim 3 (S3, Fig. 9)


def test_s3_uncontrolled_truck_misses_the_lane(get):
    _, m = get("S3", "OFF")
    msg = _fig(m, "final_y_err_m", "max_y_err_after_lc_m", "final_Y_m", "rms_y_err", "peak_abs_ltr")
    print("S3 OFF:", msg)
    assert not m["lane_kept"], msg


_PAPER_S3_LIFT = not_reproduced(
    "paper configuration: LQC_paper lifts for 2.2 s (peak 1.28), MPC_paper for 2.2 s (peak 1.21); OFF "
    "peaks at 0.77 without lifting")


@pytest.mark.parametrize(
    "ctrl", ("LQC", "MPC", pytest.param("LQC_paper", marks=_PAPER_S3_LIFT), pytest.param("MPC_paper", marks=_PAPER_S3_LIFT))
)
def test_s3_ars_dbc_no_wheel_lift(get, ctrl):
    _, m = get("S3", ctrl)
    msg = _fig(
        m,
        "peak_abs_ltr",
        "lift_s",
        "rms_y_err",
        "max_y_err_after_lc_m",
        "peak_rear_steer_deg",
        "peak_brake_rl_Nm",
        "peak_brake_rr_Nm",
        "peak_yaw_rate_deg_s",
    )
    print(f"S3 {ctrl}:", msg)
    assert m["lift_s"] == 0.0, msg
    assert m["peak_abs_ltr"] < 1.0, msg


@pytest.mark.parametrize(
    "config", ("defaults", pytest.param("paper", marks=not_reproduced("paper: RMS error MPC 2.49 m vs LQC 1.46 m")))
)
def test_s3_mpc_tracks_y_better_than_lqc(get, config):
    lqc_row, mpc_row = CONFIGS[config]
    _, lqc = get("S3", lqc_row)
    _, mpc = get("S3", mpc_row)
    msg = f"{config}: rms(Y - Y_ref) MPC {mpc['rms_y_err']:.3f} m vs LQC {lqc['rms_y_err']:.3f} m"
    print("S3:", msg)
    assert mpc["rms_y_err"] < lqc["rms_y_err"], msg


@pytest.mark.parametrize(
    "config",
    (
        pytest.param("defaults", marks=not_reproduced(
            "defaults: peak |LTR| MPC 0.88 vs LQC 0.77 (the MPC uses its LTR limit of 0.7 with a slack to "
            "keep the lane; neither lifts)")),
        "paper",
    ),
)
def test_s3_mpc_limits_ltr_better_than_lqc(get, config):
    lqc_row, mpc_row = CONFIGS[config]
    _, lqc = get("S3", lqc_row)
    _, mpc = get("S3", mpc_row)
    msg = (
        f"{config}: peak |LTR| MPC {mpc['peak_abs_ltr']:.3f} vs LQC {lqc['peak_abs_ltr']:.3f}; mean |LTR| MPC "
        f"{mpc['mean_abs_ltr']:.4f} vs LQC {lqc['mean_abs_ltr']:.4f}"
    )
    print("S3:", msg)
    assert mpc["peak_abs_ltr"] < lqc["peak_abs_ltr"], msg


def _max_window_change(u, lag):
    """max over k of |u[k+lag] - u[k]| (lag >= 1 samples)."""
    u = np.asarray(u, float)
    return float(np.max(np.abs(u[lag:] - u[:-lag]))) if u.size > lag else 0.0


@pytest.mark.parametrize("ctrl", CONTROLLED + ("LQC_paper", "MPC_paper"))
def test_s3_actuator_commands_within_limits_and_rates(get, controller_fmu, plant_fmu, ctrl):
    """Brake torques never negative, within brake_torque_max; rear steer within rear_steer_max; and the
    change over any controller period Ts within rate * Ts, in every step (commands as applied to the
    plant); the plant's actual rear steer within its own rate limit."""
    run, _ = get("S3", ctrl)
    d = fmu_defaults(controller_fmu)
    pd = fmu_defaults(plant_fmu)
    dt = float(run["time"][1] - run["time"][0])
    ts = float(d["Ts"])
    lag = max(1, int(round(ts / dt)))
    tol = 1e-9
    tb_max, tb_rate = float(d["brake_torque_max"]), float(d["brake_torque_rate_max"])
    dr_max, dr_rate = float(d["rear_steer_max"]), float(d["rear_steer_rate_max"])
    problems = []
    for side in ("rl", "rr"):
        tb = run[f"cmd_brake_torque_{side}"]
        if np.min(tb) < 0.0:
            problems.append(f"brake {side} negative: min {np.min(tb):.3g} N m")
        if np.max(tb) > tb_max * (1 + tol):
            problems.append(f"brake {side} {np.max(tb):.1f} > {tb_max} N m")
        for lg in (1, lag):
            ch = _max_window_change(tb, lg)
            if ch > tb_rate * max(lg * dt, ts) * (1 + 1e-6) + tol:
                problems.append(f"brake {side} changes {ch:.2f} N m over {lg} steps (rate {tb_rate} N m/s, Ts {ts})")
    dr = run["cmd_delta_r"]
    if np.max(np.abs(dr)) > dr_max * (1 + tol):
        problems.append(f"rear steer {math.degrees(np.max(np.abs(dr))):.2f} deg > {math.degrees(dr_max):.1f}")
    for lg in (1, lag):
        ch = _max_window_change(dr, lg)
        if ch > dr_rate * max(lg * dt, ts) * (1 + 1e-6) + tol:
            problems.append(
                f"rear steer changes {math.degrees(ch):.3f} deg over {lg} steps "
                f"(rate {math.degrees(dr_rate):.1f} deg/s, Ts {ts})"
            )
    if "delta_r_actual" in run and "steer_rate_max" in pd:
        ch = _max_window_change(run["delta_r_actual"], 1)
        if ch > float(pd["steer_rate_max"]) * dt * (1 + 1e-6) + tol:
            problems.append(f"plant rear steer moved {math.degrees(ch):.3f} deg in one step")
    print(
        f"S3 {ctrl}: brakes max {np.max(run['cmd_brake_torque_rl']):.0f}/{np.max(run['cmd_brake_torque_rr']):.0f} "
        f"N m, rear steer max {math.degrees(np.max(np.abs(dr))):.2f} deg"
    )
    assert not problems, "; ".join(problems)


# ---------------------------------------------------------------- every row side by side


def test_results_table(get):
    """Every scenario x configuration runs to the end with finite metrics; prints the table."""
    from truckroll.reproduce import format_table

    rows, failed = [], []
    for s in SCENARIOS:
        for c in CONTROLLERS:
            try:
                rows.append(get(s, c.name)[1])
            except Exception as e:  # noqa: BLE001 - listed below, the test fails
                failed.append(f"{s}/{c.name}: {e}")
    print()
    print(format_table(rows))
    bad = [(m["scenario"], m["controller"]) for m in rows if not metrics.all_finite(m)]
    assert not failed, "runs failed: " + "; ".join(failed)
    assert not bad, bad
