"""Critical crosswind speed against vehicle speed, for OFF, LQC, MPC and the paper rows (truckroll.crosswind).

    python -m truckroll.study                      # 40..90 km/h every 10, LocalCluster, 2 workers
    python -m truckroll.study --scheduler tcp://host:8786
    python -m truckroll.study --serial --speeds 50 80 --controllers OFF MPC --tol 10 --t-end 5

Per (vehicle speed, controller, criterion) one bisection on the step-wind speed; one Dask task per
(vehicle speed, controller), whose criteria share their runs (truckroll.crosswind). Writes
<out-dir>/crosswind_study.csv, .json and .png and prints the table, and the throughput: bisection
runs per second per core (and the runs actually simulated). Progress: the Dask dashboard's address
(with bokeh installed, or the scheduler's own) and a progress bar on stderr. An unreachable
--scheduler is one line on stderr and exit status 2 within --connect-timeout (5 s). Runs are
deterministic (fixed noise seed), so a rerun gives the same numbers, serially or on any cluster.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

from truckroll.paths import REPO_ROOT, default_fmu_dir
from truckroll.scenarios import CONTROLLER_BY_NAME
from truckroll import crosswind as cw


def parse(argv=None):
    fmu_dir = default_fmu_dir()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plant", type=Path, default=fmu_dir / "TruckPlant.fmu")
    ap.add_argument("--controller-fmu", type=Path, default=fmu_dir / "RolloverController.fmu")
    ap.add_argument("--out-dir", type=Path, default=REPO_ROOT / "results")
    ap.add_argument("--speeds", type=float, nargs="+", help="vehicle speeds [km/h] (overrides --vx-*)")
    ap.add_argument("--vx-min", type=float, default=40.0, help="[km/h]")
    ap.add_argument("--vx-max", type=float, default=90.0, help="[km/h]")
    ap.add_argument("--vx-step", type=float, default=10.0, help="[km/h]")
    ap.add_argument("--controllers", nargs="+", default=["OFF", "LQC", "MPC", "LQC_paper", "MPC_paper"], choices=list(CONTROLLER_BY_NAME))
    ap.add_argument("--criterion", nargs="+", default=["lift", "ltr"], choices=cw.CRITERIA,
                    help="lift: plant wheel_lift set; ltr: |LTR| >= 1 (default: both)")
    ap.add_argument("--lo", type=float, default=0.0, help="bracket lower end [km/h]")
    ap.add_argument("--hi", type=float, default=300.0, help="bracket upper end [km/h]")
    ap.add_argument("--tol", type=float, default=1.0, help="bisection tolerance [km/h]")
    ap.add_argument("--t-end", type=float, default=15.0, help="run horizon [s] (wind step at 2 s)")
    ap.add_argument("--dt", type=float, default=0.01, help="communication step [s]")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--scheduler", help="address of an existing Dask scheduler (default: a LocalCluster)")
    g.add_argument("--serial", action="store_true", help="no Dask: every point in this process")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    ap.add_argument("--connect-timeout", type=float, default=5.0, help="seconds to reach --scheduler")
    ap.add_argument("--quiet", action="store_true", help="no progress bar, no Dask line")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    if args.speeds is None:
        if not (0 < args.vx_min <= args.vx_max and args.vx_step > 0):
            ap.error("need 0 < --vx-min <= --vx-max and --vx-step > 0")
        n = int(round((args.vx_max - args.vx_min) / args.vx_step))
        args.speeds = [args.vx_min + i * args.vx_step for i in range(n + 1)]
    if any(v <= 0 for v in args.speeds):
        ap.error("vehicle speeds must be > 0")
    if args.t_end <= 2.0:
        ap.error("--t-end must be past the wind step at 2 s")
    for p in (args.plant, args.controller_fmu):
        if not p.is_file():
            ap.error(f"FMU not found: {p} (build with `make fmus`)")
    return args


class StudyInputError(Exception):
    """A bad input (unreachable scheduler, ...): one line on stderr, exit status 2."""


def _bokeh() -> bool:
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


class ProgressBar:
    """One status line on stderr, rewritten as the points come in: a bar, points done, runs done,
    elapsed time and an estimate of the remaining time (on a terminal; otherwise a line every 10 %)."""

    def __init__(self, total: int, stream=None, width: int = 30):
        self.total, self.width = total, width
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.t0 = time.perf_counter()
        self.runs = 0
        self._last_decile = -1

    def __call__(self, done: int, total: int, point) -> None:
        self.runs += point.n_runs
        el = time.perf_counter() - self.t0
        frac = done / max(1, total)
        bar = "#" * int(round(frac * self.width))
        eta = f", about {el / frac - el:.0f} s left" if 0 < frac < 1 else ""
        line = f"[{bar:<{self.width}}] {done}/{total} points, {self.runs} runs, {el:.0f} s{eta}"
        if self.tty:
            self.stream.write("\r" + line + ("\n" if done == total else ""))
            self.stream.flush()
        elif int(frac * 10) > self._last_decile or done == total:
            self._last_decile = int(frac * 10)
            print(line, file=self.stream, flush=True)


def connect(address: str, timeout: float):
    """A Client of the scheduler at `address`; StudyInputError within `timeout` if it cannot be reached."""
    import logging
    import socket
    from urllib.parse import urlsplit

    from distributed import Client

    # a plain TCP connect first: a refused or unresolvable address fails at once (Client retries
    # until its timeout)
    u = urlsplit(address if "://" in address else f"tcp://{address}")
    if u.scheme in ("tcp", "tls"):
        try:
            host, port = u.hostname, u.port
        except ValueError as e:
            raise StudyInputError(f"bad Dask scheduler address {address!r} ({e})") from None
        if not host or not port:
            raise StudyInputError(f"bad Dask scheduler address {address!r} (want tcp://host:port)")
        try:
            socket.create_connection((host, port), timeout=timeout).close()
        except OSError as e:
            raise StudyInputError(f"cannot reach the Dask scheduler at {address} ({e.strerror or e})") from None

    # distributed logs every failed connection attempt; the one line below says what happened
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError) as e:
        why = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise StudyInputError(f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({why})") from None
    except Exception as e:  # something answered, but not as a Dask scheduler does
        why = (str(e).splitlines() or [""])[0][:120] or type(e).__name__
        raise StudyInputError(f"no Dask scheduler at {address} ({type(e).__name__}: {why})") from None
    finally:
        logging.getLogger("distributed").setLevel(logging.WARNING)
    return client


def compute(args, log=print) -> tuple[list, dict]:
    """All points, serially or through Dask; (results, run information)."""
    base = dict(lo_kmh=args.lo, hi_kmh=args.hi, tol_kmh=args.tol, t_end=args.t_end, dt=args.dt)
    pts = cw.grid(args.speeds, args.controllers, args.criterion)
    wall0 = time.perf_counter()
    info: dict = {"mode": "serial", "workers": 1}
    stats: dict = {}
    bar = None if args.quiet else ProgressBar(len(pts))
    if args.serial:
        results = cw.run_serial(args.plant, args.controller_fmu, pts, stats=stats, **base)
    else:
        from distributed import Client, LocalCluster

        cluster = None
        if args.scheduler:
            client = connect(args.scheduler, args.connect_timeout)
            workers = client.scheduler_info().get("workers", {})
            info = {"mode": "scheduler", "address": args.scheduler,
                    "workers": sum(w.get("nthreads", 1) for w in workers.values())}
        else:
            cluster = LocalCluster(
                n_workers=args.workers, threads_per_worker=1, processes=True,
                dashboard_address=":0" if _bokeh() else None,
            )
            client = Client(cluster)
            info = {"mode": "LocalCluster", "workers": args.workers}
        try:
            if not args.quiet:
                dash = client.dashboard_link if (args.scheduler or _bokeh()) else None
                where = f" at {args.scheduler}" if args.scheduler else ""
                log(f"Dask: {info['mode']}{where}, {info['workers']} worker(s); dashboard: "
                    + (dash or "none (install bokeh for the Dask dashboard)"), flush=True)
            results = cw.run_dask(client, args.plant, args.controller_fmu, pts, progress=bar, stats=stats, **base)
            info["extracted_fmus_per_worker"] = cw.extracted_per_worker(client)
            if cluster is not None:  # our own workers: remove their unzipped FMUs
                cw.release_worker_fmus(client)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    info["wall_s"] = time.perf_counter() - wall0
    info.update(stats)
    cores = max(1, int(info.get("workers") or 1))
    info["runs_per_s_per_core"] = stats["evaluations"] / info["wall_s"] / cores
    info["simulations_per_s_per_core"] = stats["simulations"] / info["wall_s"] / cores
    return results, info


def _cell(r) -> str:
    if r is None:
        return f"{'-':>12}"
    if r.v_crit_kmh is None:  # no lift at the bracket's upper end
        return f"{'>' + format(r.hi_kmh, 'g'):>12}"
    return f"{r.v_crit_kmh:12.2f}"


def table(results) -> str:
    crits = sorted({r.criterion for r in results}, key=cw.CRITERIA.index)
    ctrls = list(dict.fromkeys(r.controller for r in results))
    speeds = sorted({r.vx_kmh for r in results})
    by = {(r.criterion, r.controller, r.vx_kmh): r for r in results}
    lines = []
    for k in crits:
        what = "wheel_lift set" if k == "lift" else "|LTR| >= 1"
        lines.append(f"critical crosswind speed [km/h] (criterion: {what}; threshold in (lo, hi], value = hi)")
        lines.append("  vx [km/h] " + "".join(f"{c:>12}" for c in ctrls))
        for v in speeds:
            lines.append(f"  {v:9g} " + "".join(_cell(by.get((k, c, v))) for c in ctrls))
    return "\n".join(lines)


def write(results, info, args) -> dict[str, Path]:
    out = args.out_dir
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "crosswind_study.csv", "json": out / "crosswind_study.json"}
    with open(paths["csv"], "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cw.CSV_COLUMNS)
        w.writeheader()
        for r in results:
            w.writerow(r.row())
    doc = {
        "description": "critical crosswind speed (step wind at 2 s) vs vehicle speed; see truckroll/crosswind.py",
        "config": {
            "speeds_kmh": args.speeds,
            "controllers": args.controllers,
            "criteria": args.criterion,
            "bracket_kmh": [args.lo, args.hi],
            "tol_kmh": args.tol,
            "t_end": args.t_end,
            "dt": args.dt,
            "plant_fmu": str(args.plant),
            "controller_fmu": str(args.controller_fmu),
        },
        "run": info,
        "points": [asdict(r) for r in results],
    }
    paths["json"].write_text(json.dumps(doc, indent=1))
    if not args.no_plot:
        paths["png"] = plot(results, out / "crosswind_study.png")
    return paths


def plot(results, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {
        "OFF": "tab:gray",
        "LQC": "tab:blue",
        "LQC_noDRC": "tab:cyan",
        "MPC": "tab:red",
        "MPC_paper": "tab:orange",
        "LQC_paper": "tab:purple",
    }
    styles = {"lift": ("-", "o"), "ltr": ("--", "s")}
    fig, ax = plt.subplots(figsize=(10, 5.5))
    groups: dict[tuple, list] = {}
    for r in results:
        groups.setdefault((r.criterion, r.controller), []).append(r)
    for (k, c), rs in groups.items():
        rs = sorted(rs, key=lambda r: r.vx_kmh)
        ok = [r for r in rs if r.v_crit_kmh is not None]
        ls, mk = styles[k]
        label = f"{CONTROLLER_BY_NAME[c].label} ({'wheel lift' if k == 'lift' else '|LTR| = 1'})"
        ax.plot([r.vx_kmh for r in ok], [r.v_crit_kmh for r in ok], ls=ls, marker=mk, color=colors.get(c), label=label)
        for r in rs:
            if r.v_crit_kmh is None:
                ax.annotate(f"> {r.hi_kmh:g}", (r.vx_kmh, r.hi_kmh), color=colors.get(c), ha="center", va="bottom")
    off = [r for r in results if r.controller == "OFF" and r.criterion == "lift" and r.v_crit_kmh]
    off.sort(key=lambda r: r.vx_kmh)
    if len(off) >= 2:
        import numpy as np

        v = np.linspace(off[0].vx_kmh, off[-1].vx_kmh, 50)
        q = [cw.quasi_static_curve(off[0].vx_kmh, off[0].v_crit_kmh, x) or np.nan for x in v]
        label = "OFF, force-only reference:\nsame $v_x^2+v_w^2$ as at the first speed"
        ax.plot(v, q, ":", color="k", lw=1, label=label)
    ax.set_xlabel("vehicle speed $v_{x0}$ [km/h]")
    ax.set_ylabel("critical crosswind speed $v_w$ [km/h]")
    ax.set_title("Critical crosswind: lowest step wind (at 2 s) that lifts a wheel / reaches |LTR| = 1")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    args = parse(argv)
    try:
        results, info = compute(args)
    except StudyInputError as e:
        print(f"study: {e}", file=sys.stderr)
        return 2
    paths = write(results, info, args)
    print(table(results))
    print(
        f"{len(results)} points, {info['evaluations']} runs ({info['simulations']} simulated: the criteria share "
        f"runs), {info['wall_s']:.1f} s wall ({info['mode']}, {info['workers']} worker(s)): "
        f"{info['runs_per_s_per_core']:.2f} runs/s/core ({info['simulations_per_s_per_core']:.2f} simulated)"
    )
    for p in paths.values():
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
