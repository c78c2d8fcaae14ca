"""Critical crosswind speed against vehicle speed, for the OFF / LQC / MPC rows.

The critical crosswind speed at a vehicle speed v_x0 is the lowest lateral wind speed v_w of a step
wind at t = 2 s (plant wind_profile 1, as in S1) with which a wheel lifts within the horizon. Two
criteria (`criterion`):
- "lift" (default): the plant's Boolean output `wheel_lift` is set at some communication point (one
  wheel's clamped vertical load is zero; the earliest sign of rollover, one axle can lift first);
- "ltr": |LTR| >= 1 at some communication point (a whole side has unloaded, eq. 15).

Everything else is S1 (truckroll.scenarios): sensor noise with its fixed seed, the controller row's
configuration (truckroll.scenarios.CONTROLLER_BY_NAME) and S1's Q-filters for its kind. Only the plant's
vx0 and wind_v0 change; the controller's internal model is scheduled on its measured input vx, so it
needs no parameter change.

Bisection per point on [lo, hi] (default 0 .. 300 km/h) down to `tol` (default 1 km/h): the upper end
is run first (no lift there: status "no_lift_in_bracket", no number); then mid-points, each
halving the bracket, until hi - lo <= tol. The result `v_crit_kmh` is the final hi, the lowest tested
speed that lifted; the threshold lies in (lo, hi]. Bisection assumes that lifting is monotone in v_w
at fixed v_x0 (true of the side force F_w = 1/2 rho C_y S (v_x^2 + v_w^2) s(atan(v_w/v_x)), which grows
with v_w; for the controlled truck it is an assumption, and every run is kept in `runs` so a reader
can check it). A run stops at the first communication point where the criterion is met (the loop's `observe`), so
only the non-lifting runs last the whole horizon.

Runs are deterministic (fixed noise seed; the FMUs hold no global state), so a point computed on a
Dask worker equals the same point computed serially, bit for bit.

Both criteria at one (vehicle speed, controller) share their runs: the two bisections start on the
same bracket and halve it the same way until their thresholds part, so most of their wind speeds
are the same. `critical_points` bisects |LTR| >= 1 first, each run stopping where that is met (a
whole side unloaded has a lifted wheel, so the lift criterion is met by then or never), then the
lift criterion, running only the wind speeds the first bisection did not; each criterion's RunRecord
comes from a log exactly as a run stopped at that criterion would have recorded it (the first communication point that meets it; peak |LTR| and the
lift flag over the communication points up to it): the outputs at t_k do not depend on what comes
after t_k, so the records are the same numbers as with one run per criterion
(tests/test_crosswind_study.py checks this). One Dask task is one (vehicle speed, controller) with
all its criteria; the tasks go out longest-expected first (MPC rows, then LQC, then OFF; higher
speeds first), so the last tasks to finish are short ones and both workers stay busy to the end.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from truckroll import cosim
from truckroll.scenarios import CONTROLLER_BY_NAME, KMH, SCENARIOS

CRITERIA = ("lift", "ltr")

#: what the study's CSV holds, in order
CSV_COLUMNS = (
    "vx_kmh",
    "controller",
    "v_crit_kmh",
    "lo_kmh",
    "hi_kmh",
    "status",
    "criterion",
    "n_runs",
    "t_end",
    "wall_s",
)


@dataclass
class RunRecord:
    """One closed-loop run of a bisection."""

    v_w_kmh: float
    lifted: bool
    t_lift: float | None  # first communication point with the criterion met [s]
    peak_abs_ltr: float  # over the run up to its stop (the first point meeting the criterion)
    lift_flag_seen: bool  # the plant's wheel_lift was set (whatever the criterion)


@dataclass
class PointResult:
    """The bisection result at one (vehicle speed, controller)."""

    vx_kmh: float
    controller: str
    v_crit_kmh: float | None  # None: no lift at the bracket's upper end
    lo_kmh: float
    hi_kmh: float
    status: str  # "ok", "no_lift_in_bracket", "lift_at_lower_end"
    criterion: str
    n_runs: int
    t_end: float
    wall_s: float
    pid: int
    runs: list[RunRecord] = field(default_factory=list)

    def row(self) -> dict:
        d = asdict(self)
        return {k: d[k] for k in CSV_COLUMNS}


def _met(criterion: str, ltr: float, lift: float) -> bool:
    return lift != 0.0 if criterion == "lift" else abs(ltr) >= 1.0


def run_criteria(
    plant_fmu: str | Path,
    controller_fmu: str | Path,
    vx_kmh: float,
    v_w_kmh: float,
    controller: str,
    t_end: float,
    dt: float = 0.01,
    criteria: Sequence[str] = ("lift",),
    wind_t0: float = 2.0,
    stop_at: str | None = None,
) -> dict[str, RunRecord]:
    """One S1-like run with a step wind v_w at wind_t0 at vehicle speed vx, until every criterion is
    met (or t_end), or only until `stop_at` (one of them) is; the RunRecord of each criterion that
    the run decides (met by then, or never met in a run to the end), as a run stopped at that
    criterion would give. The outputs read: the coupled ones, LTR and wheel_lift."""
    criteria = tuple(dict.fromkeys(criteria))
    bad = [c for c in criteria if c not in CRITERIA]
    if bad or not criteria:
        raise ValueError(f"criterion must be one of {CRITERIA}, not {bad or criteria!r}")
    if not (math.isfinite(vx_kmh) and vx_kmh > 0 and math.isfinite(v_w_kmh) and v_w_kmh >= 0):
        raise ValueError(f"need vx > 0 and v_w >= 0 (vx={vx_kmh}, v_w={v_w_kmh} km/h)")
    scen = SCENARIOS["S1"]
    cfg = CONTROLLER_BY_NAME[controller]
    params = {"vx0": vx_kmh * KMH, "wind_profile": 1, "wind_t0": wind_t0, "wind_v0": v_w_kmh * KMH}
    if stop_at is not None and stop_at not in criteria:
        raise ValueError(f"stop_at {stop_at!r} is not one of the criteria {criteria}")
    first: dict[str, int] = {}
    pending = list(criteria)

    def observe(k: int, t: float, value: Callable[[str], float]) -> bool:
        ltr, lift = value("LTR"), value("wheel_lift")
        for c in list(pending):
            if _met(c, ltr, lift):
                first[c] = k
                pending.remove(c)
        return not pending or (stop_at is not None and stop_at in first)

    res = cosim.run_closed_loop(
        plant_fmu, controller_fmu, scen, cfg, t_end=t_end, dt=dt, plant_params=params, observe=observe,
        logging_on=False, plant_outputs=("LTR", "wheel_lift"), controller_outputs=(),
    )
    ran_to_end = res.meta["stopped_at"] is None
    t = res["time"]
    abs_ltr = np.abs(res["LTR"])
    lift = res["wheel_lift"] != 0.0
    out = {}
    for c in criteria:
        n = first.get(c)
        if n is None and not ran_to_end:
            continue  # not decided: the run stopped before this criterion was met
        if n is None:
            out[c] = RunRecord(v_w_kmh, False, None, float(abs_ltr.max()), bool(lift.any()))
        else:
            out[c] = RunRecord(v_w_kmh, True, float(t[n]), float(abs_ltr[: n + 1].max()), bool(lift[: n + 1].any()))
    return out


def run_once(
    plant_fmu: str | Path,
    controller_fmu: str | Path,
    vx_kmh: float,
    v_w_kmh: float,
    controller: str,
    t_end: float,
    dt: float = 0.01,
    criterion: str = "lift",
    wind_t0: float = 2.0,
) -> RunRecord:
    """One S1-like run with a step wind v_w at wind_t0 at vehicle speed vx; stops at the first
    communication point that meets the criterion."""
    return run_criteria(plant_fmu, controller_fmu, vx_kmh, v_w_kmh, controller, t_end, dt, (criterion,), wind_t0)[
        criterion
    ]


#: the order in which critical_points bisects: |LTR| >= 1 first, since a side that has unloaded has
#: a lifted wheel (the lift criterion is then met at or before the ltr one, and every run of the ltr
#: bisection decides both)
_BISECTION_ORDER = ("ltr", "lift")


def _check_bracket(lo_kmh: float, hi_kmh: float, tol_kmh: float, controller: str) -> None:
    if not (0.0 <= lo_kmh < hi_kmh and tol_kmh > 0 and all(map(math.isfinite, (lo_kmh, hi_kmh, tol_kmh)))):
        raise ValueError(f"need 0 <= lo < hi and tol > 0 (lo={lo_kmh}, hi={hi_kmh}, tol={tol_kmh})")
    if controller not in CONTROLLER_BY_NAME:
        raise ValueError(f"unknown controller {controller!r} (known: {', '.join(CONTROLLER_BY_NAME)})")


def critical_points(
    plant_fmu: str | Path,
    controller_fmu: str | Path,
    vx_kmh: float,
    controller: str,
    criteria: Sequence[str] = ("lift",),
    lo_kmh: float = 0.0,
    hi_kmh: float = 300.0,
    tol_kmh: float = 1.0,
    t_end: float = 15.0,
    dt: float = 0.01,
) -> tuple[list[PointResult], int]:
    """The bisection of every criterion at one vehicle speed and controller, sharing the runs (see
    the module docstring); (one PointResult per criterion, in order; the number of simulations).

    This is the unit of work of the study (one Dask task): the FMUs are passed as paths and each
    process unzips them once (truckroll.cosim.unpack caches by path, size and mtime)."""
    _check_bracket(lo_kmh, hi_kmh, tol_kmh, controller)
    criteria = tuple(dict.fromkeys(criteria))
    cache: dict[float, dict[str, RunRecord]] = {}
    sims = 0
    points = []
    for criterion in sorted(criteria, key=lambda c: _BISECTION_ORDER.index(c) if c in _BISECTION_ORDER else -1):
        wall0 = time.perf_counter()
        runs: list[RunRecord] = []

        def lifts(v: float) -> bool:
            nonlocal sims
            hit = cache.setdefault(v, {})
            if criterion not in hit:
                hit.update(run_criteria(plant_fmu, controller_fmu, vx_kmh, v, controller, t_end, dt, criteria,
                                        stop_at=criterion))
                sims += 1
            r = hit[criterion]
            runs.append(r)
            return r.lifted

        lo, hi = float(lo_kmh), float(hi_kmh)
        status = "ok"
        if not lifts(hi):
            status = "no_lift_in_bracket"
        elif lo > 0.0 and lifts(lo):  # v_w = 0 is no wind at all: not run
            status = "lift_at_lower_end"
            hi = lo
        else:
            while hi - lo > tol_kmh:
                mid = 0.5 * (lo + hi)
                if lifts(mid):
                    hi = mid
                else:
                    lo = mid
        points.append(
            PointResult(
                vx_kmh=float(vx_kmh),
                controller=controller,
                v_crit_kmh=hi if status == "ok" else None,
                lo_kmh=lo,
                hi_kmh=hi,
                status=status,
                criterion=criterion,
                n_runs=len(runs),
                t_end=t_end,
                wall_s=time.perf_counter() - wall0,
                pid=os.getpid(),
                runs=runs,
            )
        )
    points.sort(key=lambda p: criteria.index(p.criterion))
    return points, sims


def critical_point(
    plant_fmu: str | Path,
    controller_fmu: str | Path,
    vx_kmh: float,
    controller: str,
    lo_kmh: float = 0.0,
    hi_kmh: float = 300.0,
    tol_kmh: float = 1.0,
    t_end: float = 15.0,
    dt: float = 0.01,
    criterion: str = "lift",
) -> PointResult:
    """Bisection for the critical crosswind speed at one vehicle speed, one criterion."""
    pts, _ = critical_points(plant_fmu, controller_fmu, vx_kmh, controller, (criterion,), lo_kmh, hi_kmh, tol_kmh,
                             t_end, dt)
    return pts[0]


def grid(speeds_kmh: Iterable[float], controllers: Sequence[str], criteria: Sequence[str] = ("lift",)) -> list[tuple]:
    """The study's points (vx_kmh, controller, criterion): criterion-major, then speed, then controller."""
    return [(float(v), c, k) for k in criteria for v in speeds_kmh for c in controllers]


