"""The controller fit (tests/fit, docs/fit.md) against independent oracles.

- Its model: the controller's own continuous model, as the Rust side dumps it (`dob_dump`).
- The identification model (fit.truck_model): in the limit of rigid tyres without relaxation it is the
  controller's model; its simulation equals a plain state recursion with expm-discretized matrices.
- Identification: LinearTruck (tests/linear-truck, a truck with tyre relaxation, i.e. another structure
  than the controller's model) declares its parameters under the controller's names; the fit must find
  them (the truth is the FMU's declared values, not anything the fit computed).
- Bad input: an FMU without the plant's names, a truck that lifts a wheel, a fit that cannot converge:
  each a FitInputError with its reason, and the output directory untouched.
The long campaign (TruckPlant with changed parameters, S1-S3 closed loop) runs with FIT_LONG=1.
"""

from __future__ import annotations

import os
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from truckroll.fit import experiments, lsq, model, params, ssv, truck_model
from truckroll.fit.experiments import FitInputError
from truckroll.fit.run import fit_truck
from truckroll import cosim

REPO = Path(__file__).resolve().parents[1]
TEST_FMU_DIR = REPO / "target" / "fmu-test"
RIGID = {"sigma_f": 0.01, "sigma_r": 0.01}
LIMIT = {"c_tf": 1e-11, "c_tr": 1e-11, "sigma_f": 1e-4, "sigma_r": 1e-4}


@pytest.fixture(scope="session")
def linear_truck() -> Path:
    """target/fmu-test/LinearTruck.fmu, built and packaged once per session."""
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "linear-truck"], cwd=REPO, check=True)
    subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "linear-truck", "--bin", "package_linear_truck",
                    "--", str(TEST_FMU_DIR)], cwd=REPO, check=True, capture_output=True)
    return TEST_FMU_DIR / "LinearTruck.fmu"


def _ssv(tmp_path, values: dict) -> Path:
    p = tmp_path / "truck.ssv"
    p.write_bytes(ssv.ssv_bytes(values, "truck"))
    return p


def test_model_equals_the_controllers_dump(controller_fmu, controller_dump):
    """The fit's A and the wind column of B equal the observer model the controller builds (55 km/h)."""
    d = cosim.fmu_defaults(controller_fmu)
    A, B, _, _ = model.continuous({n: float(d[n]) for n in params.MODEL_PARAMS}, 55.0 / 3.6)
    Aa = np.array(controller_dump("dob_dump")["paper"]["design"]["continuous"]["A"])
    assert np.max(np.abs(Aa[:4, :4] - A)) < 1e-10 * np.max(np.abs(A))
    assert np.max(np.abs(Aa[:4, 4] - 1e3 * B[:, 4])) < 1e-10 * np.max(np.abs(1e3 * B[:, 4]))


def _defaults(controller_fmu) -> dict:
    d = cosim.fmu_defaults(controller_fmu)
    return {n: float(d[n]) for n in params.MODEL_PARAMS}


def _inputs(n=1201) -> np.ndarray:
    k = np.arange(n)
    u = np.zeros((n, 5))
    u[:, 0] = 0.01 * np.sin(0.05 * k)
    u[:, 2] = 1000 * np.cos(0.03 * k)
    u[:, 4] = 1e4 * (k > 300)
    return u


def test_identification_model_tends_to_the_controllers(controller_fmu):
    """Rigid tyres (compliance 1e-11 rad/(N m)) and 0.1 mm relaxation: the same responses as the
    controller's model to 1e-4 of each channel's range."""
    p, u = _defaults(controller_fmu), _inputs()
    y0 = model.simulate(p, 15.3, u, 0.01)
    y1 = model.simulate(p, 15.3, u, 0.01, LIMIT)
    assert np.all(np.max(np.abs(y1 - y0), axis=0) < 1e-4 * np.max(np.abs(y0), axis=0))


def test_identification_model_steady_ltr_with_compliant_tyres(controller_fmu):
    """TruckPlant's tyre roll stiffnesses raise the steady-cornering LTR per steer by 5.3 % in its own
    quasi-static statics (fmu-plant/src/params.rs, k_tf); the identification model gives the same."""
    p = _defaults(controller_fmu)
    e = {"c_tf": 1 / 2060e3, "c_tr": 1 / 3337e3, "sigma_f": 1e-4, "sigma_r": 1e-4}
    g = []
    for nz in (LIMIT, e):
        A, B, C, D = truck_model.continuous(p, 55 / 3.6, nz)
        g.append((C @ np.linalg.solve(-A, B) + D)[4, 0])
    assert g[1] / g[0] - 1 == pytest.approx(0.053, abs=0.002)


