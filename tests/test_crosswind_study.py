"""The crosswind study (truckroll.crosswind, python -m truckroll.study) on a tiny grid.

- A LocalCluster (2 worker processes) gives exactly the serial numbers, and each worker unzips the
  FMUs once.
- What we observe for the uncontrolled truck: its critical crosswind speed RISES with vehicle speed
  (full study: about 182 km/h at 40 km/h to 245 km/h at 90 km/h), although the side force
  F_w = 1/2 rho C_y S (v_x^2 + v_w^2) s(beta) is larger at the higher speed for the same v_w. The
  reason is the free truck's downwind turn: the pressure centre ahead of the CG yaws it downwind,
  and in the steady state of the linear single-track model (no steer) the lateral acceleration per
  unit wind force, m a_y / F_w, grows with v_x (0.23 at 40 km/h, 1.08 at 90 km/h with the default
  truck). The centrifugal load transfer of that turn (d'Alembert force m a_y at the CG, towards the
  upwind side) cancels part of the wind's roll moment (F_w at h_w), so less of the force is left to
  unload the upwind wheels. The tests check the ordering on the grid and the mechanism against that
  linear model.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from dataclasses import asdict

import numpy as np
import pytest

from truckroll import cosim
from truckroll.scenarios import CONTROLLER_BY_NAME, KMH, SCENARIOS
from truckroll import crosswind as cw

SPEEDS = (40.0, 90.0)
CONTROLLERS = ("OFF", "MPC")
#: coarse: 300 km/h / 2^4 = 18.75 km/h after 4 halvings, 5 runs per point; lifts come within 1 s
#: of the step at 2 s, so 6 s is enough on this grid
TINY = dict(lo_kmh=0.0, hi_kmh=300.0, tol_kmh=20.0, t_end=6.0)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, plant_fmu, controller_fmu):
    """A snapshot of both FMUs, so serial and parallel runs use the same files even if the
    packaged ones are rebuilt meanwhile."""
    d = tmp_path_factory.mktemp("fmus")
    return shutil.copy2(plant_fmu, d / "TruckPlant.fmu"), shutil.copy2(controller_fmu, d / "RolloverController.fmu")


@pytest.fixture(scope="module")
def serial(fmus):
    return cw.run_serial(*fmus, cw.grid(SPEEDS, CONTROLLERS), **TINY)


def _comparable(r: cw.PointResult) -> dict:
    d = asdict(r)
    d.pop("wall_s")
    d.pop("pid")
    return d


def test_local_cluster_equals_serial(fmus, serial):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            parallel = cw.run_dask(client, *fmus, cw.grid(SPEEDS, CONTROLLERS), **TINY)
            extracted = cw.extracted_per_worker(client)
            worker_pids = set(client.run(os.getpid).values())
            released = cw.release_worker_fmus(client)
    assert len(parallel) == len(serial) == len(SPEEDS) * len(CONTROLLERS)
    for a, b in zip(serial, parallel):
        assert _comparable(a) == _comparable(b)  # exact, every run of every bisection
    assert {r.pid for r in parallel} <= worker_pids and os.getpid() not in worker_pids
    # each worker unzipped at most the two FMUs, once, however many runs it did
    assert len(extracted) == 2 and all(n <= 2 for n in extracted.values()), extracted
    assert released == extracted


def test_bisection_is_consistent(serial):
    assert all(r.status == "ok" for r in serial if r.controller == "OFF")
    for r in serial:
        if r.status == "no_lift_in_bracket":
            # the controlled truck held the whole bracket: one run, at its top, without a lift
            assert r.controller != "OFF" and r.v_crit_kmh is None, r
            assert [(x.v_w_kmh, x.lifted) for x in r.runs] == [(TINY["hi_kmh"], False)], r
            continue
        assert r.status == "ok", r
        assert r.hi_kmh - r.lo_kmh <= TINY["tol_kmh"]
        assert r.v_crit_kmh == r.hi_kmh
        lifted = {x.v_w_kmh for x in r.runs if x.lifted}
        quiet = {x.v_w_kmh for x in r.runs if not x.lifted}
        assert r.hi_kmh in lifted and (r.lo_kmh == 0.0 or r.lo_kmh in quiet)
        assert max(quiet, default=0.0) < min(lifted)
        for x in r.runs:
            assert x.lifted == x.lift_flag_seen  # criterion "lift": the flag itself
            assert np.isfinite(x.peak_abs_ltr)


def test_off_critical_speed_rises_with_vehicle_speed(serial):
    """Observed (module docstring): the brackets at 40 and 90 km/h are disjoint, 90 km/h higher."""
    off = {r.vx_kmh: r for r in serial if r.controller == "OFF"}
    assert off[90.0].lo_kmh >= off[40.0].hi_kmh, (off[40.0], off[90.0])


def _single_track_ay_per_force(p: dict, vx: float) -> float:
    """m a_y / F_w in the steady state of the linear single-track model, no steer, side force F_w
    at l_w ahead of the CG: lateral m v_x r = F_yf + F_yr + F_w, yaw 0 = l_f F_yf - l_r F_yr + l_w F_w,
    F_yf = -C_f (beta + l_f r / v_x), F_yr = -C_r (beta - l_r r / v_x); a_y = v_x r."""
    m = p["m_s"] + p["m_uf"] + p["m_ur"]
    lf, lr, cf, cr, lw = p["l_f"], p["l_r"], p["C_f"], p["C_r"], p["l_w"]
    a = np.array(
        [
            [-(cf + cr), -(cf * lf - cr * lr) / vx - m * vx],
            [-(cf * lf - cr * lr), -(cf * lf**2 + cr * lr**2) / vx],
        ]
    )
    _, r = np.linalg.solve(a, np.array([-1.0, -lw]))
    return m * vx * r


def test_downwind_turn_grows_with_speed(fmus):
    """The mechanism: same (small) wind at 40 and 90 km/h, OFF. The plant's steady m a_y / F_w
    matches the linear single-track model (measured within 2.3 % at 40 km/h and 0.3 % at 90 km/h;
    bound 5 %: the linear model has no roll, no load sensitivity and linear tyres), F_w is larger at
    90 km/h, and the steady |LTR| is smaller there."""
    plant, ctrl = fmus
    p = cosim.fmu_defaults(plant)
    m = p["m_s"] + p["m_uf"] + p["m_ur"]
    out = {}
    for vx_kmh in SPEEDS:
        r = cosim.run_closed_loop(
            plant,
            ctrl,
            SCENARIOS["S1"],
            CONTROLLER_BY_NAME["OFF"],
            t_end=10.0,
            plant_params={"vx0": vx_kmh * KMH, "wind_v0": 60.0 * KMH},
        )
        w = r["time"] >= 8.0
        ratio = float(np.mean(m * r["lateral_acceleration"][w] / r["wind_force"][w]))
        want = _single_track_ay_per_force(p, vx_kmh * KMH)
        assert ratio == pytest.approx(want, rel=0.05), (vx_kmh, ratio, want)
        out[vx_kmh] = (float(np.mean(r["wind_force"][w])), ratio, float(np.mean(np.abs(r["LTR"][w]))))
    (f40, k40, l40), (f90, k90, l90) = out[40.0], out[90.0]
    assert f90 > f40 and k90 > 2.0 * k40 and l90 < l40, out


def test_cli_writes_outputs(tmp_path, fmus, repo_root, serial):
    """The script, serially, on one point of the grid: the same number as in-process, and the
    CSV, JSON and PNG written."""
    cmd = [sys.executable, "-m", "truckroll.study", "--serial", "--speeds", "40"]
    cmd += ["--controllers", "OFF", "--criterion", "lift", "--plant", str(fmus[0]), "--controller-fmu", str(fmus[1])]
    cmd += ["--lo", "0", "--hi", "300", "--tol", "20", "--t-end", "6", "--out-dir", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=repo_root)
    assert proc.returncode == 0, proc.stderr
    want = next(r for r in serial if r.controller == "OFF" and r.vx_kmh == 40.0)
    with open(tmp_path / "crosswind_study.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1 and float(rows[0]["v_crit_kmh"]) == want.v_crit_kmh
    doc = json.loads((tmp_path / "crosswind_study.json").read_text())
    assert doc["points"][0]["v_crit_kmh"] == want.v_crit_kmh and len(doc["points"][0]["runs"]) == want.n_runs
    assert (tmp_path / "crosswind_study.png").stat().st_size > 10_000
    assert f"{want.v_crit_kmh:.2f}" in proc.stdout


def _record_from_full_run(run, criterion: str) -> cw.RunRecord:
    """The oracle for one run: a full-horizon log (no early stop), cut where the criterion is first
    met, as the study defines a run (module docstring of truckroll.crosswind)."""
    ltr, lift, t = run["LTR"], run["wheel_lift"], run["time"]
    met = (lift != 0) if criterion == "lift" else (np.abs(ltr) >= 1.0)
    hit = np.nonzero(met)[0]
    n = int(hit[0]) if hit.size else len(t) - 1
    return cw.RunRecord(float(run.meta["plant_params"]["wind_v0"] / KMH), bool(hit.size),
                        float(t[n]) if hit.size else None, float(np.max(np.abs(ltr[: n + 1]))),
                        bool(np.any(lift[: n + 1] != 0)))


@pytest.mark.parametrize("controller,v_w", [("OFF", 200.0), ("MPC", 262.5), ("MPC", 120.0)])
def test_shared_run_records_equal_one_full_run_per_criterion(fmus, controller, v_w):
    """critical_points shares runs between the criteria and stops them early; each RunRecord must be
    what a full-horizon run without any stop gives, cut at that criterion (lifting and quiet runs)."""
    plant, ctrl = fmus
    vx = 60.0
    full = cosim.run_closed_loop(
        plant, ctrl, SCENARIOS["S1"], CONTROLLER_BY_NAME[controller], t_end=TINY["t_end"],
        plant_params={"vx0": vx * KMH, "wind_profile": 1, "wind_t0": 2.0, "wind_v0": v_w * KMH}, logging_on=False,
    )
    both = cw.run_criteria(plant, ctrl, vx, v_w, controller, TINY["t_end"], criteria=("ltr", "lift"))
    for k in ("lift", "ltr"):
        want = _record_from_full_run(full, k)
        want.v_w_kmh = v_w
        assert both[k] == want, (k, both[k], want)
        assert cw.run_once(plant, ctrl, vx, v_w, controller, TINY["t_end"], criterion=k) == want


def test_shared_bisections_equal_separate_ones(fmus, serial):
    """One task per (speed, controller) with both criteria gives each criterion's bisection exactly as
    bisecting that criterion alone does (every run of it)."""
    both, _ = cw.critical_points(*fmus, 40.0, "OFF", ("lift", "ltr"), **TINY)
    for p in both:
        alone = cw.critical_point(*fmus, 40.0, "OFF", criterion=p.criterion, **TINY)
        assert _comparable(p) == _comparable(alone)


def test_unreachable_scheduler_is_one_line(tmp_path, fmus):
    """A scheduler address nobody listens on: exit status 2 and one line on stderr, no traceback."""
    import socket

    with socket.socket() as s:  # a free port, closed again: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "truckroll.study", "--scheduler", f"tcp://127.0.0.1:{port}", "--speeds", "40",
           "--controllers", "OFF", "--plant", str(fmus[0]), "--controller-fmu", str(fmus[1]), "--out-dir", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("study: cannot reach the Dask scheduler"), proc.stderr
    assert not list(tmp_path.iterdir())