#: expected relative cost of a row's runs (measured: the MPC's QP per sample step; the paper's MPC
#: with Hc 9 the most), for the order in which the tasks go out
_ROW_COST = {"MPC_paper": 3.0, "MPC": 2.5, "LQC_paper": 1.5, "LQC": 1.4, "LQC_noDRC": 1.4, "OFF": 1.0}


def tasks_for(points: Sequence[tuple]) -> list[tuple[float, str, tuple[str, ...]]]:
    """The study's tasks: one per (vx_kmh, controller) of `points`, with its criteria in the order
    of `points`; longest expected first (row cost, then vehicle speed)."""
    crit: dict[tuple[float, str], list[str]] = {}
    for vx, c, k in points:
        crit.setdefault((float(vx), c), [])
        if k not in crit[(float(vx), c)]:
            crit[(float(vx), c)].append(k)
    tasks = [(vx, c, tuple(ks)) for (vx, c), ks in crit.items()]
    return sorted(tasks, key=lambda x: (-_ROW_COST.get(x[1], 2.0), -x[0]))


def _in_order(points: Sequence[tuple], done: Iterable[PointResult]) -> list[PointResult]:
    by = {(r.vx_kmh, r.controller, r.criterion): r for r in done}
    return [by[(float(vx), c, k)] for vx, c, k in points]


