#!/usr/bin/env python3
"""Soak run: one hour of simulated time, closed loop through fmpy with the two packaged FMUs
(target/fmu/TruckPlant.fmu, RolloverController.fmu), S2 disturbances (sine wind on a random bank,
tests/harness/scenarios.py), the default controller (MPC, offset-free, AFS), dt = 0.01 s.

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

The loop is the harness's coupling (the README's "Coupling", Jacobi, commands one step late; the same
peak |LTR| as harness.cosim.run_closed_loop to the last digit), written out here to time each FMU's
fmi2DoStep on its own; `run_coupled` is also used by tests/bench_table.py.

Run: python tests/soak.py [--sim-seconds 3600] [--json OUT] [--strict-wall]   (exit 1 if a check fails)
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

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness.cosim import CTRL_TO_PLANT, PLANT_TO_CTRL, Instance, default_fmu_dir  # noqa: E402
from harness.scenarios import CONTROLLER_BY_NAME, SCENARIOS  # noqa: E402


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
    """The closed loop of the harness (same coupling, parameters set by name before initialization)
    with each FMU's doStep timed, outputs checked for finiteness and the RSS sampled."""
    fmu_dir = Path(fmu_dir) if fmu_dir else default_fmu_dir()
    sc = SCENARIOS[scenario_name]
    cfg = CONTROLLER_BY_NAME[controller]
    n = int(round(t_end / dt))
    if n <= 0 or abs(n * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError(f"t_end {t_end} is not a positive multiple of dt {dt}")
    # every per-step record is allocated and written now (np.full touches the pages), so that the RSS
    # does not grow while the arrays fill
    plant_step = np.full(n, np.nan)
    ctrl_step = np.full(n, np.nan)
    ctrl_cpu = np.full(n, np.nan)
    solve_time = np.full(n, np.nan)
    status = np.full(n, 0, dtype=np.int32)
    sample = np.full(n, False)

    plant = Instance(fmu_dir / "TruckPlant.fmu", "plant", logging_on=False)
    ctrl = Instance(fmu_dir / "RolloverController.fmu", "controller", logging_on=False)
    try:
        c_params = dict(cfg.params)
        c_params.update(sc.controller_params(cfg))
        c_params.update(controller_params or {})
        ts = float(c_params.get("Ts", ctrl.start_value("Ts")))
        per = int(round(ts / dt))
        for inst, params in ((plant, sc.plant_params), (ctrl, c_params)):
            inst.fmu.setupExperiment(startTime=0.0, stopTime=t_end)
            inst.set(params, allowed=("parameter",))
        plant_in = plant.names("input")
        plant_out = plant.names("output")
        ctrl_out = ctrl.names("output")
        ctrl_in = list(PLANT_TO_CTRL.values()) + ["Y_ref"]
        get_p, get_c = plant.getter(plant_out), ctrl.getter(ctrl_out)
        set_p, set_c = plant.setter(plant_in), ctrl.setter(ctrl_in)
        p_idx = [plant_out.index(o) for o in PLANT_TO_CTRL]
        c_idx = {i: ctrl_out.index(o) for o, i in CTRL_TO_PLANT.items()}
        cmd_src = [c_idx.get(name) for name in plant_in]  # None: wind_speed / road_bank, left at 0
        i_ltr = plant_out.index("LTR")
        vr_st = [ctrl.vars["solve_time"].vr]
        vr_ss = [ctrl.vars["solver_status"].vr]
        vr_sf = [ctrl.vars["sensor_fault"].vr] if "sensor_fault" in ctrl.vars else None
        plant.fmu.enterInitializationMode()
        ctrl.fmu.enterInitializationMode()
        plant.set({name: 0.0 for name in plant_in}, allowed=("input",))
        plant.fmu.exitInitializationMode()
        ctrl.set({"Y_ref": sc.y_ref(0.0)}, allowed=("input",))
        ctrl.fmu.exitInitializationMode()
        res = LoopResult(t_end, dt, ts, 0.0, plant_step, ctrl_step, ctrl_cpu, sample, solve_time, status)
        rss_per = max(1, int(round(rss_every / dt)))
        isfinite = math.isfinite
        pf = time.perf_counter
        cpu = time.thread_time
        p_step, c_step = plant.fmu.doStep, ctrl.fmu.doStep
        get_real, get_int = ctrl.fmu.getReal, ctrl.fmu.getInteger
        y_ref = sc.y_ref
        peak = 0.0
        res.rss.append((0.0, rss_kb()))
        res.ctx0 = ctx_switches()
        wall0 = pf()
        for k in range(n):
            t = k * dt
            yp = get_p()
            yc = get_c()
            if not all(map(isfinite, yp)) or not all(map(isfinite, yc)):
                bad = [m for m, v in zip(plant_out + ctrl_out, yp + yc) if not isfinite(v)]
                res.nonfinite.append((t, bad))
                break
            a = abs(yp[i_ltr])
            if a > peak:
                peak = a
            set_p([0.0 if j is None else yc[j] for j in cmd_src])
            set_c([yp[j] for j in p_idx] + [y_ref(t)])
            h = (k + 1) * dt - t
            t0 = pf()
            p_step(currentCommunicationPoint=t, communicationStepSize=h)
            c1 = cpu()
            t1 = pf()
            c_step(currentCommunicationPoint=t, communicationStepSize=h)
            t2 = pf()
            c2 = cpu()
            plant_step[k] = t1 - t0
            ctrl_step[k] = t2 - t1
            ctrl_cpu[k] = c2 - c1
            # the controller samples at t0 and in every step that ends on a multiple of Ts
            sample[k] = k == 0 or (k + 1) % per == 0
            solve_time[k] = get_real(vr_st)[0]
            status[k] = get_int(vr_ss)[0]
            if vr_sf is not None:
                sf = get_int(vr_sf)[0]
                if sf and len(res.faults) < 100:
                    res.faults.append((t, sf))
            if (k + 1) % rss_per == 0:
                res.rss.append(((k + 1) * dt, rss_kb()))
                if progress and (k + 1) % (rss_per * 10) == 0:
                    print(f"  t = {(k + 1) * dt:7.0f} s  wall {pf() - wall0:7.1f} s  RSS {res.rss[-1][1] / 1024:.2f} MB", flush=True)
        res.wall_s = pf() - wall0
        res.ctx1 = ctx_switches()
        with open("/proc/loadavg") as fh:
            res.loadavg = fh.read().split()[:3]
        res.peak_abs_ltr = peak
        res.messages = len(plant.messages) + len(ctrl.messages)
        return res
    finally:
        plant.free()
        ctrl.free()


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
    ap.add_argument("--controller", default="MPC", help="a tests/harness/scenarios.py configuration name")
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