@pytest.mark.parametrize("nuisance", [None, {"c_tf": 5e-7, "c_tr": 3e-7, "sigma_f": 0.3, "sigma_r": 0.5}])
def test_modal_simulation_equals_the_state_recursion(controller_fmu, nuisance):
    """simulate (modal, lfilter) against x_k = A_d x_{k-1} + B_d u_{k-1}, y_k = C x_k + D u_{k-1} with
    A_d, B_d from expm of the block matrix."""
    p, u = _defaults(controller_fmu), _inputs()
    y = model.simulate(p, 15.3, u, 0.01, nuisance)
    A, B, C, D = truck_model.continuous(p, 15.3, nuisance) if nuisance else model.continuous(p, 15.3)
    Ad, Bd = model.discrete(A, B, 0.01)
    x, ys = np.zeros(A.shape[0]), [C @ np.zeros(A.shape[0])]
    for k in range(1, u.shape[0]):
        x = Ad @ x + Bd @ u[k - 1]
        ys.append(C @ x + D @ u[k - 1])
    ys = np.array(ys)
    assert np.all(np.max(np.abs(y - ys), axis=0) < 1e-9 * np.max(np.abs(ys), axis=0))


def test_ssv_round_trip(tmp_path):
    vals = {"m_s": 12487.0, "C_f": 0.1 + 0.2, "h": 1.15}
    p = tmp_path / "a.ssv"
    p.write_bytes(ssv.ssv_bytes(vals, "x"))
    assert ssv.read_ssv(p) == vals


def test_fit_recovers_a_truck_with_tyre_relaxation(linear_truck, controller_fmu, tmp_path):
    """One seed, one speed: every fitted quantity within 3 % of LinearTruck's declared value (m_s
    within 3 % in total mass: the fit keeps the default m_u/m_s), its relaxation lengths too, and the
    package and the SSV written."""
    out = tmp_path / "out"
    s = fit_truck(linear_truck, controller_fmu, out, None, workers=0, seeds=(1,),
                  speeds_kmh=(55.0,), do_check=False, log=lambda *_: None)
    truth = params.derived({**cosim.fmu_defaults(linear_truck)})
    d = cosim.fmu_defaults(controller_fmu)
    for n, f in s["fitted"].items():
        if n == "m_s":
            mu_ratio = (d["m_uf"] + d["m_ur"]) / d["m_s"]
            got, want = f["value"] * (1 + mu_ratio), truth["m_s"] + truth["m_uf"] + truth["m_ur"]
        else:
            got, want = f["value"], truth[n]
        assert abs(got / want - 1) < 0.03, (n, got, want)
    assert s["residual_rms"] < 0.02
    lt = cosim.fmu_defaults(linear_truck)
    for n in ("sigma_f", "sigma_r"):
        assert abs(s["nuisance"][n] / lt[n] - 1) < 0.03, (n, s["nuisance"][n])
    fitted = ssv.read_ssv(out / "RolloverController_fitted.ssv")
    assert fitted == pytest.approx(s["controller_params"], rel=1e-15)
    with zipfile.ZipFile(out / "FittedLoop.ssp") as z:
        assert {"SystemStructure.ssd", "resources/LinearTruck.fmu", "resources/RolloverController.fmu"} <= set(
            z.namelist())


def test_fitted_loop_ssp_runs_with_fmpy(linear_truck, controller_fmu, tmp_path):
    """The SSP of the fitted loop runs in fmpy with the fitted parameters bound (1 s)."""
    from truckroll import ssp as study_ssp

    out = tmp_path / "out"
    fit_truck(linear_truck, controller_fmu, out, _ssv(tmp_path, RIGID), workers=0, seeds=(1,), speeds_kmh=(55.0,),
              do_check=False, log=lambda *_: None)
    ps = study_ssp.parameter_set(out / "FittedLoop.ssp")
    bound = {p.name: float(p.value) for p in ps.parameters if p.name.startswith("controller.C_f")}
    assert bound["controller.C_f"] == pytest.approx(ssv.read_ssv(out / "RolloverController_fitted.ssv")["C_f"])
    res = study_ssp.simulate(out / "FittedLoop.ssp", stop_time=1.0)
    assert np.all(np.isfinite(res["plant.LTR"]))