def run_serial(plant_fmu, controller_fmu, points, stats: dict | None = None, **kw) -> list[PointResult]:
    """Every point (vx_kmh, controller, criterion) in this process, results in the order of `points`.
    `stats`, if given, gets "simulations" (runs actually simulated) and "evaluations" (bisection steps)."""
    done: list[PointResult] = []
    sims = 0
    for vx, c, ks in tasks_for(points):
        pts, n = critical_points(plant_fmu, controller_fmu, vx, c, ks, **kw)
        done += pts
        sims += n
    out = _in_order(points, done)
    if stats is not None:
        stats.update(simulations=sims, evaluations=sum(r.n_runs for r in out))
    return out


#: The Dask tasks go through one trampoline. Recent dask schedulers unpickle the task graph, and an
#: existing scheduler (or worker) need not have truckroll installed, so a task function must not be
#: pickled as a reference to this module. The trampoline is compiled into a namespace that is no
#: importable module, which makes cloudpickle ship it by value; on the worker it puts the package's
#: parent directory on sys.path if truckroll is not importable there, imports this module and calls
#: one of its functions (results: plain data).
_TRAMPOLINE_SRC = """
def call_in_study(package_parent, func_name, args, kwargs):
    import importlib.util, sys
    if importlib.util.find_spec("truckroll") is None and package_parent not in sys.path:
        sys.path.insert(0, package_parent)
    import truckroll.crosswind
    return getattr(truckroll.crosswind, func_name)(*args, **kwargs)
"""
_trampoline_ns: dict = {"__name__": "crosswind_trampoline"}
exec(compile(_TRAMPOLINE_SRC, "<crosswind_trampoline>", "exec"), _trampoline_ns)
_call_in_study = _trampoline_ns["call_in_study"]


