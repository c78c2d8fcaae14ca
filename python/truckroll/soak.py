#!/usr/bin/env python3
"""Soak run: one hour of simulated time, closed loop through fmpy with the two packaged FMUs
(target/fmu/TruckPlant.fmu, RolloverController.fmu), S2 disturbances (sine wind on a random bank,
truckroll/scenarios.py), the default controller (MPC, offset-free, AFS), dt = 0.01 s.

Checks, every communication step:
- every plant and controller output is finite;
- the controller never misses its step: no solve fell back (`solver_status` -1) and no sample step's
  fmi2DoStep used Ts or more of CPU time (thread CPU time around the call: what the controller
  computes, without the time the process sat preempted). The reported `solve_time` is wall-clock
  time, so on this shared 2-core machine (load 4 and more from parallel builds) a preemption can push
  it past Ts although the solve took 0.2 ms of CPU; such overruns are counted and reported with the
  CPU time of the same doStep and the process's involuntary context switches, and fail the run only
  with `--strict-wall` (for a dedicated machine).
Memory: the process RSS (VmRSS of /proc/self/status: both FMUs run in this process) is sampled every
simulated `--rss-every` seconds (60 s). After a warm-up (the first sample, at 60 s: the FMUs, fmpy and
the allocator have reached their working set) the growth must stay below `--rss-bound-mb` (default
2 MB) at every later sample. Why 2 MB: the one-hour run has 360 000 communication steps and 72 000 MPC
solves; a leak of 6 bytes per communication step, or 30 bytes per solve, would exceed it, while the
allocator's page-granular noise is tens of kB (measured: +8 kB over the hour). All per-step records
are numpy arrays allocated and written before the loop, so the soak's own bookkeeping does not grow
the RSS, and the FMUs are instantiated with logging off (a logged message would be kept in a list).

The loop is the package's one coupling loop (truckroll.cosim.run_closed_loop: the README's
"Coupling", Jacobi, commands one step late), with its per-step timing of each FMU's fmi2DoStep
(`step_times`) and a per-step observer; `run_coupled` is also used by truckroll.bench_table.

Run: python -m truckroll.soak [--sim-seconds 3600] [--json OUT] [--strict-wall]   (exit 1 if a check fails)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from truckroll.cosim import NonFiniteOutput, StepTimes, default_fmu_dir, fmu_defaults, run_closed_loop
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS


def rss_kb() -> int:
    """Resident set size of this process [kB] from /proc/self/status (no psutil)."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


def ctx_switches() -> tuple[int, int]:
    """(voluntary, involuntary) context switches of this process so far (/proc/self/status)."""
    v = {}
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(("voluntary_ctxt_switches", "nonvoluntary_ctxt_switches")):
                k, x = line.split(":")
                v[k.strip()] = int(x)
    return v.get("voluntary_ctxt_switches", 0), v.get("nonvoluntary_ctxt_switches", 0)


@dataclass
class LoopResult:
    t_end: float
    dt: float
    ts: float
    wall_s: float
    #: wall time of each fmi2DoStep [s], per communication step
    plant_step_s: np.ndarray
    ctrl_step_s: np.ndarray
    #: CPU time of this thread spent in each controller fmi2DoStep [s]
    ctrl_cpu_s: np.ndarray
    #: True where the controller sampled (ran its MPC/LQC) in that step
    sample: np.ndarray
    #: controller outputs solve_time [s] and solver_status after each step
    solve_time: np.ndarray
    solver_status: np.ndarray
    rss: list = field(default_factory=list)  # (simulated t, kB)
    nonfinite: list = field(default_factory=list)  # (t, names)
    #: (t, sensor_fault) at each step where the controller's safety monitor reported a fault
    faults: list = field(default_factory=list)
    peak_abs_ltr: float = 0.0
    messages: int = 0
    ctx0: tuple = (0, 0)
    ctx1: tuple = (0, 0)
    loadavg: list = field(default_factory=list)


