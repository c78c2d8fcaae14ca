"""Safe when a sensor fails or the truck is slow (the controller's safety monitor, fmu-controller/src/
monitor): the packaged FMUs through fmpy, faults injected on the wire between them (harness.faults).

- Fault matrix: each of the four sensors x {stuck, reads zero, bias, 10x noise, slow drift} and a
  0.5 s dropout of all sensors, from t = 3 s, x {LQC, MPC} x two scenarios in which the uncontrolled
  truck keeps its wheels down (a 150 km/h crosswind step at 55 km/h with AFS, and S3 with ARS+DBC):
  the controlled truck never lifts a wheel. The detection latencies are printed as a table.
- Dead sensors: every input at zero, at any speed from 0 to 30 m/s: |delta_f_cmd| <= 1 deg for 10 s.
- No false alarm with healthy sensors in S1, S2 and S3, and their figures within 2 % of the same
  runs with the monitor off.
- Activation by speed with hysteresis: `active` rises above activation_speed_on and falls below
  activation_speed_off, and the command is zero while inactive.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckroll import cosim, faults, metrics
from truckroll.scenarios import CONTROLLER_BY_NAME, KMH, SCENARIOS

pytestmark = pytest.mark.slow

DEG = math.pi / 180.0


def _scenario(name: str):
    if name == "wind150":
        s = SCENARIOS["S1"]
        return dataclasses.replace(s, name="wind150", plant_params={**s.plant_params, "wind_v0": 150.0 * KMH})
    return SCENARIOS[name]


def _run(plant_fmu, controller_fmu, scen, row, hook=None, controller_params=None):
    run = cosim.run_closed_loop(
        plant_fmu, controller_fmu, scen, CONTROLLER_BY_NAME[row], hook=hook, logging_on=False,
        controller_params=controller_params,
    )
    return run, metrics.compute(run, scen, row)


#: Cases known not to hold, kept visible (strict: the test fails if one starts to hold, so the list
#: cannot go stale). Empty since the MPC's lateral error is saturated (`lateral_error_max`): a
#: roll-angle sensor drifting by 0.1 deg/s reads as a growing bank, which no redundancy here tells
#: apart from a real one (src/monitor: undetectable); 10 s after its start it is a 1.2 deg bank error,
#: and before the saturation the default MPC's lane change in S3 then lifted a wheel for 0.3 s (peak
#: |LTR| 0.93; OFF 0.77). With it the peak is the healthy run's, 0.88, at the driver's pulse.
KNOWN_OPEN: set[tuple[str, str, str]] = set()


@pytest.mark.parametrize("scen_name", ("wind150", "S3"))
def test_fault_matrix_never_lifts_where_off_does_not(plant_fmu, controller_fmu, scen_name):
    scen = _scenario(scen_name)
    _, off = _run(plant_fmu, controller_fmu, scen, "OFF")
    assert off["lift_s"] == 0.0, f"{scen_name}: OFF lifts ({off['peak_abs_ltr']:.3f}), not a valid scenario"
    lifted, lines = [], []
    for f in faults.matrix(t0=3.0):
        cells = []
        for row in ("LQC", "MPC"):
            run, m = _run(plant_fmu, controller_fmu, scen, row, hook=f.hook())
            lat = faults.detection_latency(run, f.t0)
            cells.append(f"{row} peak {m['peak_abs_ltr']:.2f} {'LIFT' if m['lift_s'] > 0 else 'ok  '} "
                         f"detect {'-' if lat is None else f'{lat:.2f} s':>7}")
            known = (scen_name, f.label, row) in KNOWN_OPEN
            if (m["lift_s"] > 0.0) != known:
                lifted.append(
                    f"{f.label} {row}: peak {m['peak_abs_ltr']:.3f}, lift {m['lift_s']:.2f} s"
                    + (" (listed in KNOWN_OPEN but no longer lifts: remove it)" if known else "")
                )
            assert np.all(np.isfinite(run["delta_f_cmd"])) and np.all(np.isfinite(run["delta_r_cmd"]))
        lines.append(f"  {f.label:<36} " + " | ".join(cells))
    print(f"\n{scen_name} (OFF peak |LTR| {off['peak_abs_ltr']:.3f}, no lift), fault from 3 s:")
    print("\n".join(lines))
    assert not lifted, "; ".join(lifted)


@pytest.mark.parametrize("row", ("LQC", "MPC"))
def test_dead_sensors_never_steer(controller_fmu, row):
    """The controller alone, every input at zero (dead sensors) with vx from 0 to 30 m/s."""
    worst = {}
    for vx in (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0):
        c = cosim.Instance(controller_fmu, "ctrl")
        try:
            c.fmu.setupExperiment(startTime=0.0)
            c.fmu.enterInitializationMode()
            c.set({**CONTROLLER_BY_NAME[row].params}, allowed=("parameter",))
            c.set({"vx": vx}, allowed=("input",))
            c.fmu.exitInitializationMode()
            peak = 0.0
            for k in range(1000):
                c.fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
                peak = max(peak, abs(c.get("delta_f_cmd")))
            worst[vx] = math.degrees(peak)
        finally:
            c.free()
    print(f"{row}: peak |delta_f_cmd| over 10 s with dead sensors, deg by vx: {worst}")
    assert max(worst.values()) <= 1.0, worst


@pytest.mark.parametrize("scen_name", ("S1", "S2", "S3"))
def test_no_false_alarm_and_figures_unchanged(plant_fmu, controller_fmu, scen_name):
    scen = SCENARIOS[scen_name]
    for row in ("LQC", "MPC"):
        run, m = _run(plant_fmu, controller_fmu, scen, row)
        _, m_off = _run(plant_fmu, controller_fmu, scen, row, controller_params={"monitor": False})
        sf = np.asarray(run["sensor_fault"])
        act = np.asarray(run["active"])
        msg = f"{scen_name} {row}: sensor_fault max {int(sf.max())}, active min {act.min()}"
        print(msg, f"peak {m['peak_abs_ltr']:.4f} (monitor off {m_off['peak_abs_ltr']:.4f})")
        assert sf.max() == 0 and act.min() > 0.5, msg
        for k in ("peak_abs_ltr", "mean_abs_ltr", "rms_y_err"):
            assert abs(m[k] - m_off[k]) <= 0.02 * abs(m_off[k]) + 1e-9, f"{msg}: {k} {m[k]} vs {m_off[k]}"


def test_activation_by_speed_with_hysteresis(controller_fmu):
    """vx ramps 0 -> 12 -> 0 m/s (sensors healthy-looking: zero, the truck straight): `active` turns on
    at activation_speed_on on the way up and off at activation_speed_off on the way down, and the
    command is zero once the controller has been inactive for longer than its fade time (it fades
    out, it does not jump)."""
    c = cosim.Instance(controller_fmu, "ctrl")
    d = cosim.fmu_defaults(controller_fmu)
    v_on, v_off = float(d["activation_speed_on"]), float(d["activation_speed_off"])
    fade = float(d["activation_fade_time"])
    try:
        c.fmu.setupExperiment(startTime=0.0)
        c.fmu.enterInitializationMode()
        # the LQC: with every sensor at zero its command stays at zero (no steering without a reason,
        # so the monitor sees no fault and only the speed decides; the MPC in the same case starts
        # to steer and is stopped by the no-response check, test_dead_sensors_never_steer)
        c.set({"controller": 1}, allowed=("parameter",))
        c.fmu.exitInitializationMode()
        on_at = off_at = None
        prev = c.fmu.getBoolean([c.var("active").vr])[0]
        inactive_since = 0.0
        n = 2400
        for k in range(n):
            t = k * 0.01
            vx = 12.0 * (t / 12.0 if t < 12.0 else (24.0 - t) / 12.0)
            c.set({"vx": vx}, allowed=("input",))
            c.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
            act = c.fmu.getBoolean([c.var("active").vr])[0]
            if act and not prev and on_at is None:
                on_at = vx
            if prev and not act:
                inactive_since = t
                if t > 12.0 and off_at is None:
                    off_at = vx
            if not act and t - inactive_since > fade + 0.011:
                assert abs(c.get("delta_f_cmd")) < 1e-12, f"command {c.get('delta_f_cmd')} while inactive at {vx} m/s"
            prev = act
        print(f"active on at {on_at} m/s (v_on {v_on}), off at {off_at} m/s (v_off {v_off})")
        assert on_at is not None and abs(on_at - v_on) < 0.05, on_at
        assert off_at is not None and abs(off_at - v_off) < 0.05, off_at
    finally:
        c.free()
