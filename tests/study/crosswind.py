"""Critical crosswind speed against vehicle speed, for the OFF / LQC / MPC rows.

The critical crosswind speed at a vehicle speed v_x0 is the lowest lateral wind speed v_w of a step
wind at t = 2 s (plant wind_profile 1, as in S1) with which a wheel lifts within the horizon. Two
criteria (`criterion`):
- "lift" (default): the plant's Boolean output `wheel_lift` is set at some communication point (one
  wheel's clamped vertical load is zero; the earliest sign of rollover, one axle can lift first);
- "ltr": |LTR| >= 1 at some communication point (a whole side has unloaded, eq. 15).

Everything else is S1 (harness.scenarios): sensor noise with its fixed seed, the controller row's
configuration (harness.scenarios.CONTROLLER_BY_NAME) and S1's Q-filters for its kind. Only the plant's
vx0 and wind_v0 change; the controller's internal model is scheduled on its measured input vx, so it
needs no parameter change.

Bisection per point on [lo, hi] (default 0 .. 300 km/h) down to `tol` (default 1 km/h): the upper end
is run first (no lift there: status "no_lift_in_bracket", no number); then mid-points, each
halving the bracket, until hi - lo <= tol. The result `v_crit_kmh` is the final hi, the lowest tested
speed that lifted; the threshold lies in (lo, hi]. Bisection assumes that lifting is monotone in v_w
at fixed v_x0 (true of the side force F_w = 1/2 rho C_y S (v_x^2 + v_w^2) s(atan(v_w/v_x)), which grows
with v_w; for the controlled truck it is an assumption, and every run is kept in `runs` so a reader
can check it). A run that lifts stops at the first lifting communication point (harness hook), so
only the non-lifting runs last the whole horizon.

Runs are deterministic (fixed noise seed; the FMUs hold no global state), so a point computed on a
Dask worker equals the same point computed serially, bit for bit.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from harness import cosim
from harness.scenarios import CONTROLLER_BY_NAME, KMH, SCENARIOS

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


class _Lifted(Exception):
    """Raised from the harness hook to end a run at the first lifting communication point."""

    def __init__(self, t: float, ltr: float):
        super().__init__(t)
        self.t = t
        self.ltr = ltr


@dataclass
class RunRecord:
    """One closed-loop run of a bisection."""

    v_w_kmh: float
    lifted: bool
    t_lift: float | None  # first communication point with the criterion met [s]
    peak_abs_ltr: float  # over the simulated part of the run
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


def run_once(
    plant_fmu,
    controller_fmu,
    vx_kmh: float,
    v_w_kmh: float,
    controller: str,
    t_end: float,
    dt: float = 0.01,
    criterion: str = "lift",
    wind_t0: float = 2.0,
) -> RunRecord:
    """One S1-like run with a step wind v_w at wind_t0 at vehicle speed vx; stops at the first lift."""
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, not {criterion!r}")
    if not (math.isfinite(vx_kmh) and vx_kmh > 0 and math.isfinite(v_w_kmh) and v_w_kmh >= 0):
        raise ValueError(f"need vx > 0 and v_w >= 0 (vx={vx_kmh}, v_w={v_w_kmh} km/h)")
    scen = SCENARIOS["S1"]
    cfg = CONTROLLER_BY_NAME[controller]
    params = {"vx0": vx_kmh * KMH, "wind_profile": 1, "wind_t0": wind_t0, "wind_v0": v_w_kmh * KMH}
    state = {"get": None, "peak": 0.0, "flag": False}

    def met(ltr: float, lift: float) -> bool:
        return lift != 0.0 if criterion == "lift" else abs(ltr) >= 1.0

    def hook(k, t, plant, ctrl):
        if state["get"] is None:
            state["get"] = plant.getter(["LTR", "wheel_lift"])
        ltr, lift = state["get"]()
        state["peak"] = max(state["peak"], abs(ltr))
        state["flag"] = state["flag"] or lift != 0.0
        if met(ltr, lift):
            raise _Lifted(t, ltr)

    try:
        res = cosim.run_closed_loop(
            plant_fmu, controller_fmu, scen, cfg, t_end=t_end, dt=dt, plant_params=params, hook=hook, logging_on=False
        )
    except _Lifted as e:
        return RunRecord(v_w_kmh, True, e.t, state["peak"], state["flag"])
    # the hook saw t_0 .. t_{N-1}; the log also has t_N
    ltr, lift = res["LTR"], res["wheel_lift"]
    peak = max(state["peak"], float(abs(ltr[-1])))
    hit = [i for i in range(len(ltr)) if met(float(ltr[i]), float(lift[i]))]
    t_lift = float(res["time"][hit[0]]) if hit else None
    return RunRecord(v_w_kmh, bool(hit), t_lift, peak, state["flag"] or bool(lift.any()))


def critical_point(
    plant_fmu,
    controller_fmu,
    vx_kmh: float,
    controller: str,
    lo_kmh: float = 0.0,
    hi_kmh: float = 300.0,
    tol_kmh: float = 1.0,
    t_end: float = 15.0,
    dt: float = 0.01,
    criterion: str = "lift",
) -> PointResult:
    """Bisection for the critical crosswind speed at one vehicle speed (see the module docstring).

    This is the unit of work of the study (one Dask task): the FMUs are passed as paths and each
    process unzips them once (harness.cosim.unpack caches by path, size and mtime)."""
    if not (0.0 <= lo_kmh < hi_kmh and tol_kmh > 0 and all(map(math.isfinite, (lo_kmh, hi_kmh, tol_kmh)))):
        raise ValueError(f"need 0 <= lo < hi and tol > 0 (lo={lo_kmh}, hi={hi_kmh}, tol={tol_kmh})")
    if controller not in CONTROLLER_BY_NAME:
        raise ValueError(f"unknown controller {controller!r} (known: {', '.join(CONTROLLER_BY_NAME)})")
    wall0 = time.perf_counter()
    runs: list[RunRecord] = []

    def lifts(v: float) -> bool:
        r = run_once(plant_fmu, controller_fmu, vx_kmh, v, controller, t_end, dt, criterion)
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
    return PointResult(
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


def grid(speeds_kmh: Iterable[float], controllers: Sequence[str], criteria: Sequence[str] = ("lift",)) -> list[tuple]:
    """The study's points (vx_kmh, controller, criterion): criterion-major, then speed, then controller."""
    return [(float(v), c, k) for k in criteria for v in speeds_kmh for c in controllers]


