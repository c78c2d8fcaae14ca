#!/usr/bin/env python3
"""Every benchmark of the project, printed as ONE table (component, metric, median, p99, max, unit).

Rows, in order:
1. Rust, no FMI (the bench bins, `cargo run --release -p ... --bin ...`, their printed numbers parsed):
   - `fmu-plant bench_plant`: plant real-time factor, 15 s S1 at the default 1 ms internal step and a
     0.01 s communication step (median over its runs; p99/max columns: its best/worst run);
   - `rollover-tools bench_controller` (if present): controller do_step on the sample steps (observer +
     Q-filters + MPC/LQC) in a Rust closed loop with the plant, MPC (S1, S2 AFS; S3 ARS+DBC) and LQC, and
     the MPC solve: every sample, the samples certified without Clarabel, those Clarabel solved;
   - `rollover-tools bench_mpc`: the shipped MPC step (certified shortcuts, else Clarabel) and Clarabel
     every step, at the AFS and the ARS+DBC sizes on its fixture loop.
2. Through fmpy, the packaged FMUs in one process (truckroll.soak `run_coupled`: the harness coupling
   with each fmi2DoStep timed): controller doStep on the sample steps for MPC front steer (S1), MPC
   ARS+DBC (S3) and LQC (S1); the reported MPC solve_time; plant doStep and its real-time factor.
3. Closed-loop real-time factor through fmpy: `harness.cosim.run_closed_loop` (S1, MPC and LQC), the
   way the tests and a user run it, `--runs` times. For real-time factors the three columns are the
   median, worst and best run (labelled in the metric).
4. The same MPC QPs solved by OSQP, quadprog and Clarabel's Python package against our Rust Clarabel
   path (`qp_trace` dump + truckroll.bench_qp_solvers), as ratios (solver time / ours: > 1 means ours
   is faster) and their agreement with our first move.

The machine is shared (2 cores, other builds): p99 and max carry preemption; medians are the figures to
compare. Run: python -m truckroll.bench_table [--skip-rust] [--skip-fmpy] [--skip-qp] [--runs 3] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from truckroll.paths import REPO_ROOT

ROOT = REPO_ROOT

NAN = math.nan
Row = tuple  # (component, metric, median, p99, max, unit)


def cargo_run(package: str, binary: str, *args: str, timeout: float = 1800.0) -> str | None:
    """stdout of `cargo run --release -p package --bin binary -- args`, None if the bin does not exist."""
    src = ROOT / package / "src" / "bin" / f"{binary}.rs"
    if not src.exists():
        return None
    cmd = ["cargo", "run", "--release", "--quiet", "-p", package, "--bin", binary, "--", *args]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return p.stdout


_NUM = r"([-+0-9.eE]+|NaN|inf)"


def parse_bench_plant(out: str) -> list[Row]:
    """`... median wall time W s over N runs (min A, max B); real-time factor Fx; ...`"""
    m = re.search(rf"median wall time {_NUM} s over (\d+) runs \(min {_NUM}, max {_NUM}\)", out)
    if not m:
        raise RuntimeError(f"bench_plant output not understood:\n{out}")
    med, lo, hi = float(m.group(1)), float(m.group(3)), float(m.group(4))
    step = re.search(r"internal step ([0-9.e-]+) s", out)
    t_end = 15.0
    note = f"RTF (15 s S1, internal step {step.group(1) if step else '?'} s); p99 col: best run, max col: worst"
    return [("plant (Rust, no FMI)", note, t_end / med, t_end / lo, t_end / hi, "x real time")]


def parse_bench_controller(out: str) -> list[Row]:
    """Blocks `NAME:` followed by `  LABEL  n N  median X us  p99 Y us  max Z us` lines."""
    rows = []
    block = None
    line_re = re.compile(rf"^\s+(.+?)\s+n\s+(\d+)\s+median\s+{_NUM} us\s+p99\s+{_NUM} us\s+max\s+{_NUM} us")
    for line in out.splitlines():
        if line and not line.startswith(" ") and line.rstrip().endswith(":"):
            block = line.rstrip()[:-1]
            continue
        m = line_re.match(line)
        if m and block:
            label = m.group(1)
            what = {
                "sample steps (Ts)": "do_step, sample steps",
                "MPC solve, every sample": "MPC solve, every sample",
                "certified (no Clarabel)": "MPC solve, certified (no Clarabel call)",
                "solved by Clarabel": "MPC solve by Clarabel",
            }.get(label)
            if what is not None:
                rows.append(
                    (f"controller {block} (Rust cosim)", what, float(m.group(3)), float(m.group(4)), float(m.group(5)), "us")
                )
    if not rows:
        raise RuntimeError(f"bench_controller output not understood:\n{out}")
    return rows


def parse_bench_mpc(out: str) -> list[Row]:
    """Blocks `== TITLE: n = .., m = .., ...`; the first variant line of each is the tuned setting."""
    rows = []
    title = None
    dims = ""
    for line in out.splitlines():
        m = re.match(r"== (.+?): n = (\d+), m = (\d+)", line)
        if m:
            title, dims = m.group(1), f"n {m.group(2)}, m {m.group(3)}"
            continue
        m = re.match(rf"^tuned( \(default|, Clarabel every step).*?median\s+{_NUM} us\s+p99\s+{_NUM} us\s+max\s+{_NUM} us.*?iter median\s+{_NUM}", line)
        if m and title:
            what = "shipped (shortcuts, else Clarabel)" if m.group(1).startswith(" (") else "Clarabel every step"
            rows.append(
                (f"MPC QP {title} (Rust fixture loop)", f"{what} ({dims}, {float(m.group(5)):.0f} it median)", float(m.group(2)), float(m.group(3)), float(m.group(4)), "us")
            )
    if not rows:
        raise RuntimeError(f"bench_mpc output not understood:\n{out}")
    return rows


def rust_rows(steps_mpc: int) -> list[Row]:
    rows: list[Row] = []
    out = cargo_run("fmu-plant", "bench_plant")
    if out is not None:
        rows += parse_bench_plant(out)
    out = cargo_run("rollover-tools", "bench_controller")
    if out is not None:
        rows += parse_bench_controller(out)
    else:
        rows.append(("controller (Rust cosim)", "bench_controller bin not present", NAN, NAN, NAN, "-"))
    out = cargo_run("rollover-tools", "bench_mpc", str(steps_mpc))
    if out is not None:
        rows += parse_bench_mpc(out)
    return rows


def fmpy_rows(t_end: float) -> list[Row]:
    """Controller/plant doStep through fmpy, timed per call (soak.run_coupled)."""
    from truckroll import soak

    rows: list[Row] = []
    cases = (("MPC front steer (AFS)", "S1", "MPC"), ("MPC ARS+DBC", "S3", "MPC"), ("LQC (AFS)", "S1", "LQC"))
    plant_steps = []
    plant_rtf = []
    for label, sc, ctrl in cases:
        r = soak.run_coupled(sc, ctrl, t_end)
        plant_rtf.append(t_end / float(np.sum(r.plant_step_s)))
        samp = r.ctrl_step_s[r.sample] * 1e6
        st = r.solve_time[r.sample]
        st = st[np.isfinite(st) & (st > 0)] * 1e6
        rows.append((f"controller {label} (fmpy, {sc})", "fmi2DoStep, sample steps", *soak.stats(samp), "us"))
        if st.size:
            rows.append((f"controller {label} (fmpy, {sc})", "reported solve_time", *soak.stats(st), "us"))
        rows.append((f"controller {label} (fmpy, {sc})", "fmi2DoStep, other steps", *soak.stats(r.ctrl_step_s[~r.sample] * 1e6), "us"))
        plant_steps.append(r.plant_step_s)
    ps = np.concatenate(plant_steps)
    med, p99, mx = soak.stats(ps * 1e6)
    rows.append(("plant (fmpy)", "fmi2DoStep, 0.01 s comm. step", med, p99, mx, "us"))
    rows.append(
        (
            "plant (fmpy)",
            f"RTF = simulated / total doStep time; median/worst/best of the {len(plant_rtf)} runs",
            float(np.median(plant_rtf)),
            min(plant_rtf),
            max(plant_rtf),
            "x real time",
        )
    )
    return rows


def closed_loop_rows(t_end: float, runs: int) -> list[Row]:
    """Closed-loop real-time factor through harness.cosim.run_closed_loop (S1, MPC)."""
    try:
        from truckroll.cosim import default_fmu_dir, run_closed_loop
        from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS
    except ImportError as e:
        return [("closed loop (fmpy, harness)", f"harness not importable: {e}", NAN, NAN, NAN, "-")]
    d = default_fmu_dir()
    rows = []
    for ctrl in ("MPC", "LQC"):
        rtf = []
        for _ in range(runs):
            r = run_closed_loop(d / "TruckPlant.fmu", d / "RolloverController.fmu", SCENARIOS["S1"], CONTROLLER_BY_NAME[ctrl], t_end=t_end, logging_on=False)
            rtf.append(t_end / r.meta["wall_s"])
        rows.append((f"closed loop {ctrl} (fmpy, harness.run_closed_loop, S1)", f"RTF; median/worst/best of {runs} runs", float(np.median(rtf)), min(rtf), max(rtf), "x real time"))
    return rows


def qp_rows(t_end: float, repeat: int) -> tuple[list[Row], dict]:
    from truckroll import bench_qp_solvers as bq

    with tempfile.TemporaryDirectory() as td:
        dump = Path(td) / "qp.jsonl"
        out = cargo_run("rollover-tools", "qp_trace", "--t-end", str(t_end), "--repeat", str(repeat), "--out", str(dump))
        if out is None:
            return [("MPC QP solvers", "qp_trace bin not present", NAN, NAN, NAN, "-")], {}
        probs = bq.load_dump(dump)
    oh = bq.overhead_ns()
    summ = bq.summarize(bq.bench(probs, repeat=repeat), oh)
    rows: list[Row] = []
    ref = "Rust Clarabel (update+solve)"
    for pname, ps in summ.items():
        r0 = ps["solvers"][ref]
        rows.append((f"QP {pname}: ours, Rust Clarabel", f"update+solve, {r0['n']} QPs, {ps['iterations_median']:.0f} it median", r0["median_us"], r0["p99_us"], r0["max_us"], "us"))
        for sname, r in ps["solvers"].items():
            if sname == ref:
                continue
            rows.append(
                (
                    f"QP {pname}: {sname}",
                    f"time / ours (max|du0|/range {r['max_du0_rel_range']:.0e}, {r['fails']} fails)",
                    r["ratio_median"],
                    r["ratio_p99"],
                    r["max_us"] / r0["max_us"],
                    "ratio",
                )
            )
    for k, v in oh.items():
        rows.append(("Python call overhead", f"{k} (1-variable QP)" if k != "empty Python call" else k, v / 1e3, NAN, NAN, "us"))
    return rows, summ


def fmt(v: float) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    a = abs(v)
    if a >= 1000:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    return f"{v:.2f}" if a >= 0.1 else f"{v:.3g}"


def print_table(rows: list[Row], file=sys.stdout) -> None:
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    print(f"{'component':<{w0}}  {'metric':<{w1}}  {'median':>9}  {'p99':>9}  {'max':>9}  unit", file=file)
    print("-" * (w0 + w1 + 48), file=file)
    for c, m, med, p99, mx, unit in rows:
        print(f"{c:<{w0}}  {m:<{w1}}  {fmt(med):>9}  {fmt(p99):>9}  {fmt(mx):>9}  {unit}", file=file)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="all benchmarks in one table")
    ap.add_argument("--skip-rust", action="store_true")
    ap.add_argument("--skip-fmpy", action="store_true")
    ap.add_argument("--skip-qp", action="store_true")
    ap.add_argument("--t-end", type=float, default=15.0, help="simulated seconds per fmpy / QP-trace run")
    ap.add_argument("--runs", type=int, default=3, help="harness closed-loop runs")
    ap.add_argument("--mpc-steps", type=int, default=2000, help="bench_mpc solves per variant")
    ap.add_argument("--repeat", type=int, default=3, help="repeats per QP in the solver comparison")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    rows: list[Row] = []
    extra: dict = {}
    if not a.skip_rust:
        rows += rust_rows(a.mpc_steps)
    if not a.skip_fmpy:
        rows += fmpy_rows(a.t_end)
        rows += closed_loop_rows(a.t_end, a.runs)
    if not a.skip_qp:
        r, extra = qp_rows(a.t_end, a.repeat)
        rows += r
    if not rows:
        print("nothing to run", file=sys.stderr)
        return 1
    print_table(rows)
    if a.json:
        Path(a.json).write_text(json.dumps({"rows": rows, "qp_summary": extra}, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
