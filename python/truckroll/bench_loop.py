"""Where the time of one closed-loop run goes: the coupling loop against the FMUs' own fmi2DoStep.

    python -m truckroll.bench_loop [--runs 5] [--rows OFF,MPC] [--t-end 15] [--profile]

Per controller row, S1 at 55 km/h through `truckroll.cosim.run_closed_loop` (the package's one
coupling loop), `--runs` times: the process CPU time of the whole run (instantiation to free), the
CPU time inside the two fmi2DoStep calls (thread CPU time around each, from the loop's
`step_times`; the timer calls themselves count as loop), and what is left per communication step (the loop: one get call per FMU and type,
one fmi2SetReal per FMU, the log row). Best of the runs (CPU time, so a loaded machine inflates it
less than wall time). `--profile` prints cProfile's top entries of one run.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np

from truckroll.cosim import StepTimes, default_fmu_dir, run_closed_loop
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS


def measure(row: str, t_end: float, runs: int, dt: float = 0.01) -> dict[str, float]:
    """Best-of-`runs` CPU figures of one S1 run with controller row `row`."""
    d = default_fmu_dir()
    plant, ctrl = d / "TruckPlant.fmu", d / "RolloverController.fmu"
    n = int(round(t_end / dt))
    run_closed_loop(plant, ctrl, SCENARIOS["S1"], CONTROLLER_BY_NAME[row], t_end=dt, logging_on=False)  # unzip
    best: dict[str, float] | None = None
    for _ in range(runs):
        times = StepTimes.allocate(n)
        c0 = time.process_time()
        run_closed_loop(plant, ctrl, SCENARIOS["S1"], CONTROLLER_BY_NAME[row], t_end=t_end, dt=dt,
                        logging_on=False, step_times=times)
        total = time.process_time() - c0
        do_step = float(np.sum(times.ctrl_cpu_s) + np.sum(times.plant_cpu_s))
        r = {"cpu_s": total, "dostep_s": do_step, "loop_us_per_step": (total - do_step) / n * 1e6,
             "steps_per_cpu_s": n / total}
        if best is None or r["cpu_s"] < best["cpu_s"]:
            best = r
    assert best is not None
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m truckroll.bench_loop", description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--rows", default="OFF,MPC")
    ap.add_argument("--t-end", type=float, default=15.0)
    ap.add_argument("--profile", action="store_true")
    a = ap.parse_args(argv)
    print(f"S1, {a.t_end:g} s at 0.01 s, best of {a.runs} (CPU time)")
    print(f"{'row':<10} {'run CPU [s]':>11} {'doStep [s]':>10} {'loop [us/step]':>14} {'steps/CPU s':>11}")
    for row in a.rows.split(","):
        m = measure(row, a.t_end, a.runs)
        print(f"{row:<10} {m['cpu_s']:11.3f} {m['dostep_s']:10.3f} {m['loop_us_per_step']:14.1f} {m['steps_per_cpu_s']:11.0f}")
    if a.profile:
        d = default_fmu_dir()
        pr = cProfile.Profile()
        pr.enable()
        run_closed_loop(d / "TruckPlant.fmu", d / "RolloverController.fmu", SCENARIOS["S1"], CONTROLLER_BY_NAME["MPC"],
                        t_end=a.t_end, logging_on=False)
        pr.disable()
        pstats.Stats(pr).sort_stats("tottime").print_stats(8)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
