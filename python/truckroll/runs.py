"""A per-process cache of scenario runs, so that the test modules share the 15-s closed-loop runs."""

from __future__ import annotations

import json
import time
from pathlib import Path

from . import cosim, metrics
from .scenarios import CONTROLLER_BY_NAME, SCENARIOS

_CACHE: dict[tuple, tuple[dict, dict]] = {}


def _fmu_key(p) -> tuple:
    st = Path(p).stat()
    return (str(Path(p).resolve()), st.st_size, st.st_mtime_ns)


def get(
    plant_fmu, controller_fmu, scenario: str, controller: str, t_end: float = 15.0, plant_params: dict | None = None
) -> tuple[dict, dict]:
    """(run, metrics) of one scenario x controller row, computed once per process."""
    key = (
        _fmu_key(plant_fmu),
        _fmu_key(controller_fmu),
        scenario,
        controller,
        t_end,
        json.dumps(plant_params or {}, sort_keys=True),
    )
    hit = _CACHE.get(key)
    if hit is None:
        scen = SCENARIOS[scenario]
        t0 = time.perf_counter()
        run = cosim.run_closed_loop(
            plant_fmu, controller_fmu, scen, CONTROLLER_BY_NAME[controller], t_end=t_end, plant_params=plant_params
        )
        m = metrics.compute(run, scen, controller)
        m["wall_s"] = time.perf_counter() - t0
        hit = (run, m)
        _CACHE[key] = hit
    return hit