def test_missing_interface_names_fail_clearly(controller_fmu, tmp_path):
    """The controller FMU is no truck: the message names the missing plant inputs/outputs."""
    out = tmp_path / "out"
    with pytest.raises(FitInputError, match="delta_f .input.*roll_rate_meas .output."):
        fit_truck(controller_fmu, controller_fmu, out, workers=0, log=lambda *_: None)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_wheel_lift_during_an_experiment_fails_clearly(linear_truck, controller_fmu, tmp_path):
    """An excitation five times the safe one lifts the truck in the steer run: WheelLift, nothing written."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep").write_text("old")
    soft = _ssv(tmp_path, RIGID)
    with pytest.raises(experiments.WheelLift, match="lifted a wheel in identification run steer"):
        fit_truck(linear_truck, controller_fmu, out, soft, workers=0, seeds=(1,), speeds_kmh=(55.0,),
                  do_check=False, amplitude_scale=5.0, log=lambda *_: None)
    assert [p.name for p in out.iterdir()] == ["keep"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "truck.ssv"]


def test_a_fit_that_cannot_converge_fails_clearly(linear_truck, controller_fmu):
    """A truck ten times as stiff in roll as any start the search allows: a quantity ends at its
    bound (or the residual stays large), FitNotConverged says which."""
    caps = experiments.check_interface({"delta_f": "input", **{n: "output" for n in experiments.REQUIRED_OUTPUTS}})
    d = cosim.fmu_defaults(controller_fmu)
    base = {n: float(d[n]) for n in params.MODEL_PARAMS}
    exp = experiments.design(caps, (1,), (55.0,), base, 55.0 / 3.6)
    recs = [experiments.run(linear_truck, e, {**RIGID, "k_f": 3e6, "k_r": 3e6, "b_f": 2e6, "b_r": 2e6}, caps)
            for e in exp]
    with pytest.raises(lsq.FitNotConverged, match="bound of its search range|does not explain"):
        lsq.fit(recs, {**base, "k_f": 38e3, "k_r": 68e3}, has_ltr=False)


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("FIT_LONG"), reason="the long fit campaign: FIT_LONG=1")
def test_changed_truck_plant_campaign(plant_fmu, controller_fmu, tmp_path):
    """Must-show (a): TruckPlant with mass +30 %, CG height +15 %, cornering stiffness -20 %, roll stiffness
    +25 % (tests/data/truck_changed.ssv): the steer- and brake-identified quantities within 10 % of the
    plant's values, and S1-S3 with the fitted parameters within 10 % of the true-parameter loop's peak
    |LTR|, no wheel lift."""
    from truckroll.fit.__main__ import truth_of

    pp_file = REPO / "tests" / "data" / "truck_changed.ssv"
    truth = truth_of(plant_fmu, ssv.read_ssv(pp_file))
    s = fit_truck(plant_fmu, controller_fmu, tmp_path / "out", pp_file, truth=truth, workers=2,
                  log=lambda *_: None)
    for n, f in s["fitted"].items():
        assert abs(f["value"] / f["truth"] - 1) < 0.10, (n, f)
    pv = {**cosim.fmu_defaults(plant_fmu), **ssv.read_ssv(pp_file)}
    for n, k in (("c_tf", "k_tf"), ("c_tr", "k_tr")):  # the tyre roll compliances, nuisances of the fit
        assert abs(s["nuisance"][n] * pv[k] - 1) < 0.10, (n, s["nuisance"][n])
    for key, m in s["check"].items():
        if key.endswith("/fitted"):
            t = s["check"][key.replace("/fitted", "/true")]
            assert not m["lifted"], key
            assert abs(m["peak_abs_ltr"] / t["peak_abs_ltr"] - 1) < 0.10, (key, m, t)


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("FIT_LONG"), reason="the long fit campaign: FIT_LONG=1")
def test_linear_truck_s1_offset_removed(linear_truck, controller_fmu, tmp_path):
    """Must-show (b): on LinearTruck the default parameters leave a steady LTR in S1 (last 3 s) that the
    fitted ones remove: |steady LTR| fitted <= 0.01, default >= 0.05, for LQC and MPC."""
    from truckroll.fit.__main__ import truth_of

    s = fit_truck(linear_truck, controller_fmu, tmp_path / "out", None, truth=truth_of(linear_truck, {}),
                  workers=2, log=lambda *_: None)
    for row in ("LQC", "MPC"):
        assert abs(s["check"][f"S1/{row}/default"]["steady_ltr"]) >= 0.05
        assert abs(s["check"][f"S1/{row}/fitted"]["steady_ltr"]) <= 0.01
