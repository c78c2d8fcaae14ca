#!/usr/bin/env python3
"""The main job: couple the packaged FMUs with fmpy, run the paper's scenarios for every controller
configuration, write results/metrics.json, one CSV per run, one PNG per scenario, and print the table.

    python -m truckroll.reproduce --out results [--t-end 15] [--scenarios S1,S2,S3] [--controllers OFF,MPC]

The FMUs default to target/fmu/{TruckPlant,RolloverController}.fmu of this repository
(`cargo run --release -p packaging` writes them).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from truckroll import cosim, metrics, plots
from truckroll.scenarios import CONTROLLER_BY_NAME, CONTROLLERS, SCENARIOS

COLUMNS = [
    # (header, key, format, width): LTR figures
    ("scen", "scenario", "{}", 4),
    ("controller", "controller", "{}", 10),
    ("peak|LTR|", "peak_abs_ltr", "{:.3f}", 9),
    ("mean|LTR|", "mean_abs_ltr", "{:.4f}", 9),
    ("rmsLTR", "rms_ltr", "{:.4f}", 7),
    ("lift_s", "lift_s", "{:.2f}", 6),
    ("settle_s", "settling_s", "{:.2f}", 8),
    ("over", "overshoot_ltr", "{:.3f}", 6),
    ("under", "undershoot_ltr", "{:.3f}", 6),
    ("finalLTR", "final_ltr", "{:.3f}", 8),
    ("wall_s", "wall_s", "{:.2f}", 6),
]
STEER_COLUMNS = [
    # steering, path and observer figures
    ("scen", "scenario", "{}", 4),
    ("controller", "controller", "{}", 10),
    ("steer_deg", "peak_abs_steer_deg", "{:.2f}", 9),
    ("rate_dps", "peak_steer_rate_deg_s", "{:.1f}", 8),
    ("yaw_dps", "peak_yaw_rate_deg_s", "{:.1f}", 7),
    ("head_deg", "final_heading_deg", "{:.0f}", 8),
    ("rmsYerr_m", "rms_y_err", "{:.2f}", 9),
    ("Fw_err", "wind_force_est_rel_err", "{:.1%}", 7),
    ("bank_err_deg", "bank_est_err_deg", "{:.3f}", 12),
]
S3_COLUMNS = [
    ("scen", "scenario", "{}", 4),
    ("controller", "controller", "{}", 10),
    ("rear_deg", "peak_rear_steer_deg", "{:.2f}", 8),
    ("Tb_rl_Nm", "peak_brake_rl_Nm", "{:.0f}", 8),
    ("Tb_rr_Nm", "peak_brake_rr_Nm", "{:.0f}", 8),
    ("maxYerr_after_lc_m", "max_y_err_after_lc_m", "{:.2f}", 18),
    ("finalYerr_m", "final_y_err_m", "{:.2f}", 11),
    ("lane_kept", "lane_kept", "{}", 9),
    ("final_Y_m", "final_Y_m", "{:.2f}", 9),
]


LEGEND = """\
mean|LTR|, rmsLTR: after the disturbance onset (S1, S2: 2 s; S3: 0 s). settle_s: time after the onset until
  |LTR| < 0.05 for good (at least the last 1 s); '>' = never settled (the post-onset run length is shown).
