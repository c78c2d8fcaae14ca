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


def grid(speeds_kmh: Iterable[float], controllers: Sequence[str]) -> list[tuple[float, str]]:
    """The study's points, controller-major within each speed (the order of the outputs)."""
    return [(float(v), c) for v in speeds_kmh for c in controllers]


def run_serial(plant_fmu, controller_fmu, points, **kw) -> list[PointResult]:
    """Every point in this process, in order."""
    return [critical_point(plant_fmu, controller_fmu, vx, c, **kw) for vx, c in points]


def run_dask(client, plant_fmu, controller_fmu, points, **kw) -> list[PointResult]:
    """Every point as one task on the Dask cluster of `client`, results in the order of `points`.

    The workers must be able to import `study` and `harness` (tests/ on their path): the caller
    adds it with `client.run(site.addsitedir, tests_dir)` (see crosswind_study.py)."""
    futures = [
        client.submit(
            critical_point, str(plant_fmu), str(controller_fmu), vx, c, key=f"crosswind-{c}-{vx:g}-{i}", pure=False, **kw
        )
        for i, (vx, c) in enumerate(points)
    ]
    return client.gather(futures)


def extracted_fmus() -> int:
    """How many FMUs this process has unzipped (harness.cosim's cache): a diagnostic for the
    "each worker extracts the FMUs once" property, run on workers with `client.run`."""
    return len(cosim._EXTRACTED)


def quasi_static_curve(vx_ref_kmh: float, vw_ref_kmh: float, vx_kmh: float) -> float | None:
    """A first-order reference, not a model of the run: the v_w with the same relative air speed
    V_rel^2 = v_x^2 + v_w^2 as (vx_ref, vw_ref), i.e. the same side force where the coefficient is
    saturated (attack angle >= 60 deg) and everything but the force magnitude is ignored."""
    d = vx_ref_kmh**2 + vw_ref_kmh**2 - vx_kmh**2
    return math.sqrt(d) if d > 0 else None
