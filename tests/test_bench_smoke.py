"""Smoke tests of the benchmark scripts: a short soak (60 s simulated) and the QP-solver comparison on
a small dump. They check that the scripts run end to end and that their own checks hold, and that the
solver comparison's agreement check does fail on a wrong solution.

- python -m truckroll.soak --sim-seconds 60: outputs finite, solve_time < Ts at every sample, no fallback, RSS growth
  after the warm-up within the script's bound (see truckroll/soak.py for the bound).
- qp_trace (4 s of each closed loop: the S1 wind step at 2 s, the S3 lane change) then
  python -m truckroll.bench_qp_solvers: our rebuilt QP reproduces Mpc::solve exactly; quadprog (active set, exact) and
  Clarabel's Python package agree with our first move within 1e-4 of the input range (the script's
  bound, justified there); Clarabel Python runs the same algorithm and version as ours, so it agrees
  far tighter (1e-9 of the range, rounding level). The shipped MPC's certified QPs (no Clarabel
  call) equal quadprog's optimum within 1e-9 of the range (both exact: rounding level).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


def test_soak_short(fmu_paths, tmp_path):
    out = tmp_path / "soak.json"
    p = subprocess.run(
        [sys.executable, "-m", "truckroll.soak", "--sim-seconds", "60", "--quiet", "--json", str(out),
         "--fmu-dir", str(fmu_paths["TruckPlant"].parent)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    res = json.loads(out.read_text())
    s = res["summary"]
    assert res["failures"] == []
    assert s["sim_s"] == 60.0
    # the MPC ran at every sample (60 s / 0.05 s = 1200 solves) and reported its times
    assert s["solve_time_s"]["max"] < 0.05
    assert s["solves_over_ts"] == 0 and s["fallback_steps"] == 0
    assert len(s["rss_curve"]) >= 5
    assert s["rss_peak_growth_after_warmup_mb"] <= 2.0


@pytest.fixture(scope="module")
def small_dump(tmp_path_factory):
    d = tmp_path_factory.mktemp("qp") / "qp.jsonl"
    cmd = ["cargo", "run", "--release", "--quiet", "-p", "rollover-tools", "--bin", "qp_trace", "--",
           "--t-end", "4", "--repeat", "1", "--out", str(d)]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr[-4000:]
    return d


def _run_bench(dump: Path, out: Path):
    return subprocess.run(
        [sys.executable, "-m", "truckroll.bench_qp_solvers", str(dump), "--repeat", "1", "--json", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_qp_solvers_agree_on_small_dump(small_dump, tmp_path):
    for mod in ("osqp", "quadprog", "clarabel"):
        pytest.importorskip(mod)
    out = tmp_path / "summary.json"
    p = _run_bench(small_dump, out)
    assert p.returncode == 0, p.stdout + p.stderr
    summ = json.loads(out.read_text())
    probs = {k: v for k, v in summ.items() if not k.startswith("_")}
    assert set(probs) == {"afs_s1", "afs_s2", "ars_s3"}
    for name, ps in probs.items():
        assert ps["check_du0"] == 0.0, name  # the rebuilt QP is the one Mpc::solve solved
        sol = ps["solvers"]
        assert sol["quadprog"]["n"] == 80 and sol["quadprog"]["fails"] == 0
        assert sol["quadprog"]["max_du0_rel_range"] <= 1e-4, name
        assert sol["Clarabel (Python)"]["fails"] == 0
        assert sol["Clarabel (Python)"]["max_du0_rel_range"] <= 1e-9, name
        assert sol["Rust Clarabel (update+solve)"]["median_us"] > 0
        # the shipped MPC's shortcuts: some QPs certified without Clarabel (the quiet samples before
        # the S1 wind step and the S3 pulse), each equal to quadprog's exact optimum up to rounding;
        # the others solved by Clarabel, within the same bound as Clarabel itself
        cert = ps["certified"]
        assert cert["n"] > 0, name
        assert cert["max_du0_rel_range"] <= 1e-9, name
        assert sol["Rust Mpc::solve, shortcuts"]["fails"] == 0
        assert sol["Rust Mpc::solve, shortcuts"]["max_du0_rel_range"] <= 1e-4, name


def test_qp_solvers_flag_a_wrong_solution(small_dump, tmp_path):
    """Shift our recorded first move by 1 % of the input range in one QP: the comparison must fail."""
    for mod in ("osqp", "quadprog", "clarabel"):
        pytest.importorskip(mod)
    lines = small_dump.read_text().splitlines()
    bad = []
    hit = False
    for line in lines:
        r = json.loads(line)
        if r["kind"] == "problem":
            rng = r["settings"]["u_max"][0] - r["settings"]["u_min"][0]
        elif r["kind"] == "qp" and not hit and r["problem"] == "afs_s1" and r["k"] == 50:
            r["u0"][0] += 0.01 * rng
            hit = True
        bad.append(json.dumps(r))
    assert hit
    dump = tmp_path / "bad.jsonl"
    dump.write_text("\n".join(bad) + "\n")
    p = _run_bench(dump, tmp_path / "s.json")
    assert p.returncode == 1, p.stdout + p.stderr
    assert "DISAGREE: afs_s1 quadprog" in p.stderr