over/under: LTR excursion with / against the direction the disturbance pushes (S1, S2: LTR < 0).
steer_deg: peak |command| of the controlled axle (S3: rear); rate_dps: peak rate of the plant's actual steer.
rmsYerr_m: RMS of Y - Y_ref (S1, S2: Y_ref = 0, i.e. the lateral drift of the downwind turn).
Fw_err: mean |F_w_hat - F_w| / mean |F_w|; bank_err_deg: mean |theta_hat - theta|; both from 2 s after the onset."""


def format_table(rows, columns=COLUMNS) -> str:
    """Fixed-width table; an unsettled settling time is shown as '>x.xx'."""
    head = " ".join(h.rjust(w) if i > 1 else h.ljust(w) for i, (h, _, _, w) in enumerate(columns))
    lines = [head, "-" * len(head)]
    for m in rows:
        cells = []
        for i, (_, key, fmt, w) in enumerate(columns):
            v = m.get(key, "")
            s = fmt.format(v) if v != "" else "-"
            if key == "settling_s" and not m.get("settled", True):
                s = ">" + s
            cells.append(s.rjust(w) if i > 1 else s.ljust(w))
        lines.append(" ".join(cells))
    return "\n".join(lines)


def write_csv(run, path: Path) -> None:
    import numpy as np

    keys = list(run.keys())
    data = np.column_stack([np.asarray(run[k], float) for k in keys])
    np.savetxt(path, data, delimiter=",", header=",".join(keys), comments="", fmt="%.10g")


def _one(job):
    """Run one scenario x controller (module-level so that a process pool can call it)."""
    plant, ctrl, scen_name, ctrl_name, t_end, dt = job
    scen = SCENARIOS[scen_name]
    cfg = CONTROLLER_BY_NAME[ctrl_name]
    t_end = scen.t_end if t_end is None else t_end
    t0 = time.perf_counter()
    try:
        run = cosim.run_closed_loop(plant, ctrl, scen, cfg, t_end=t_end, dt=dt)
    except Exception as e:  # noqa: BLE001 - re-raised as a plain (picklable) error for the process pool
        raise RuntimeError(f"{type(e).__name__}: {e}") from None
    wall = time.perf_counter() - t0
    m = metrics.compute(run, scen, ctrl_name)
    m["wall_s"] = wall
    return scen_name, ctrl_name, dict(run), m, wall


def _lengths(t_end: float | None, scen_names: list[str]) -> str:
    """The runs' length for the banner: the given one, or the scenarios' (one figure if they agree)."""
    ends = sorted({SCENARIOS[s].t_end for s in scen_names}) if t_end is None else [t_end]
    return " / ".join(f"{t:g}" for t in ends) + " s"


def main(argv=None) -> int:
    fmu_dir = cosim.default_fmu_dir()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results", help="output directory (default: results)")
    ap.add_argument("--t-end", type=float, default=None,
                    help="simulated time per run [s] (default: the scenario's duration in the contract, 15 s)")
    ap.add_argument("--dt", type=float, default=cosim.COMMUNICATION_STEP,
                    help=f"communication step [s] (default: the contract's, {cosim.COMMUNICATION_STEP:g})")
    ap.add_argument("--scenarios", default="S1,S2,S3", help="comma-separated scenario ids")
    ap.add_argument(
        "--controllers", default=",".join(c.name for c in CONTROLLERS), help="comma-separated controller rows"
    )
    ap.add_argument("--plant", default=str(fmu_dir / "TruckPlant.fmu"))
    ap.add_argument("--controller", default=str(fmu_dir / "RolloverController.fmu"))
    ap.add_argument("--jobs", type=int, default=2, help="parallel runs (processes; default 2)")
    args = ap.parse_args(argv)

    scen_names = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    ctrl_names = [c.strip() for c in args.controllers.split(",") if c.strip()]
    for s in scen_names:
        if s not in SCENARIOS:
            ap.error(f"unknown scenario {s!r} (known: {', '.join(SCENARIOS)})")
    for c in ctrl_names:
        if c not in CONTROLLER_BY_NAME:
            ap.error(f"unknown controller {c!r} (known: {', '.join(CONTROLLER_BY_NAME)})")
    for p in (args.plant, args.controller):
        if not Path(p).is_file():
            print(f"error: FMU not found: {p}\n  build it with: cargo run --release -p packaging", file=sys.stderr)
            return 2

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(args.plant, args.controller, s, c, args.t_end, args.dt) for s in scen_names for c in ctrl_names]
    print(
        f"{len(jobs)} runs of {_lengths(args.t_end, scen_names)} at dt = {args.dt:g} s, {args.jobs} process(es); "
        f"plant {args.plant}, controller {args.controller}",
        flush=True,
    )
    t_all = time.perf_counter()
    results = {}
    failures = []

    def report(i, scen_name, ctrl_name, m, wall):
        print(
            f"[{i:2d}/{len(jobs)}] {scen_name} {ctrl_name:<10s} {wall:6.2f} s wall   "
            f"peak|LTR| {m['peak_abs_ltr']:.3f}  settle {m['settling_s']:.2f} s"
            f"{'' if m['settled'] else ' (not settled)'}",
            flush=True,
        )

    def done(res, i):
        scen_name, ctrl_name, run, m, wall = res
        results[(scen_name, ctrl_name)] = (run, m)
        write_csv(run, out / f"{scen_name}_{ctrl_name}.csv")
        report(i, scen_name, ctrl_name, m, wall)

    if args.jobs <= 1:
        for i, job in enumerate(jobs, 1):
            try:
                done(_one(job), i)
            except Exception as e:
                failures.append((job[2], job[3], repr(e)))
                print(f"[{i:2d}/{len(jobs)}] {job[2]} {job[3]:<10s} FAILED: {e}", flush=True)
    else:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            futs = [(job, pool.submit(_one, job)) for job in jobs]
            for i, (job, f) in enumerate(futs, 1):
                try:
                    done(f.result(), i)
                except Exception as e:
                    failures.append((job[2], job[3], repr(e)))
                    print(f"[{i:2d}/{len(jobs)}] {job[2]} {job[3]:<10s} FAILED: {e}", flush=True)

    rows = [results[(s, c)][1] for s in scen_names for c in ctrl_names if (s, c) in results]
    (out / "metrics.json").write_text(json.dumps(rows, indent=1))
    pngs = []
    for s in scen_names:
        runs = {c: results[(s, c)][0] for c in ctrl_names if (s, c) in results}
        if runs:
            pngs.append(plots.plot_scenario(runs, SCENARIOS[s], out))

    print()
    print(format_table(rows))
    print()
    print(format_table(rows, STEER_COLUMNS))
    s3 = [m for m in rows if m["scenario"] == "S3"]
    if s3:
        print()
        print(format_table(s3, S3_COLUMNS))
    print()
    print(LEGEND)
    print(f"wrote {out / 'metrics.json'}, {len(results)} CSVs, " + ", ".join(str(p) for p in pngs))
    print(f"total wall time {time.perf_counter() - t_all:.1f} s")
    bad = [m for m in rows if not metrics.all_finite(m)]
    if bad:
        print(f"error: non-finite metrics in {[(m['scenario'], m['controller']) for m in bad]}", file=sys.stderr)
        return 1
    if failures:
        for f in failures:
            print(f"error: run {f[0]} {f[1]} failed: {f[2]}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
