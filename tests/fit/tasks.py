"""Dask tasks of the fit (one identification run, one closed-loop run), shipped through a trampoline
as tests/study/crosswind.py does: a function compiled outside any importable module, so cloudpickle
sends it by value, which puts tests/ on the worker's path and calls a function of this package."""

from __future__ import annotations

import sys
import time
from pathlib import Path

_SRC = """
def call_in_fit(tests_dir, module, func, args, kwargs):
    import importlib, sys
    if tests_dir not in sys.path:
        sys.path.insert(0, tests_dir)
    return getattr(importlib.import_module(module), func)(*args, **kwargs)
"""
_ns: dict = {"__name__": "fit_trampoline"}
exec(compile(_SRC, "<fit_trampoline>", "exec"), _ns)
call_in_fit = _ns["call_in_fit"]
TESTS_DIR = str(Path(__file__).resolve().parents[1])


def run_all(client, jobs, label: str, log=print) -> list:
    """Run jobs [(module, func, args, kwargs, name)] on the client (None: in this process), results in
    order, a progress line per finished job."""
    t0 = time.perf_counter()
    n = len(jobs)
    if client is None:
        out = []
        for i, (mod, func, a, kw, name) in enumerate(jobs):
            out.append(call_in_fit(TESTS_DIR, mod, func, a, kw))
            log(f"[{label} {i + 1}/{n}] {name} done ({time.perf_counter() - t0:.1f} s)")
        return out
    from distributed import as_completed

    futs = [client.submit(call_in_fit, TESTS_DIR, mod, func, a, kw, key=f"fit-{label}-{i}-{name}", pure=False)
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