def _package_parent() -> str:
    return str(Path(__file__).resolve().parents[1])


def critical_points_dict(*args: Any, **kwargs: Any) -> dict:
    """critical_points(...) as plain data: what a Dask task returns."""
    pts, n = critical_points(*args, **kwargs)
    return {"points": [asdict(p) for p in pts], "simulations": n}


def point_from_dict(d: dict) -> PointResult:
    """The PointResult of asdict(PointResult)."""
    d = dict(d)
    d["runs"] = [RunRecord(**r) for r in d["runs"]]
    return PointResult(**d)


def run_dask(
    client,
    plant_fmu,
    controller_fmu,
    points,
    progress: Callable[[int, int, PointResult], None] | None = None,
    stats: dict | None = None,
    **kw,
) -> list[PointResult]:
    """Every point (vx_kmh, controller, criterion) on the cluster of `client`, results in the order
    of `points`: one task per (vx_kmh, controller) (`tasks_for`: longest first, in priority order).
    FMU paths go as absolute strings (the workers must see the same files); each worker process
    unzips them once (truckroll.cosim.unpack's per-process cache). `progress(done, total, point)` is
    called as the points come in; `stats` as in run_serial."""
    from distributed import as_completed

    plant, ctrl = str(Path(plant_fmu).resolve()), str(Path(controller_fmu).resolve())
    tasks = tasks_for(points)
    futures = [
        client.submit(
            _call_in_study,
            _package_parent(),
            "critical_points_dict",
            (plant, ctrl, vx, c, ks),
            kw,
            key=f"crosswind-{c}-{vx:g}-{i}",
            pure=False,
            priority=len(tasks) - i,
        )
        for i, (vx, c, ks) in enumerate(tasks)
    ]
    done: list[PointResult] = []
    sims = 0
    try:
        for f in as_completed(futures):
            d = f.result()
            sims += d["simulations"]
            for p in d["points"]:
                done.append(point_from_dict(p))
                if progress is not None:
                    progress(len(done), len(points), done[-1])
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    out = _in_order(points, done)
    if stats is not None:
        stats.update(simulations=sims, evaluations=sum(r.n_runs for r in out))
    return out


def extracted_fmus() -> int:
    """How many FMUs this process has unzipped (truckroll.cosim's cache): a diagnostic for the
    "each worker extracts the FMUs once" property, run on workers with `client.run` (which, like
    the tasks, needs this module importable there: see `extracted_per_worker`)."""
    return len(cosim._EXTRACTED)


def extracted_per_worker(client) -> dict[str, int]:
    """worker address -> number of FMUs that worker process has unzipped."""
    return client.run(_call_in_study, _package_parent(), "extracted_fmus", (), {})


def release_extracted_fmus() -> int:
    """Delete this process's unzipped FMUs and forget them (truckroll.cosim.release_unpacked): a Dask
    worker that its nanny terminates never reaches the package's atexit clean-up."""
    return cosim.release_unpacked()


def release_worker_fmus(client) -> dict[str, int]:
    """`release_extracted_fmus` on every worker of `client`: call it when the cluster is yours and
    the study is done (a later task would unzip again, nothing breaks)."""
    return client.run(_call_in_study, _package_parent(), "release_extracted_fmus", (), {})


def quasi_static_curve(vx_ref_kmh: float, vw_ref_kmh: float, vx_kmh: float) -> float | None:
    """A first-order reference, not a model of the run: the v_w with the same relative air speed
    V_rel^2 = v_x^2 + v_w^2 as (vx_ref, vw_ref), i.e. the same side force where the coefficient is
    saturated (attack angle >= 60 deg) and everything but the force magnitude is ignored."""
    d = vx_ref_kmh**2 + vw_ref_kmh**2 - vx_kmh**2
    return math.sqrt(d) if d > 0 else None
