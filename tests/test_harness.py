"""The harness itself: metrics on synthetic signals with known answers, and the coupling code against
fmpy's own simulate_fmu (plant alone, same inputs)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from fmpy import simulate_fmu

from truckroll import cosim, metrics
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS, min_jerk

DT = 0.01


def grid(t_end=15.0, dt=DT):
    return np.arange(int(round(t_end / dt)) + 1) * dt


# --------------------------------------------------------------------------------------------------
# metrics on synthetic signals
# --------------------------------------------------------------------------------------------------


def test_settling_time_of_an_exponential_decay():
    """x = -0.8 exp(-(t-2)/0.4) from t = 2: |x| < 0.05 after 0.4 ln(16) = 1.109 s, known to one step."""
    t = grid()
    x = np.where(t >= 2.0, -0.8 * np.exp(-(t - 2.0) / 0.4), 0.0)
    ts, ok = metrics.settling_time(t, x, 2.0)
    exact = 0.4 * math.log(0.8 / 0.05)
    assert ok
    assert exact <= ts <= exact + DT + 1e-12, (ts, exact)


def test_settling_time_never_settles_reports_run_length_and_flag():
    t = grid()
    x = 0.2 * np.sin(2 * math.pi * 0.5 * t)
    ts, ok = metrics.settling_time(t, x, 2.0)
    assert not ok
    assert ts == pytest.approx(13.0)


def test_settling_time_needs_a_final_hold():
    """Entering the band 0.5 s before the end is not settling (hold 1 s)."""
    t = grid()
    x = np.where(t < 14.5, 0.3, 0.0)
    ts, ok = metrics.settling_time(t, x, 2.0)
    assert not ok and ts == pytest.approx(13.0)
    x = np.where(t < 13.5, 0.3, 0.0)
    ts, ok = metrics.settling_time(t, x, 2.0)
    assert ok and ts == pytest.approx(11.5)


def test_settling_time_inside_band_from_onset():
    t = grid()
    ts, ok = metrics.settling_time(t, 0.01 * np.sin(t), 2.0)
    assert ok and ts == 0.0


def test_rms_of_a_sine_and_a_constant():
    t = grid(10.0)[:-1]  # whole periods of 0.5 Hz
    assert metrics.rms(0.3 * np.sin(2 * math.pi * 0.5 * t)) == pytest.approx(0.3 / math.sqrt(2), rel=1e-9)
    assert metrics.rms(np.full(7, -0.25)) == pytest.approx(0.25)


def test_lift_time_of_a_pulse():
    t = grid()
    lift = (t >= 3.0 - 1e-9) & (t < 4.5 - 1e-9)
    assert metrics.lift_time(t, lift) == pytest.approx(1.5, abs=1e-9)
    assert metrics.lift_time(t, np.zeros_like(t)) == 0.0


def test_excursions_follow_the_first_push():
    t = grid()
    x = np.where(t >= 2.0, -0.7 * np.exp(-(t - 2) / 0.3) + 0.1 * (1 - np.exp(-(t - 2) / 2.0)), 0.0)
    over, under = metrics.excursions(t, x, 2.0)  # direction of the largest |x|: negative
    assert over == pytest.approx(0.7, abs=0.01)
    assert under == pytest.approx(x.max(), abs=1e-12) and 0.09 < under < 0.1
    assert metrics.excursions(t, x, 2.0, -1.0) == (over, under)
    # a controller's counter-steer first pulls it positive: the direction stays the disturbance's
    y = np.where((t >= 2.0) & (t < 2.1), 0.3, x)
    assert metrics.excursions(t, y, 2.0, -1.0) == pytest.approx((0.7 * math.exp(-0.1 / 0.3), 0.3), abs=0.02)


def _synthetic_run(ars=False):
    t = grid()
    on = t >= 2.0
    fw = np.where(on, 80e3, 0.0)
    theta = np.where(on, math.radians(2.0), 0.0)
    ltr = np.where(on, -0.6 * np.exp(-(t - 2) / 0.3), 0.0)
    run = {
        "time": t,
        "LTR": ltr,
        "wheel_lift": np.zeros_like(t),
        "wind_force": fw,
        "wind_force_est": fw * 1.05,
        "bank_angle": theta,
        "bank_angle_est": theta + math.radians(0.25),
        "yaw_rate": np.where(on, 0.2, 0.0),
        "heading": 0.2 * np.clip(t - 2, 0, None),
        "Y": 0.5 * np.sin(t),
        "lateral_acceleration": np.zeros_like(t),
        "cmd_delta_f": np.where(on, math.radians(-4.0), 0.0),
        "delta_f_actual": np.clip((t - 2.0) * math.radians(-30.0), math.radians(-4.0), 0.0),
        "cmd_delta_r": np.zeros_like(t),
        "cmd_brake_torque_rl": np.zeros_like(t),
        "cmd_brake_torque_rr": np.zeros_like(t),
        "Y_ref": np.zeros_like(t),
    }
    return run


def test_compute_known_values_and_keys():
    run = _synthetic_run()
    m = metrics.compute(run, SCENARIOS["S1"], "TEST")
    assert set(metrics.REQUIRED_KEYS) <= set(m)
    assert metrics.all_finite(m)
    t = run["time"]
    assert m["peak_abs_ltr"] == pytest.approx(0.6)
    assert m["mean_abs_ltr"] == pytest.approx(np.mean(np.abs(run["LTR"][t >= 2.0])))
    assert m["settling_s"] == pytest.approx(0.3 * math.log(0.6 / 0.05), abs=DT)
    assert m["wind_force_est_rel_err"] == pytest.approx(0.05)
    assert m["bank_est_err_deg"] == pytest.approx(0.25)
    assert m["peak_abs_steer_deg"] == pytest.approx(4.0)
    assert m["peak_steer_rate_deg_s"] == pytest.approx(30.0, rel=1e-6)
    assert m["rms_y_err"] == pytest.approx(metrics.rms(0.5 * np.sin(t)))
    assert m["peak_yaw_rate_deg_s"] == pytest.approx(math.degrees(0.2))
    assert m["final_heading_deg"] == pytest.approx(math.degrees(0.2 * 13.0))


def test_compute_s3_extras():
    run = _synthetic_run()
    t = run["time"]
    run["Y_ref"] = np.array([SCENARIOS["S3"].y_ref(x) for x in t])
    run["Y"] = run["Y_ref"] - 3.0 * (t > 4.0)
    run["cmd_brake_torque_rl"] = np.clip(200 * (t - 1), 0, 900)
    m = metrics.compute(run, SCENARIOS["S3"], "TEST")
    assert metrics.all_finite(m)
    assert m["peak_brake_rl_Nm"] == pytest.approx(900.0)
    assert m["max_y_err_after_lc_m"] == pytest.approx(3.0)
    assert m["final_y_err_m"] == pytest.approx(3.0)
    assert m["lane_kept"] is False
    run["Y"] = run["Y_ref"] - 3.0 * ((t > 4.0) & (t < 12.0))  # late, then in the lane
    m = metrics.compute(run, SCENARIOS["S3"], "TEST")
    assert m["max_y_err_after_lc_m"] == pytest.approx(3.0)
    assert m["final_y_err_m"] == 0.0 and m["lane_kept"] is True


def test_min_jerk_reference():
    assert min_jerk(0.5, 0.5, 5.0, 10.0) == 0.0
    assert min_jerk(3.0, 0.5, 5.0, 10.0) == pytest.approx(5.0)
    assert min_jerk(6.0, 0.5, 5.0, 10.0) == 10.0
    # peak second derivative 10 m * 5.7735 / T^2
    t = np.linspace(0.5, 5.5, 20001)
    y = np.array([min_jerk(x, 0.5, 5.0, 10.0) for x in t])
    acc = np.gradient(np.gradient(y, t), t)
    assert np.max(np.abs(acc[50:-50])) == pytest.approx(10 * 5.7735 / 25, rel=2e-3)


# --------------------------------------------------------------------------------------------------
# the coupling code against fmpy's simulate_fmu
# --------------------------------------------------------------------------------------------------


@dataclass
class PlantOnly:
    """A plant-alone 'scenario': built-in wind step plus scripted steer and bank inputs."""

    name: str = "plant_only"
    plant_params: dict = field(default_factory=lambda: {"wind_profile": 1, "wind_t0": 1.0, "wind_v0": 30.0})

    @staticmethod
    def inputs(t: float) -> dict:
        return {
            "delta_f": math.radians(3.0) * math.sin(2 * math.pi * 0.4 * t),
            "road_bank": math.radians(1.5) * (1 - math.cos(2 * math.pi * 0.2 * t)),
        }


def test_plant_alone_equals_fmpy_simulate_fmu(plant_fmu):
    """Same parameters, same inputs on the same grid: cosim.run_closed_loop(plant only) must give what
    fmpy's own co-simulation driver gives, to rounding."""
    t_end = 4.0
    sc = PlantOnly()
    mine = cosim.run_closed_loop(plant_fmu, None, sc, None, t_end=t_end, dt=DT)
    t = grid(t_end)
    sig = np.zeros(t.size, dtype=[("time", float), ("delta_f", float), ("road_bank", float)])
    sig["time"] = t
    sig["delta_f"] = [sc.inputs(x)["delta_f"] for x in t]
    sig["road_bank"] = [sc.inputs(x)["road_bank"] for x in t]
    outs = mine.meta["plant_outputs"]
    ref = simulate_fmu(
        str(plant_fmu),
        start_time=0.0,
        stop_time=t_end,
        step_size=DT,
        output_interval=DT,
        start_values=sc.plant_params,
        input=sig,
        output=outs,
    )
    assert ref["time"].size == mine["time"].size
    np.testing.assert_allclose(mine["time"], ref["time"], rtol=0, atol=1e-12)
    worst = []
    for name in outs:
        a = np.asarray(mine[name], float)
        b = np.asarray(ref[name], float)
        err = np.max(np.abs(a - b) / (1e-9 + np.abs(b)))
        worst.append((err, name))
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, err_msg=name)
    # and the run did something: the wind step and the steer move the truck
    assert np.max(np.abs(mine["LTR"])) > 0.05
    assert np.max(np.abs(mine["cmd_delta_f"] - sig["delta_f"])) == 0.0
    print("plant alone vs simulate_fmu: worst relative difference", max(worst))


