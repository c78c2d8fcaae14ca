"""Static checks of the packaged FMUs: fmpy's validator, the archive layout, and the
modelDescription.xml against the interface contract (the FMI requirements).

The XML is read with the standard library's ElementTree, independently of the Rust writer and
of fmpy's reader; units are checked by their SI base-unit exponents from <UnitDefinitions>, not
by how their names are spelled.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

FMUS = ["TruckPlant", "RolloverController"]

# ---------------------------------------------------------------------------------------------
# The contract (the README's interface). Types: R Real, I Integer (or Enumeration), B Boolean.

PLANT_INPUTS = {
    "delta_f": "R", "delta_r": "R", "brake_torque_rl": "R", "brake_torque_rr": "R",
    "wind_speed": "R", "road_bank": "R",
}
PLANT_OUTPUTS = {
    **{n: "R" for n in [
        "LTR", "roll_angle", "roll_rate", "yaw_rate", "heading", "lateral_velocity",
        "lateral_acceleration", "X", "Y", "longitudinal_velocity", "Fz_fl", "Fz_fr", "Fz_rl",
        "Fz_rr", "wind_force", "bank_angle", "delta_f_driver", "roll_rate_meas",
        "roll_angle_meas", "yaw_rate_meas", "lateral_acceleration_meas", "delta_f_actual",
        "delta_r_actual", "wind_speed_total", "bank_accel"]},
    "wheel_lift": "B",
}
# The truck's vehicle and aero parameters are not listed here: they are declared once
# (truck-params/src/lib.rs), and test_the_shared_truck_parameters_agree compares the two FMUs.
PLANT_PARAMETERS = {
    "vx0": "R", "speed_hold": "B", "steer_max": "R", "steer_rate_max": "R",
    "internal_step": "R",
    "wind_profile": "I", "wind_t0": "R", "wind_v0": "R", "wind_amp": "R", "wind_freq": "R",
    "bank_profile": "I", "bank_t0": "R", "bank_mean": "R", "bank_std": "R", "bank_rate": "R",
    "bank_seed": "I",
    "driver_profile": "I", "driver_t0": "R", "driver_peak": "R", "driver_duration": "R",
    "noise_power_roll_rate": "R", "noise_power_roll_angle": "R", "noise_mean_roll_rate": "R",
    "noise_mean_roll_angle": "R", "noise_sample_time": "R", "seed": "I",
}
CTRL_INPUTS = {n: "R" for n in [
    "roll_rate_meas", "roll_angle_meas", "yaw_rate_meas", "lateral_acceleration_meas", "Y_meas",
    "heading_meas", "vx", "delta_f_driver", "Y_ref"]}
CTRL_OUTPUTS = {
    **{n: "R" for n in [
        "delta_f_cmd", "delta_r_cmd", "brake_torque_rl_cmd", "brake_torque_rr_cmd",
        "wind_force_est", "bank_angle_est", "bank_accel_est", "LTR_est", "solve_time"]},
    "solver_status": "I", "solver_iterations": "I",
}
CTRL_PARAMETERS = {
    "controller": "I", "actuation": "I", "drc": "B", "mpc_disturbance": "I",
    "Ts": "R", "Hp": "I", "Hc": "I",
    **{n: "R" for n in [
        "qf_wind_gain", "qf_wind_tau", "qf_bank_gain", "qf_bank_tau", "qf_pb_gain", "qf_pb_tau",
        "mpc_weight_ltr", "mpc_weight_roll", "mpc_weight_du", "ltr_limit",
        "lqc_R", "lqc_Q1", "lqc_Q2", "front_steer_max", "front_steer_rate_max", "rear_steer_max",
        "rear_steer_rate_max", "brake_torque_max", "brake_torque_rate_max",
        "obs_pole_re_1", "obs_pole_re_2", "obs_pole_re_3",
        "obs_pole_im_1", "obs_pole_im_2", "obs_pole_im_3"]},
}
CONTRACT = {
    "TruckPlant": {"input": PLANT_INPUTS, "output": PLANT_OUTPUTS, "parameter": PLANT_PARAMETERS},
    "RolloverController": {"input": CTRL_INPUTS, "output": CTRL_OUTPUTS,
                           "parameter": CTRL_PARAMETERS},
}

# SI dimensions as FMI 2.0 BaseUnit exponents (kg, m, s, rad); anything absent is 0.
RAD = {"rad": 1}
RAD_S = {"rad": 1, "s": -1}
RAD_S2 = {"rad": 1, "s": -2}
M = {"m": 1}
M_S = {"m": 1, "s": -1}
M_S2 = {"m": 1, "s": -2}
N = {"kg": 1, "m": 1, "s": -2}
NM = {"kg": 1, "m": 2, "s": -2}
S = {"s": 1}
KG = {"kg": 1}
KGM2 = {"kg": 1, "m": 2}
HZ = {"s": -1}
EXPECTED_DIMENSIONS = {
    "TruckPlant": {
        "delta_f": RAD, "delta_r": RAD, "brake_torque_rl": NM, "brake_torque_rr": NM,
        "wind_speed": M_S, "road_bank": RAD,
        "roll_angle": RAD, "roll_rate": RAD_S, "yaw_rate": RAD_S, "heading": RAD,
        "lateral_velocity": M_S, "lateral_acceleration": M_S2, "X": M, "Y": M,
        "longitudinal_velocity": M_S, "Fz_fl": N, "Fz_fr": N, "Fz_rl": N, "Fz_rr": N,
        "wind_force": N, "bank_angle": RAD, "delta_f_driver": RAD, "roll_rate_meas": RAD_S,
        "roll_angle_meas": RAD, "yaw_rate_meas": RAD_S, "lateral_acceleration_meas": M_S2,
        "delta_f_actual": RAD, "delta_r_actual": RAD, "wind_speed_total": M_S,
        "bank_accel": RAD_S2,
        "m_s": KG, "m_uf": KG, "m_ur": KG, "I_xx": KGM2, "I_xz": KGM2, "I_zz": KGM2,
        "h": M, "r": M, "h_u": M, "l_f": M, "l_r": M, "t_w": M, "R_w": M, "J_w": KGM2,
        "C_f": {**N, "rad": -1}, "C_r": {**N, "rad": -1},
        "k_f": {**NM, "rad": -1}, "k_r": {**NM, "rad": -1},
        "k_tf": {**NM, "rad": -1}, "k_tr": {**NM, "rad": -1},
        "b_f": {**NM, "s": -1, "rad": -1}, "b_r": {**NM, "s": -1, "rad": -1},
        "S_w": {"m": 2}, "rho_air": {"kg": 1, "m": -3}, "l_w": M, "h_w": M,
        "vx0": M_S, "steer_max": RAD, "steer_rate_max": RAD_S, "internal_step": S,
        "wind_t0": S, "wind_v0": M_S, "wind_amp": M_S, "wind_freq": HZ,
        "bank_t0": S, "bank_mean": RAD, "bank_std": RAD, "bank_rate": HZ,
        "driver_t0": S, "driver_peak": RAD, "driver_duration": S, "noise_sample_time": S,
    },
    "RolloverController": {
        "roll_rate_meas": RAD_S, "roll_angle_meas": RAD, "yaw_rate_meas": RAD_S,
        "lateral_acceleration_meas": M_S2, "Y_meas": M, "heading_meas": RAD, "vx": M_S,
        "delta_f_driver": RAD, "Y_ref": M,
        "delta_f_cmd": RAD, "delta_r_cmd": RAD, "brake_torque_rl_cmd": NM,
        "brake_torque_rr_cmd": NM, "wind_force_est": N, "bank_angle_est": RAD,
        "bank_accel_est": RAD_S2, "solve_time": S,
        "Ts": S, "qf_wind_tau": S, "qf_bank_tau": S, "qf_pb_tau": S,
        "front_steer_max": RAD, "front_steer_rate_max": RAD_S, "rear_steer_max": RAD,
        "rear_steer_rate_max": RAD_S, "brake_torque_max": NM,
        "brake_torque_rate_max": {**NM, "s": -3},
        "m_s": KG, "I_xx": KGM2, "h": M, "t_w": M, "C_f": {**N, "rad": -1},
        "k_f": {**NM, "rad": -1},
    },
}
# Real variables that are dimensionless by nature (a unit is optional for them): LTR, friction
# and aerodynamic coefficients, cost weights, filter gains, slack weights. Every other Real
# variable must carry a unit.
DIMENSIONLESS = re.compile(
    r"^LTR|^mu$|^C_y$|^Cx_norm$|^f_roll$|^ltr_limit$|weight|^lqc_|_gain$|slack|^obs_pole"
    r"|^noise_power")

# Defaults: the paper's Tables 1-3 and the README's interface (the truck's own defaults are declared
# once, truck-params/src/lib.rs, and compared between the two FMUs below).
PLANT_DEFAULTS = {
    "vx0": 55 / 3.6, "speed_hold": True, "steer_max": math.radians(30),
    "steer_rate_max": math.radians(30), "internal_step": 0.001,
    "wind_profile": 0, "bank_profile": 0, "driver_profile": 0,
}
CTRL_DEFAULTS = {
    "controller": 2, "actuation": 1, "drc": True, "mpc_disturbance": 1,
    # Table 2's numbers, except where the shipped defaults depart from them (docs/results.md, "How
    # the defaults were chosen": Hc 9 -> 4, ltr_limit 1 -> 0.7, lqc_R 2 -> 100; the paper's values
    # are the rows LQC_paper / MPC_paper, python/truckroll/scenarios.py PAPER_PARAMS)
    "Ts": 0.05, "Hp": 20, "Hc": 4, "mpc_weight_ltr": 4.5, "mpc_weight_roll": 2.5,
    "mpc_weight_du": 0.1, "ltr_limit": 0.7, "lqc_R": 100, "lqc_Q1": 10, "lqc_Q2": 5,
    "obs_model": 2, "obs_gain": 1, "obs_roll_rate_bias": True, "driver_forecast_tau": 0.25,
    "monitor": True, "activation_speed_on": 8.0, "activation_speed_off": 6.0, "lateral_error_max": 1.5,
    "front_steer_max": math.radians(20), "qf_wind_gain": 1.1, "qf_wind_tau": 0.02,
    "qf_bank_gain": 0.0, "qf_pb_gain": 0.0,
    "obs_pole_re_1": -18, "obs_pole_re_2": -15, "obs_pole_re_3": -13,
}
CTRL_POLE_IM = {"obs_pole_im_1": 6, "obs_pole_im_2": 5, "obs_pole_im_3": 4}

# ---------------------------------------------------------------------------------------------


def _path(fmu_paths, name) -> Path:
    return fmu_paths[name]


def _xml(path: Path) -> ET.Element:
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def _variables(root: ET.Element) -> dict[str, tuple[ET.Element, ET.Element]]:
    """name -> (ScalarVariable element, its type element)."""
    out = {}
    for sv in root.find("ModelVariables"):
        out[sv.get("name")] = (sv, sv[0])
    return out


def _dimension(unit: ET.Element) -> dict[str, int]:
    base = unit.find("BaseUnit")
    if base is None:
        return {}
    dims = {}
    for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
        v = int(base.get(k, "0"))
        if v:
            dims[k] = v
    return dims


def _units(root: ET.Element) -> dict[str, ET.Element]:
    ud = root.find("UnitDefinitions")
    return {} if ud is None else {u.get("name"): u for u in ud}


def _start(typ: ET.Element):
    s = typ.get("start")
    if s is None:
        return None
    if typ.tag == "Boolean":
        return s in ("true", "1")
    if typ.tag in ("Integer", "Enumeration"):
        return int(s)
    return float(s)


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_validate_fmu_reports_no_problems(fmu_paths, name):
    problems = validate_fmu(str(_path(fmu_paths, name)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_reads_model_description(fmu_paths, name):
    md = read_model_description(str(_path(fmu_paths, name)), validate=True)
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == name
    assert md.modelExchange is None, "the product's scope: Co-Simulation FMUs"
    assert md.guid and md.guid.strip() == md.guid
    assert len(md.modelVariables) > 10


def test_guids_differ(fmu_paths):
    g = [read_model_description(str(p)).guid for p in fmu_paths.values()]
    assert g[0] != g[1]


@pytest.mark.parametrize("name", FMUS)
def test_archive_layout(fmu_paths, name):
    with zipfile.ZipFile(_path(fmu_paths, name)) as z:
        names = set(z.namelist())
        assert z.testzip() is None, "corrupt member in the archive"
    assert "modelDescription.xml" in names
    assert f"binaries/linux64/{name}.so" in names, sorted(names)


@pytest.mark.parametrize("name", FMUS)
def test_capability_flags(fmu_paths, name):
    cs = _xml(_path(fmu_paths, name)).find("CoSimulation")
    assert cs is not None
    assert cs.get("modelIdentifier") == name
    for flag in ("canHandleVariableCommunicationStepSize", "canGetAndSetFMUstate",
                 "canSerializeFMUstate", "canNotUseMemoryManagementFunctions"):
        assert cs.get(flag) == "true", f"{flag}={cs.get(flag)!r}"
    # Many instances per process (the FMI requirements).
    assert cs.get("canBeInstantiatedOnlyOncePerProcess", "false") == "false"


@pytest.mark.parametrize("name", FMUS)
def test_log_categories_declared(fmu_paths, name):
    cats = _xml(_path(fmu_paths, name)).find("LogCategories")
    assert cats is not None and len(cats) > 0
    assert all(c.get("name") for c in cats)
    assert all(c.get("description") for c in cats)


@pytest.mark.parametrize("name", FMUS)
def test_every_variable_has_a_description(fmu_paths, name):
    missing = [n for n, (sv, _) in _variables(_xml(_path(fmu_paths, name))).items()
               if not (sv.get("description") or "").strip()]
    assert missing == []


@pytest.mark.parametrize("name", FMUS)
def test_contract_names_causality_and_type(fmu_paths, name):
    vars_ = _variables(_xml(_path(fmu_paths, name)))
    errors = []
    type_ok = {"R": {"Real"}, "I": {"Integer", "Enumeration"}, "B": {"Boolean"}}
    for causality, names in CONTRACT[name].items():
        for n, t in names.items():
            if n not in vars_:
                errors.append(f"missing {causality} {n}")
                continue
            sv, typ = vars_[n]
            if sv.get("causality", "local") != causality:
                errors.append(f"{n}: causality {sv.get('causality')} (want {causality})")
            if typ.tag not in type_ok[t]:
                errors.append(f"{n}: type {typ.tag} (want {type_ok[t]})")
    assert errors == [], "\n".join(errors)


@pytest.mark.parametrize("name", FMUS)
def test_every_physical_real_has_a_defined_unit(fmu_paths, name):
    root = _xml(_path(fmu_paths, name))
    units = _units(root)
    errors = []
    for n, (sv, typ) in _variables(root).items():
        if typ.tag != "Real":
            continue
        unit = typ.get("unit")
        dimensionless = DIMENSIONLESS.search(n) is not None
        if unit is None:
            if not dimensionless:
                errors.append(f"{n}: no unit")
            continue
        if unit not in units:
            errors.append(f"{n}: unit {unit!r} not in <UnitDefinitions>")
            continue
        du = typ.get("displayUnit")
        if du is not None:
            shown = {d.get("name") for d in units[unit].findall("DisplayUnit")}
            if du not in shown:
                errors.append(f"{n}: displayUnit {du!r} not declared under unit {unit!r}")
    assert errors == [], "\n".join(errors)


@pytest.mark.parametrize("name", FMUS)
def test_units_have_the_right_si_dimensions(fmu_paths, name):
    root = _xml(_path(fmu_paths, name))
    units = _units(root)
    vars_ = _variables(root)
    errors = []
    for n, want in EXPECTED_DIMENSIONS[name].items():
        if n not in vars_:
            errors.append(f"{n}: missing")
            continue
        unit = vars_[n][1].get("unit")
        if unit not in units:
            errors.append(f"{n}: unit {unit!r} undefined")
            continue
        got = _dimension(units[unit])
        if got != want:
            errors.append(f"{n}: unit {unit!r} has dimensions {got}, want {want}")
    assert errors == [], "\n".join(errors)


@pytest.mark.parametrize("name", FMUS)
def test_degree_display_units_are_exact(fmu_paths, name):
    """A displayUnit "deg" of a rad unit converts with factor 180/pi (FMI: display = f*x + o)."""
    for unit in _units(_xml(_path(fmu_paths, name))).values():
        for d in unit.findall("DisplayUnit"):
            if d.get("name") in ("deg", "deg/s", "deg/s2"):
                assert _dimension(unit).get("rad") == 1, unit.get("name")
                assert float(d.get("factor", "1")) == pytest.approx(180 / math.pi, rel=1e-12)
                assert float(d.get("offset", "0")) == 0


@pytest.mark.parametrize("name", FMUS)
def test_parameters_have_bounds_holding_their_start(fmu_paths, name):
    errors = []
    for n, (sv, typ) in _variables(_xml(_path(fmu_paths, name))).items():
        if sv.get("causality") != "parameter" or typ.tag not in ("Real", "Integer"):
            continue
        lo, hi, start = typ.get("min"), typ.get("max"), _start(typ)
        if typ.tag == "Real" and (lo is None or hi is None):
            errors.append(f"{n}: min/max missing")
        if start is None:
            errors.append(f"{n}: parameter without start")
            continue
        if lo is not None and start < float(lo):
            errors.append(f"{n}: start {start} < min {lo}")
        if hi is not None and start > float(hi):
            errors.append(f"{n}: start {start} > max {hi}")
        if typ.tag == "Real" and not math.isfinite(start):
            errors.append(f"{n}: start {start}")
    assert errors == [], "\n".join(errors)


@pytest.mark.parametrize("name,defaults", [("TruckPlant", PLANT_DEFAULTS),
                                           ("RolloverController", CTRL_DEFAULTS)])
def test_documented_defaults(fmu_paths, name, defaults):
    vars_ = _variables(_xml(_path(fmu_paths, name)))
    errors = []
    for n, want in defaults.items():
        if n not in vars_:
            errors.append(f"{n}: missing")
            continue
        got = _start(vars_[n][1])
        if got is None or not math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-12):
            errors.append(f"{n}: start {got}, want {want}")
    if name == "RolloverController":
        for n, want in CTRL_POLE_IM.items():
            got = _start(vars_[n][1]) if n in vars_ else None
            if got is None or abs(got) != want:
                errors.append(f"{n}: start {got}, want +-{want}")
    assert errors == [], "\n".join(errors)


def _shared_parameters(fmu_paths) -> list[str]:
    """The parameters both FMUs declare (the controller's internal model of the truck)."""
    p = _variables(_xml(fmu_paths["TruckPlant"]))
    c = _variables(_xml(fmu_paths["RolloverController"]))
    return sorted(n for n in p.keys() & c.keys()
                  if p[n][0].get("causality") == c[n][0].get("causality") == "parameter")


def test_the_shared_truck_parameters_agree(fmu_paths):
    """Every parameter both FMUs declare means the same in both: the same type, start, bounds, unit
    and description (each is the truck's, declared once), so a value one FMU accepts the other
    accepts too."""
    p = _variables(_xml(fmu_paths["TruckPlant"]))
    c = _variables(_xml(fmu_paths["RolloverController"]))
    shared = _shared_parameters(fmu_paths)
    # the internal model's vehicle (fmu-controller/src/vehicle.rs) is shared, the plant's
    # actuators (steer_max) are not the controller's command limits (front_steer_max)
    assert {"m_s", "I_xx", "C_f", "k_f", "h_w"} <= set(shared), shared
    assert "steer_max" not in c and "steer_rate_max" not in c
    diffs = []
    for n in shared:
        (ps, pt), (cs, ct) = p[n], c[n]
        if pt.tag != ct.tag:
            diffs.append(f"{n}: type {pt.tag} vs {ct.tag}")
        for attr in ("start", "min", "max", "unit", "displayUnit"):
            if pt.get(attr) != ct.get(attr):
                diffs.append(f"{n}: {attr} plant {pt.get(attr)!r}, controller {ct.get(attr)!r}")
        if ps.get("description") != cs.get("description"):
            diffs.append(f"{n}: descriptions differ")
    assert diffs == [], "\n".join(diffs)


def test_the_controller_declares_no_plant_only_truck_parameter(fmu_paths):
    """The controller's internal model has no tyre roll, friction, wheel spin or aerodynamic
    coefficients (the observer estimates the wind force): it declares none of those truck
    parameters, which would do nothing there."""
    c = _variables(_xml(fmu_paths["RolloverController"]))
    for n in ("k_tf", "k_tr", "mu", "J_w", "C_y", "S_w", "rho_air"):
        assert n not in c, n


@pytest.mark.parametrize("name", FMUS)
def test_model_structure_lists_every_output(fmu_paths, name):
    root = _xml(_path(fmu_paths, name))
    svs = list(root.find("ModelVariables"))
    outputs = {i + 1 for i, sv in enumerate(svs) if sv.get("causality") == "output"}
    listed = {int(u.get("index")) for u in root.find("ModelStructure").find("Outputs")}
    assert listed == outputs