def run_coupled(
    scenario_name: str = "S2",
    controller: str = "MPC",
    t_end: float = 3600.0,
    dt: float = 0.01,
    rss_every: float = 60.0,
    fmu_dir=None,
    controller_params=None,
    progress: bool = False,
) -> LoopResult:
    """The package's closed loop (truckroll.cosim.run_closed_loop, logging every hour only) with each
    FMU's doStep timed (its `step_times`), and per communication step (its `observe`): the
    controller's solve_time, solver_status and sensor_fault after each step, the peak |LTR|, and the
    RSS every `rss_every` simulated seconds."""
    fmu_dir = Path(fmu_dir) if fmu_dir else default_fmu_dir()
    sc = SCENARIOS[scenario_name]
    cfg = CONTROLLER_BY_NAME[controller]
    n = int(round(t_end / dt))
    if n <= 0 or abs(n * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError(f"t_end {t_end} is not a positive multiple of dt {dt}")
    plant_fmu, ctrl_fmu = fmu_dir / "TruckPlant.fmu", fmu_dir / "RolloverController.fmu"
    c_params = {**cfg.params, **sc.controller_params(cfg), **(controller_params or {})}
    ts = float(c_params.get("Ts", fmu_defaults(ctrl_fmu)["Ts"]))  # type: ignore[arg-type]
    per = int(round(ts / dt))
    # every per-step record is allocated and written now (np.full touches the pages), so that the RSS
    # does not grow while the arrays fill
    times = StepTimes.allocate(n)
    solve_time = np.full(n, np.nan)
    status = np.full(n, 0, dtype=np.int32)
    k_all = np.arange(n)
    # the controller samples at t0 and in every step that ends on a multiple of Ts
    sample = (k_all == 0) | ((k_all + 1) % per == 0)
    res = LoopResult(t_end, dt, ts, 0.0, times.plant_s, times.ctrl_s, times.ctrl_cpu_s, sample, solve_time, status)
    rss_per = max(1, int(round(rss_every / dt)))
    pf = time.perf_counter
    peak = [0.0]
    wall0 = pf()

    def observe(k: int, t: float, value) -> bool:
        a = abs(value("LTR"))
        if a > peak[0]:
            peak[0] = a
        if k == 0:
            return False
        # the values at t_k are the controller's after step k-1
        solve_time[k - 1] = value("solve_time")
        status[k - 1] = int(value("solver_status"))
        sf = int(value("sensor_fault"))
        if sf and len(res.faults) < 100:
            res.faults.append(((k - 1) * dt, sf))
        if k % rss_per == 0:
            res.rss.append((k * dt, rss_kb()))
            if progress and k % (rss_per * 10) == 0:
                print(f"  t = {k * dt:7.0f} s  wall {pf() - wall0:7.1f} s  RSS {res.rss[-1][1] / 1024:.2f} MB", flush=True)
        return False

    res.rss.append((0.0, rss_kb()))
    res.ctx0 = ctx_switches()
    wall0 = pf()
    try:
        run = run_closed_loop(plant_fmu, ctrl_fmu, sc, cfg, t_end=t_end, dt=dt, controller_params=controller_params,
                              log_every=n, logging_on=False, observe=observe, step_times=times)
        res.messages = len(run.meta["plant_messages"]) + len(run.meta["controller_messages"])
    except NonFiniteOutput as e:
        res.nonfinite.append(str(e))
    res.wall_s = pf() - wall0
    res.ctx1 = ctx_switches()
    with open("/proc/loadavg") as fh:
        res.loadavg = fh.read().split()[:3]
    res.peak_abs_ltr = peak[0]
    return res


def stats(v) -> tuple[float, float, float]:
    """(median, p99, max) of the finite values."""
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return (math.nan,) * 3
    return float(np.median(v)), float(np.percentile(v, 99)), float(v.max())


def check(res: LoopResult, rss_bound_mb: float, strict_wall: bool = False) -> tuple[list[str], dict]:
    """The soak's assertions; returns (failures, summary)."""
    fails = []
    if res.nonfinite:
        fails.append(f"non-finite outputs: {res.nonfinite[:3]}")
    if res.faults:
        fails.append(f"false alarms of the safety monitor with healthy sensors (t, bits): {res.faults[:5]}")
    fin = np.isfinite(res.solve_time)
    st = res.solve_time[fin]
    over = fin & (res.solve_time >= res.ts)
    n_over = int(np.sum(over))
    cpu_samp = res.ctrl_cpu_s[res.sample]
    cpu_over = int(np.sum(cpu_samp >= res.ts))
    if cpu_over:
        fails.append(f"controller doStep used >= Ts ({res.ts} s) of CPU time in {cpu_over} sample steps")
    if strict_wall and n_over:
        fails.append(f"solve_time >= Ts ({res.ts} s) in {n_over} steps (max {st.max():.4f} s)")
    n_failed = int(np.sum(res.solver_status == -1))
    if n_failed:
        fails.append(f"solver_status -1 (fallback) in {n_failed} steps")
    rss = np.array(res.rss, float)
    warm = rss[1] if len(rss) > 1 else rss[0]
    growth_mb = (rss[-1, 1] - warm[1]) / 1024.0
    peak_growth_mb = (rss[1:, 1].max() - warm[1]) / 1024.0 if len(rss) > 1 else 0.0
    slope = np.polyfit(rss[1:, 0], rss[1:, 1], 1)[0] if len(rss) > 2 else math.nan  # kB per sim. s
    if peak_growth_mb > rss_bound_mb:
        fails.append(f"RSS grew {peak_growth_mb:.2f} MB after the warm-up (bound {rss_bound_mb} MB)")
    samp = res.ctrl_step_s[res.sample]
    other = res.ctrl_step_s[~res.sample]
    keys = ("median", "p99", "max")
    summ = {
        "sim_s": res.t_end,
        "wall_s": res.wall_s,
        "real_time_factor": res.t_end / res.wall_s if res.wall_s > 0 else math.nan,
        "peak_abs_ltr": res.peak_abs_ltr,
        "solve_time_s": dict(zip(keys, stats(st[st > 0]))),
        "solves": int(np.sum(res.sample)),
        "solves_over_ts": n_over,
        "solves_over_ts_cpu_of_dostep_s": [float(x) for x in res.ctrl_cpu_s[over]],
        "fallback_steps": n_failed,
        "monitor_fault_steps": len(res.faults),
        "ctrl_dostep_sample_s": dict(zip(keys, stats(samp))),
        "ctrl_dostep_cpu_sample_s": dict(zip(keys, stats(cpu_samp))),
        "ctrl_dostep_cpu_over_ts": cpu_over,
        "ctrl_dostep_other_s": dict(zip(keys, stats(other))),
        "ctrl_dostep_over_ts": int(np.sum(samp >= res.ts)),
        "plant_dostep_s": dict(zip(keys, stats(res.plant_step_s))),
        "involuntary_ctx_switches": res.ctx1[1] - res.ctx0[1],
        "loadavg_end": res.loadavg,
        "rss_warmup_mb": warm[1] / 1024.0,
        "rss_end_mb": rss[-1, 1] / 1024.0,
        "rss_growth_after_warmup_mb": growth_mb,
        "rss_peak_growth_after_warmup_mb": peak_growth_mb,
        "rss_slope_kb_per_sim_hour": slope * 3600.0,
        "rss_curve": [(float(t), float(kb) / 1024.0) for t, kb in rss],
        "fmu_messages": res.messages,
    }
    return fails, summ


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="closed-loop soak run through fmpy (S2, MPC)")
    ap.add_argument("--sim-seconds", type=float, default=3600.0)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--rss-every", type=float, default=60.0, help="simulated seconds between RSS samples")
    ap.add_argument("--rss-bound-mb", type=float, default=2.0)
    ap.add_argument("--controller", default="MPC", help="a truckroll/scenarios.py configuration name")
    ap.add_argument("--strict-wall", action="store_true", help="also fail on wall-clock solve_time >= Ts")
    ap.add_argument("--fmu-dir", default=None)
    ap.add_argument("--json", default=None)
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    rss_every = min(a.rss_every, a.sim_seconds / 4.0)
    print(f"soak: S2, {a.controller}, {a.sim_seconds:.0f} s simulated, dt {a.dt} s, RSS every {rss_every:.0f} s", flush=True)
    res = run_coupled("S2", a.controller, a.sim_seconds, a.dt, rss_every, a.fmu_dir, progress=not a.quiet)
    fails, s = check(res, a.rss_bound_mb, a.strict_wall)
    us = 1e6
    print(
        f"wall {s['wall_s']:.1f} s for {s['sim_s']:.0f} s simulated: real-time factor {s['real_time_factor']:.1f}; "
        f"peak |LTR| {s['peak_abs_ltr']:.3f}; load average at the end {' '.join(s['loadavg_end'])}"
    )
    for key, label in (
        ("solve_time_s", "MPC solve_time (reported, wall)"),
        ("ctrl_dostep_sample_s", "controller doStep, sample steps"),
        ("ctrl_dostep_cpu_sample_s", "  same, thread CPU time"),
        ("ctrl_dostep_other_s", "controller doStep, other steps"),
        ("plant_dostep_s", "plant doStep (0.01 s)"),
    ):
        d = s[key]
        print(f"  {label:<34} median {d['median'] * us:8.1f} us  p99 {d['p99'] * us:8.1f} us  max {d['max'] * us:8.1f} us")
    cpu_of_over = s["solves_over_ts_cpu_of_dostep_s"]
    print(
        f"  {s['solves']} solves; solve_time >= Ts (wall): {s['solves_over_ts']}"
        + (f" (CPU time of those doSteps: max {max(cpu_of_over) * 1e3:.2f} ms)" if cpu_of_over else "")
        + f"; sample doSteps >= Ts: wall {s['ctrl_dostep_over_ts']}, CPU {s['ctrl_dostep_cpu_over_ts']}; "
        f"fallbacks: {s['fallback_steps']}; involuntary context switches: {s['involuntary_ctx_switches']}"
    )
    print(
        f"  RSS: {s['rss_warmup_mb']:.2f} MB after warm-up, {s['rss_end_mb']:.2f} MB at the end; growth "
        f"{s['rss_growth_after_warmup_mb']:+.3f} MB (peak {s['rss_peak_growth_after_warmup_mb']:+.3f}, bound {a.rss_bound_mb} MB); "
        f"slope {s['rss_slope_kb_per_sim_hour']:+.1f} kB per simulated hour"
    )
    print("  RSS curve (t s: MB): " + ", ".join(f"{t:.0f}: {mb:.2f}" for t, mb in s["rss_curve"]))
    if a.json:
        Path(a.json).write_text(json.dumps({"summary": s, "failures": fails}, indent=1))
    for f in fails:
        print(f"FAIL: {f}", file=sys.stderr)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
