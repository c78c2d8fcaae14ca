"""Robustness: the controller at its defaults against a perturbed truck, and bad inputs during a run.

Perturbed truck (plant parameters only; the controller's internal model keeps the nominal values):
masses m_s, m_uf, m_ur +20 %, and with them the inertias I_xx, I_xz, I_zz +20 % (a heavier load of the
same shape: inertia scales with mass at fixed geometry), CG height above the roll axis h +10 %,
cornering stiffnesses C_f, C_r -15 % (worn tyres / wet road).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from truckroll import cosim, runs
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS

SCALE = {
    "m_s": 1.2,
    "m_uf": 1.2,
    "m_ur": 1.2,
    "I_xx": 1.2,
    "I_xz": 1.2,
    "I_zz": 1.2,
    "h": 1.1,
    "C_f": 0.85,
    "C_r": 0.85,
}


def perturbed(plant_fmu) -> dict:
    d = cosim.fmu_defaults(plant_fmu)
    missing = [k for k in SCALE if k not in d]
    assert not missing, f"plant parameters missing: {missing}"
    return {k: float(d[k]) * s for k, s in SCALE.items()}


@pytest.mark.slow
@pytest.mark.parametrize("ctrl", ("LQC", "MPC"))
def test_s1_perturbed_truck_keeps_ltr_below_one(plant_fmu, controller_fmu, ctrl):
    pp = perturbed(plant_fmu)
    _, m = runs.get(plant_fmu, controller_fmu, "S1", ctrl, plant_params=pp)
    _, off = runs.get(plant_fmu, controller_fmu, "S1", "OFF", plant_params=pp)
    msg = (
        f"perturbed S1 {ctrl}: peak |LTR| {m['peak_abs_ltr']:.3f} (OFF {off['peak_abs_ltr']:.3f}), lift "
        f"{m['lift_s']:.2f} s, settling {m['settling_s']:.2f} s (settled {m['settled']}), final LTR "
        f"{m['final_ltr']:.3f}"
    )
    print(msg)
    assert m["peak_abs_ltr"] < 1.0, msg
    assert m["lift_s"] == 0.0, msg
    # the heavier truck lifts less by itself, so also ask that the controller still reduces the peak
    assert m["peak_abs_ltr"] < off["peak_abs_ltr"], msg


# ------------------------------------------------------------------ bad inputs during a run

BAD = (math.nan, math.inf, -math.inf, 1e300, -1e300)
ATTEMPT_STEPS = (0, 37, 120, 250)  # communication steps at which the bad sets are attempted


def _attempt(inst: cosim.Instance, names, log: list, k: int):
    """Try every bad value on every input; record what was accepted (nothing should be)."""
    for name in names:
        v = inst.var(name)
        if v.type != "Real":
            continue
        lo, hi = inst.declared_range(name)
        bad = list(BAD)
        if lo is not None:
            bad.append(lo - max(1.0, abs(lo)))
        if hi is not None:
            bad.append(hi + max(1.0, abs(hi)))
        for x in bad:
            try:
                inst.fmu.setReal([v.vr], [x])
            except FMICallException:
                log.append(("refused", inst.md.modelName, name, x, k))
            else:
                log.append(("ACCEPTED", inst.md.modelName, name, x, k))


def test_bad_inputs_are_refused_and_change_nothing(plant_fmu, controller_fmu):
    """NaN, +-inf, +-1e300 and values beyond a declared [min, max] on every Real input of both FMUs,
    attempted mid-run: every set is refused (fmi2Error), the instances go on, no output is ever
    non-finite (the harness checks each step), and the run equals the undisturbed run exactly."""
    scen = SCENARIOS["S1"]
    cfg = CONTROLLER_BY_NAME["MPC"]
    log: list = []

    def hook(k, t, plant, ctrl):
        if k in ATTEMPT_STEPS:
            _attempt(plant, plant.names("input"), log, k)
            _attempt(ctrl, ctrl.names("input"), log, k)

    t_end = 3.0
    bad_run = cosim.run_closed_loop(plant_fmu, controller_fmu, scen, cfg, t_end=t_end, hook=hook)
    clean = cosim.run_closed_loop(plant_fmu, controller_fmu, scen, cfg, t_end=t_end)
    accepted = [e for e in log if e[0] == "ACCEPTED"]
    print(f"{len(log)} bad sets attempted, {len(accepted)} accepted")
    assert log, "nothing attempted"
    assert not accepted, f"accepted bad sets: {accepted[:12]}"
    for key in clean:
        a = np.asarray(bad_run[key], float)
        assert np.all(np.isfinite(a)), key
        if key == "solve_time":  # wall-clock time of the QP, not a model quantity
            continue
        np.testing.assert_array_equal(a, np.asarray(clean[key], float), err_msg=key)