def run_serial(plant_fmu, controller_fmu, points, **kw) -> list[PointResult]:
    """Every point (vx_kmh, controller, criterion) in this process, in order."""
    return [critical_point(plant_fmu, controller_fmu, vx, c, criterion=k, **kw) for vx, c, k in points]


#: The Dask tasks go through one trampoline. Recent dask schedulers unpickle the task graph, and an
#: existing scheduler (or worker) need not have tests/ on its path, so a task function must not be
#: pickled as a reference to this module. The trampoline is compiled into a namespace that is no
#: importable module, which makes cloudpickle ship it by value; on the worker it puts tests/ on
#: sys.path, imports this module and calls one of its functions (results: plain data).
_TRAMPOLINE_SRC = """
def call_in_study(tests_dir, func_name, args, kwargs):
    import sys
    if tests_dir not in sys.path:
        sys.path.insert(0, tests_dir)
    import study.crosswind
    return getattr(study.crosswind, func_name)(*args, **kwargs)
"""
_trampoline_ns: dict = {"__name__": "crosswind_trampoline"}
exec(compile(_TRAMPOLINE_SRC, "<crosswind_trampoline>", "exec"), _trampoline_ns)
_call_in_study = _trampoline_ns["call_in_study"]


def _tests_dir() -> str:
    return str(Path(__file__).resolve().parents[1])


def critical_point_dict(*args, **kwargs) -> dict:
    """asdict(critical_point(...)): what a Dask task returns."""
    return asdict(critical_point(*args, **kwargs))


def point_from_dict(d: dict) -> PointResult:
    """The PointResult of asdict(PointResult)."""
    d = dict(d)
    d["runs"] = [RunRecord(**r) for r in d["runs"]]
    return PointResult(**d)


def run_dask(client, plant_fmu, controller_fmu, points, **kw) -> list[PointResult]:
    """Every point (vx_kmh, controller, criterion) as one task on the cluster of `client`, results in
    the order of `points`. FMU paths go as absolute strings (the workers must see the same files);
    each worker process unzips them once (harness.cosim.unpack's per-process cache)."""
    plant, ctrl = str(Path(plant_fmu).resolve()), str(Path(controller_fmu).resolve())
    futures = [
        client.submit(
            _call_in_study,
            _tests_dir(),
            "critical_point_dict",
            (plant, ctrl, vx, c),
            dict(kw, criterion=k),
            key=f"crosswind-{k}-{c}-{vx:g}-{i}",
            pure=False,
        )
        for i, (vx, c, k) in enumerate(points)
    ]
    return [point_from_dict(d) for d in client.gather(futures)]


def extracted_fmus() -> int:
    """How many FMUs this process has unzipped (harness.cosim's cache): a diagnostic for the
    "each worker extracts the FMUs once" property, run on workers with `client.run` (which, like
    the tasks, needs this module importable there: see `extracted_per_worker`)."""
    return len(cosim._EXTRACTED)


def extracted_per_worker(client) -> dict[str, int]:
    """worker address -> number of FMUs that worker process has unzipped."""
    return client.run(_call_in_study, _tests_dir(), "extracted_fmus", (), {})


def release_extracted_fmus() -> int:
    """Delete this process's unzipped FMUs and forget them (harness.cosim.release_unpacked): a Dask
    worker that its nanny terminates never reaches the harness's atexit clean-up."""
    return cosim.release_unpacked()


def release_worker_fmus(client) -> dict[str, int]:
    """`release_extracted_fmus` on every worker of `client`: call it when the cluster is yours and
    the study is done (a later task would unzip again, nothing breaks)."""
    return client.run(_call_in_study, _tests_dir(), "release_extracted_fmus", (), {})


def quasi_static_curve(vx_ref_kmh: float, vw_ref_kmh: float, vx_kmh: float) -> float | None:
    """A first-order reference, not a model of the run: the v_w with the same relative air speed
    V_rel^2 = v_x^2 + v_w^2 as (vx_ref, vw_ref), i.e. the same side force where the coefficient is
    saturated (attack angle >= 60 deg) and everything but the force magnitude is ignored."""
    d = vx_ref_kmh**2 + vw_ref_kmh**2 - vx_kmh**2
    return math.sqrt(d) if d > 0 else None
