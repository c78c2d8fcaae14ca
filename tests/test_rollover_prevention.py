"""Rollover prevention with the shipped defaults: what a vehicle engineer checks before trusting the
controller, beyond the paper's three runs. The packaged FMUs coupled through fmpy, as a user would.

- No wheel lift (plant `wheel_lift`) with the defaults LQC and MPC in S1 and S2, for every bank seed
  (1-10) x sensor-noise seed (1-2) of S2, and MPC in S3 with the lane kept to 1 m at 15 s.
- The observer: mean bank-estimate error within 1 deg in S1 and S2, wind force within 10 % in S2.
- A truck the controller was not tuned for (plant sprung mass +20 %, CG height +10 %, cornering
  stiffness -15 %; the controller unchanged): no lift in S1 and S2.
- Critical crosswind: at every speed of the study (40-90 km/h) the LQC holds OFF's critical wind + 20
  km/h and the MPC OFF's + 40 km/h without a lift (run directly at those winds, OFF's critical wind
  taken from the pinned study of tests/baseline/crosswind_study.json and checked to lift OFF).
- S3 at 50-75 km/h (driver pulses of 0.5 and 0.7 s, lane change in 5 s and 3 s): no lift where OFF
  keeps its wheels down, no longer lift than OFF's where it lifts; exceptions in
  KNOWN_LONGER_THAN_OFF (strict).
- Never worse than no control: in every S3 driver pulse of 0.3-0.7 s, and in S3 with its lane change
  in 3 s instead of 5 s, where OFF keeps its wheels down, so do LQC and MPC. With the lane change to
  the other side (-10 m, with the bank's load transfer), with the driver's pulse either way: the
  cases where a controller lifts and OFF does not, or lifts longer than OFF, are listed in
  KNOWN_OPEN (strict).

The thresholds are the requirement's, not fitted to the figures; the figures are in each message.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from truckroll import cosim, metrics
from truckroll.scenarios import CONTROLLER_BY_NAME, KMH, SCENARIOS
from truckroll.robustness import fast_lane_change, other_truck

pytestmark = pytest.mark.slow

DEFAULTS = ("LQC", "MPC")
STUDY = Path(__file__).resolve().parent / "baseline" / "crosswind_study.json"


def _run(plant_fmu, controller_fmu, scenario: str, row: str, y_ref=None, **overrides):
    scen = SCENARIOS[scenario]
    if y_ref is not None:
        scen = dataclasses.replace(scen, y_ref=y_ref, lane_change_end=fast_lane_change.end)
    if overrides:
        scen = dataclasses.replace(scen, plant_params={**scen.plant_params, **overrides})
    run = cosim.run_closed_loop(plant_fmu, controller_fmu, scen, CONTROLLER_BY_NAME[row], logging_on=False)
    return metrics.compute(run, scen, row)


def _msg(m):
    return (
        f"{m['scenario']} {m['controller']}: peak |LTR| {m['peak_abs_ltr']:.3f}, lift {m['lift_s']:.2f} s, "
        f"bank error {m['bank_est_err_deg']:.2f} deg, F_w error {m['wind_force_est_rel_err']:.1%}"
    )


@pytest.mark.parametrize("row", DEFAULTS)
@pytest.mark.parametrize("scenario", ("S1", "S2"))
def test_defaults_keep_the_wheels_down_and_estimate_the_disturbances(plant_fmu, controller_fmu, scenario, row):
    m = _run(plant_fmu, controller_fmu, scenario, row)
    print(_msg(m))
    assert m["lift_s"] == 0.0, _msg(m)
    assert m["bank_est_err_deg"] <= 1.0, _msg(m)
    if scenario == "S2":
        assert m["wind_force_est_rel_err"] <= 0.10, _msg(m)


@pytest.mark.parametrize("row", DEFAULTS)
def test_s2_no_lift_for_any_bank_or_noise_seed(plant_fmu, controller_fmu, row):
    worst, lifted = 0.0, []
    for bank_seed in range(1, 11):
        for noise_seed in (1, 2):
            m = _run(plant_fmu, controller_fmu, "S2", row, bank_seed=bank_seed, seed=noise_seed)
            worst = max(worst, m["peak_abs_ltr"])
            assert m["bank_est_err_deg"] <= 1.0, f"bank seed {bank_seed}, noise seed {noise_seed}: {_msg(m)}"
            if m["lift_s"] > 0:
                lifted.append(f"bank {bank_seed} noise {noise_seed}: {_msg(m)}")
    print(f"S2 {row}: 20 seeds, worst peak |LTR| {worst:.3f}, lifted in {len(lifted)}")
    assert not lifted, "; ".join(lifted)


def test_s3_mpc_keeps_the_wheels_down_and_the_lane(plant_fmu, controller_fmu):
    m = _run(plant_fmu, controller_fmu, "S3", "MPC")
    msg = f"{_msg(m)}, |Y - Y_ref| at 15 s {m['y_err_end_m']:.2f} m"
    print(msg)
    assert m["lift_s"] == 0.0, msg
    assert m["y_err_end_m"] <= 1.0, msg


@pytest.mark.parametrize("row", DEFAULTS)
@pytest.mark.parametrize("scenario", ("S1", "S2"))
def test_a_truck_the_controller_was_not_tuned_for(plant_fmu, controller_fmu, scenario, row):
    truck = other_truck(plant_fmu)
    m = _run(plant_fmu, controller_fmu, scenario, row, **truck)
    print(f"other truck {truck}: {_msg(m)}")
    assert m["lift_s"] == 0.0, _msg(m)


def test_s3_never_worse_than_no_control(plant_fmu, controller_fmu):
    worse = []

    def compare(label, **variant):
        off = _run(plant_fmu, controller_fmu, "S3", "OFF", **variant)
        for row in DEFAULTS:
            m = _run(plant_fmu, controller_fmu, "S3", row, **variant)
            print(f"{label}: OFF lift {off['lift_s']:.2f} s, {_msg(m)}")
            if off["lift_s"] == 0.0 and m["lift_s"] > 0.0:
                worse.append(f"{label}: {_msg(m)}")

    for d in (0.3, 0.4, 0.5, 0.6, 0.7):
        compare(f"pulse {d} s", driver_duration=d)
    # the lane change in 3 s, more than the truck can follow on S3's bank: OFF (which does not track
    # the lane) keeps its wheels down; the controllers must lag the reference rather than lift
    compare("lane change in 3 s", y_ref=fast_lane_change)
    assert not worse, "; ".join(worse)


#: (lane change, pulse sign, row) where the controlled truck lifts and OFF does not, or lifts longer
#: than OFF where OFF lifts too, kept visible (strict: the test fails when one starts to hold). Empty
#: since the ARS+DBC LQC regulates towards its steady target and saturates its lateral error
#: (`ars_lqc_steady_target`, `ars_lqc_lateral_error_max`): before, steering back to a lane 13 m away
#: after the driver's pulse had turned the truck the other way, it held |LTR| above 1 for 1.6-2.1 s
#: (5 s and 3 s lane change, pulse against it, OFF down); and since the MPC has one slack of its LTR
#: limit per horizon point (`mpc_slack_per_point`): with the shared slack it lifted 0.95-1.01 s with
#: the pulse along the lane change, where OFF lifts 0.58 s.
KNOWN_OPEN: set[tuple[str, int, str]] = set()
#: a lift this much longer than OFF's counts as longer (two communication steps)
LIFT_TOLERANCE_S = 0.02


def _lifts_longer_than_off(m, off) -> bool:
    """The controlled run lifts a wheel where OFF does not, or longer than OFF (beyond the tolerance)."""
    return m["lift_s"] > 0.0 and m["lift_s"] > off["lift_s"] + LIFT_TOLERANCE_S


def test_s3_lane_change_to_the_other_side(plant_fmu, controller_fmu):
    base = SCENARIOS["S3"]
    lines, problems = [], []
    for label, y_ref in (("-10 m in 5 s", lambda t: -base.y_ref(t)), ("-10 m in 3 s", lambda t: -fast_lane_change(t))):
        for sign in (1, -1):
            peak = {"driver_peak": sign * abs(base.plant_params.get("driver_peak", 0.0))}
            off = _run(plant_fmu, controller_fmu, "S3", "OFF", y_ref=y_ref, **peak)
            for row in DEFAULTS:
                m = _run(plant_fmu, controller_fmu, "S3", row, y_ref=y_ref, **peak)
                lines.append(f"{label}, pulse {sign:+d}: OFF lift {off['lift_s']:.2f} s, {_msg(m)}")
                worse = _lifts_longer_than_off(m, off)
                if worse != ((label, sign, row) in KNOWN_OPEN):
                    problems.append(lines[-1] + (" (in KNOWN_OPEN but holds now: remove it)" if not worse else ""))
    print("\n" + "\n".join(lines))
    assert not problems, "; ".join(problems)


#: (speed km/h, pulse s, lane change, row) of S3 at other speeds where the controlled truck lifts
#: although OFF does not, or lifts longer than OFF (strict, as KNOWN_OPEN). The ARS+DBC LQC: its
#: rear steer, in phase with the driver's pulse (its yaw-rate feedback), turns the rebound after the
#: pulse into a second lift (docs/results.md); its LTR and steer weights do not remove it.
KNOWN_LONGER_THAN_OFF: set[tuple[float, float, str, str]] = {
    (65.0, 0.7, "5 s", "LQC"),
    (75.0, 0.7, "5 s", "LQC"),
    (75.0, 0.7, "3 s", "LQC"),
}


def test_s3_at_other_speeds_never_lifts_longer_than_no_control(plant_fmu, controller_fmu):
    """S3 at 50-75 km/h with driver pulses of 0.5 and 0.7 s and the 5 s and 3 s lane change: where
    OFF keeps its wheels down the controllers do, and where OFF lifts they lift no longer (within
    two communication steps); the exceptions are KNOWN_LONGER_THAN_OFF. (At 40 km/h nothing comes
    near a lift, peak |LTR| <= 0.84: `robustness -- S3speeds` in tools/ runs it.)"""
    lines, problems = [], []
    for v in (50.0, 65.0, 75.0):
        for d in (0.5, 0.7):
            for lane, y_ref in (("5 s", None), ("3 s", fast_lane_change)):
                var = {"vx0": v * KMH, "driver_duration": d}
                off = _run(plant_fmu, controller_fmu, "S3", "OFF", y_ref=y_ref, **var)
                for row in DEFAULTS:
                    m = _run(plant_fmu, controller_fmu, "S3", row, y_ref=y_ref, **var)
                    lines.append(f"{v:g} km/h, pulse {d} s, lane change {lane}: OFF lift {off['lift_s']:.2f} s "
                                 f"(peak {off['peak_abs_ltr']:.2f}), {_msg(m)}")
                    worse = _lifts_longer_than_off(m, off)
                    if worse != ((v, d, lane, row) in KNOWN_LONGER_THAN_OFF):
                        problems.append(lines[-1] + (" (known but holds now: remove it)" if not worse else ""))
    print("\n" + "\n".join(lines))
    assert not problems, "; ".join(problems)


def _pinned_off_critical() -> dict[float, float]:
    study = json.loads(STUDY.read_text())
    return {
        float(p["vx_kmh"]): float(p["v_crit_kmh"])
        for p in study["points"]
        if p["controller"] == "OFF" and p["criterion"] == "lift" and p.get("v_crit_kmh") is not None
    }


def test_critical_crosswind_margins_over_no_control(plant_fmu, controller_fmu):
    """At each speed: OFF lifts at its pinned critical wind; LQC does not lift at 20 km/h more, the MPC
    not at 40 km/h more (a lift is monotone in the wind speed, the study's assumption)."""
    off_crit = _pinned_off_critical()
    assert sorted(off_crit) == [40.0, 50.0, 60.0, 70.0, 80.0, 90.0], off_crit
    problems = []
    for vx, vc in sorted(off_crit.items()):
        s1 = {"vx0": vx * KMH}
        off = _run(plant_fmu, controller_fmu, "S1", "OFF", wind_v0=vc * KMH, **s1)
        if off["lift_s"] == 0.0:
            problems.append(f"{vx:g} km/h: OFF does not lift at its pinned critical wind {vc:.1f} km/h")
        for row, margin in (("LQC", 20.0), ("MPC", 40.0)):
            m = _run(plant_fmu, controller_fmu, "S1", row, wind_v0=(vc + margin) * KMH, **s1)
            print(f"{vx:g} km/h, wind {vc + margin:.1f} km/h: {_msg(m)}")
            if m["lift_s"] > 0.0:
                problems.append(f"{vx:g} km/h: {row} lifts at OFF + {margin:g} = {vc + margin:.1f} km/h")
    assert not problems, "; ".join(problems)