def test_coupling_wiring(plant_fmu, controller_fmu):
    """Jacobi wiring: what the plant got over [t_k, t_k+1] is the controller's output at t_k."""
    run = cosim.run_closed_loop(plant_fmu, controller_fmu, SCENARIOS["S1"], CONTROLLER_BY_NAME["MPC"], t_end=3.0)
    for o, i in cosim.CTRL_TO_PLANT.items():
        np.testing.assert_array_equal(run[cosim.CMD_PREFIX + i], run[o])
    assert np.max(np.abs(run["delta_f_cmd"])) > 0.0, "the MPC never steered during a 220 km/h wind step"
    assert run["time"].size == 301
    # parameters really reached the FMUs
    assert run.meta["controller_params"]["controller"] == 2
    assert run.meta["plant_params"]["wind_profile"] == 1


def test_unknown_parameter_is_an_error(plant_fmu):
    with pytest.raises(cosim.CosimError, match="no_such_parameter"):
        cosim.run_closed_loop(plant_fmu, None, PlantOnly(), None, t_end=0.1, plant_params={"no_such_parameter": 1.0})


def test_unpack_once_per_process(plant_fmu):
    a = cosim.unpack(plant_fmu)
    b = cosim.unpack(plant_fmu)
    assert a[0] == b[0] and a[1] is b[1]


def test_release_unpacked_removes_and_forgets(plant_fmu):
    import os

    d, _ = cosim.unpack(plant_fmu)
    assert os.path.isdir(d)
    assert cosim.release_unpacked() >= 1
    assert not os.path.exists(d)
    d2, md = cosim.unpack(plant_fmu)  # unzips again
    assert os.path.isdir(d2) and md.coSimulation.modelIdentifier == "TruckPlant"
