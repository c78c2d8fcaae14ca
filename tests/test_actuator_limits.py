"""Actuator limits of every command, for every controller row in every scenario, at every
communication step of the coupled 15 s runs (the commands as applied to the plant, `cmd_*`).

The limits are the controller's declared start values (its modelDescription), overridden by the
parameters the run set (scenario and row, `run.meta["controller_params"]`), never copied numbers:
- AFS (actuation 1): |delta_f_cmd| <= front_steer_max, |change per step| <= front_steer_rate_max * dt;
  delta_r_cmd and both brake torques stay 0.
- ARS+DBC (actuation 2): |delta_r_cmd| <= rear_steer_max, rate <= rear_steer_rate_max; each brake
  torque in [0, brake_torque_max], one side at a time, and each torque and the differential
  T_rl - T_rr move by at most brake_torque_rate_max * dt per step; delta_f_cmd stays 0 (the driver's
  steer is the plant's own input).
- controller 0 (OFF): every command 0.
The controller limits the rate per communication step (rate * h), so the per-step check is exact up
to rounding (relative 1e-9).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckroll import runs
from truckroll.cosim import fmu_defaults
from truckroll.scenarios import SCENARIOS, controllers_for

pytestmark = pytest.mark.slow

CASES = [(s, c.name) for s, sc in SCENARIOS.items() for c in controllers_for(sc)]
REL = 1e-9


def _limits(controller_fmu, run) -> dict:
    p = dict(fmu_defaults(controller_fmu))
    p.update(run.meta.get("controller_params", {}))
    return p


def _check(name, x, max_abs, rate, dt, problems, lower=None):
    x = np.asarray(x, float)
    if not np.all(np.isfinite(x)):
        problems.append(f"{name}: non-finite values")
        return 0.0, 0.0
    mag = float(np.max(np.abs(x))) if x.size else 0.0
    step = float(np.max(np.abs(np.diff(np.concatenate([[0.0], x]))))) if x.size else 0.0
    if mag > max_abs * (1 + REL) + 1e-300:
        k = int(np.argmax(np.abs(x)))
        problems.append(f"{name}: |value| {mag:.6g} > limit {max_abs:.6g} at sample {k}")
    if lower is not None and float(np.min(x)) < lower:
        problems.append(f"{name}: below {lower} (min {float(np.min(x)):.6g})")
    if step > rate * dt * (1 + REL) + 1e-12:
        k = int(np.argmax(np.abs(np.diff(np.concatenate([[0.0], x])))))
        problems.append(f"{name}: moves {step:.6g} in one step of {dt} s at sample {k}, limit {rate:.6g}/s * dt")
    return mag / max_abs if max_abs else 0.0, step / (rate * dt) if rate else 0.0


@pytest.mark.parametrize("scenario,controller", CASES)
def test_commands_within_declared_limits_every_step(plant_fmu, controller_fmu, scenario, controller):
    run, _ = runs.get(plant_fmu, controller_fmu, scenario, controller)
    lim = _limits(controller_fmu, run)
    t = np.asarray(run["time"], float)
    dt = float(np.max(np.diff(t)))
    assert abs(float(np.min(np.diff(t))) - dt) < 1e-9, "the check assumes a fixed communication step"
    cmd = {k: np.asarray(run[f"cmd_{k}"], float) for k in ("delta_f", "delta_r", "brake_torque_rl", "brake_torque_rr")}
    problems: list[str] = []
    used = {}
    if int(lim["controller"]) == 0:
        for k, x in cmd.items():
            if np.any(x != 0.0):
                problems.append(f"OFF: {k} is not 0 (max |.| {np.max(np.abs(x)):.3g})")
    elif int(lim["actuation"]) == 1:
        used["delta_f"] = _check("delta_f_cmd", cmd["delta_f"], float(lim["front_steer_max"]),
                                 float(lim["front_steer_rate_max"]), dt, problems)
        for k in ("delta_r", "brake_torque_rl", "brake_torque_rr"):
            if np.any(cmd[k] != 0.0):
                problems.append(f"AFS: {k} is not 0")
    else:
        used["delta_r"] = _check("delta_r_cmd", cmd["delta_r"], float(lim["rear_steer_max"]),
                                 float(lim["rear_steer_rate_max"]), dt, problems)
        tb_max, tb_rate = float(lim["brake_torque_max"]), float(lim["brake_torque_rate_max"])
        for side in ("rl", "rr"):
            used[side] = _check(f"brake_torque_{side}_cmd", cmd[f"brake_torque_{side}"], tb_max, tb_rate, dt,
                                problems, lower=0.0)
        both = np.logical_and(cmd["brake_torque_rl"] > 0.0, cmd["brake_torque_rr"] > 0.0)
        if np.any(both):
            problems.append(f"both rear brakes on at {int(np.sum(both))} samples")
        used["dT"] = _check("brake differential", cmd["brake_torque_rl"] - cmd["brake_torque_rr"], tb_max, tb_rate,
                            dt, problems)
        if np.any(cmd["delta_f"] != 0.0):
            problems.append("ARS+DBC: delta_f_cmd is not 0")
    print(f"{scenario} {controller}: fraction of (magnitude, rate) limit used: "
          + ", ".join(f"{k} ({m:.2f}, {r:.2f})" for k, (m, r) in used.items()))
    assert not problems, f"{scenario} {controller}: " + "; ".join(problems)


def test_the_limits_come_from_the_model_description(controller_fmu):
    """The limit parameters exist with positive finite start values (else the checks above would
    silently test nothing)."""
    d = fmu_defaults(controller_fmu)
    for k in ("front_steer_max", "front_steer_rate_max", "rear_steer_max", "rear_steer_rate_max", "brake_torque_max",
              "brake_torque_rate_max"):
        assert k in d and math.isfinite(float(d[k])) and float(d[k]) > 0.0, (k, d.get(k))
