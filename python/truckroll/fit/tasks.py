"""Dask tasks of the fit (one identification run, one closed-loop run), shipped through a trampoline
as truckroll.crosswind does: a function compiled outside any importable module, so cloudpickle
sends it by value; on the worker it puts the package's parent directory on the path if truckroll is
not installed there, and calls a function of this package."""

from __future__ import annotations

import sys
import time
from pathlib import Path

_SRC = """
def call_in_fit(package_parent, module, func, args, kwargs):
    import importlib, importlib.util, sys
    if importlib.util.find_spec("truckroll") is None and package_parent not in sys.path:
        sys.path.insert(0, package_parent)
    return getattr(importlib.import_module(module), func)(*args, **kwargs)
"""
_ns: dict = {"__name__": "fit_trampoline"}
exec(compile(_SRC, "<fit_trampoline>", "exec"), _ns)
call_in_fit = _ns["call_in_fit"]
PACKAGE_PARENT = str(Path(__file__).resolve().parents[2])


def run_all(client, jobs, label: str, log=print) -> list:
    """Run jobs [(module, func, args, kwargs, name)] on the client (None: in this process), results in
    order, a progress line per finished job."""
    t0 = time.perf_counter()
    n = len(jobs)
    if client is None:
        out = []
        for i, (mod, func, a, kw, name) in enumerate(jobs):
            out.append(call_in_fit(PACKAGE_PARENT, mod, func, a, kw))
            log(f"[{label} {i + 1}/{n}] {name} done ({time.perf_counter() - t0:.1f} s)")
        return out
    from distributed import as_completed

    futs = [client.submit(call_in_fit, PACKAGE_PARENT, mod, func, a, kw, key=f"fit-{label}-{i}-{name}", pure=False)
            for i, (mod, func, a, kw, name) in enumerate(jobs)]
    index = {f.key: i for i, f in enumerate(futs)}
    done = 0
    for f in as_completed(futs):
        done += 1
        if f.status == "error":
            for g in futs:
                g.cancel()
            f.result()  # raises the task's exception here
        log(f"[{label} {done}/{n}] {jobs[index[f.key]][4]} done ({time.perf_counter() - t0:.1f} s)")
        sys.stdout.flush()
    return [f.result() for f in futs]
