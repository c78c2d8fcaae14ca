#!/usr/bin/env python3
"""The MPC QPs of a closed loop, solved by OSQP, quadprog and Clarabel's Python package, against our
Rust Clarabel path (timings and solutions from the dump of `qp_trace`).

The dump (JSON lines, `cargo run --release -p rollover-tools --bin qp_trace -- --out FILE`) holds per
problem the fixed P (dense, symmetric) and A, and per closed-loop sample the q and b of the QP that
Clarabel solved (`min 1/2 x'Px + q'x  s.t.  A x <= b`), the shift z_c (the MPC's first move is
u0 = clamp(z_c + x)[:nu] into the input bounds), our solution, our first move and our times.

All solvers run in this one process, one after another, on the same QPs:

- OSQP (`osqp`): set up once per problem (P, A fixed, l = -inf, u = b), per QP `update(q, u)` and a
  solve warm-started from the previous QP's primal/dual (OSQP's default), eps_abs = eps_rel = 1e-6,
  polish on.
- quadprog (`quadprog.solve_qp`, dense Goldfarb-Idnani): min 1/2 x'Gx - a'x s.t. C'x >= b0 with
  G = P, a = -q, C = -A', b0 = -b. No setup to reuse: every call factorises P.
- Rust Clarabel, scaled (exp.): from the dump, qp_trace's experiment (the same QP with every input
  variable scaled to its bound; not what the MPC runs).
- Clarabel Python (`clarabel`): set up once per problem with the settings of the dump's tuning
  (tol, max_iter, iterative refinement, static regularisation, equilibration, presolve off) and, like
  the Rust MPC, updated with `update(q=, b=)` per QP.

Times: `time.perf_counter_ns` around the solve call (OSQP/Clarabel: update + solve, which is what the
Rust `t_clarabel_s` measures too). Each QP is solved `--repeat` times per solver and the minimum is
kept (the machine is shared; the minimum removes preemption, same as the Rust side's repeats). Python
call overhead is measured separately: an empty Python function call, and each solver on a trivial
1-variable QP (`min 1/2 x^2 s.t. x <= 1`), reported as its own row, so that the ratio of a Python
solver to ours can be read with and without that fixed cost.

The shipped MPC (`fast` in the dump: shortcuts on, the unconstrained optimum or the last active set
certified by its KKT conditions instead of a Clarabel call) is a row of its own, with the count of the QPs it
certified and, on those, its first move against quadprog's (the independent exact solver).

Agreement: max over QPs of |u0_solver - u0_ours| per input (u0 = clamp(z_c + x)[:nu]), absolute and
divided by the input's range u_max - u_min (the ARS+DBC inputs mix rad and N m). The exact solvers
(quadprog: active set, exact up to rounding; Clarabel: interior point to 1e-8) must agree within
`--tol-du0` (default 1e-4 of the range, 0.004 deg of front steer; the MPC module documents our first
move within 1.5e-5 rad of a 1e-10 reference) and never fail, else the script exits 1. OSQP is a
first-order method stopped at eps 1e-6: its disagreement and its failures (status other than
"solved", e.g. the iteration limit) are reported, not asserted.

Run: python -m truckroll.bench_qp_solvers DUMP [--repeat 3] [--limit N] [--json OUT]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp


def load_dump(path: str | Path):
    """{problem name: {"header": dict, "qps": [dict, ...]}} in file order."""
    probs: dict[str, dict] = {}
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            rec = json.loads(line)
            if rec["kind"] == "problem":
                probs[rec["name"]] = {"header": rec, "qps": []}
            elif rec["kind"] == "qp":
                probs[rec["problem"]]["qps"].append(rec)
    if not probs:
        raise SystemExit(f"{path}: no problems in the dump")
    return probs


def input_bounds(header):
    """Bounds on the MPC part u (u_offset is 0 in the dump's offset-free runs)."""
    s = header["settings"]
    return np.array(s["u_min"], float), np.array(s["u_max"], float)


def first_move(header, zc, x):
    nu = header["nu"]
    lo, hi = input_bounds(header)
    return np.clip(np.asarray(zc[:nu]) + np.asarray(x[:nu]), lo, hi)


# --------------------------------------------------------------------------------------------------
# Solvers: each is a class with setup(P, A, q, b) and solve(q, b) -> (x, ok)
# --------------------------------------------------------------------------------------------------


class Osqp:
    name = "OSQP"

    def __init__(self, P, A, q, b, tuning):
        import osqp

        self.osqp = osqp
        self.m = A.shape[0]
        self.s = osqp.OSQP()
        self.s.setup(
            P=sp.csc_matrix(np.triu(P)),
            q=np.asarray(q, float),
            A=sp.csc_matrix(A),
            l=np.full(self.m, -np.inf),
            u=np.asarray(b, float),
            eps_abs=1e-6,
            eps_rel=1e-6,
            polishing=True,
            warm_starting=True,
            verbose=False,
        )

    def solve(self, q, b):
        self.s.update(q=q, u=b)
        r = self.s.solve()
        self.last_status = r.info.status
        ok = r.info.status_val == 1  # "solved" (not "solved inaccurate", not max-iter)
        return r.x, ok


class Quadprog:
    name = "quadprog"

    def __init__(self, P, A, q, b, tuning):
        import quadprog

        self.qp = quadprog
        self.G = np.ascontiguousarray(P, float)
        self.C = np.ascontiguousarray(-np.asarray(A, float).T)

    def solve(self, q, b):
        try:
            x = self.qp.solve_qp(self.G, -q, self.C, -b, 0)[0]
            return x, True
        except ValueError:
            return np.full(self.G.shape[0], np.nan), False


class ClarabelPy:
    name = "Clarabel (Python)"

    def __init__(self, P, A, q, b, tuning):
        import clarabel

        self.cl = clarabel
        st = clarabel.DefaultSettings()
        st.verbose = False
        st.presolve_enable = False
        st.input_sparse_dropzeros = False
        st.max_iter = int(tuning["max_iter"])
        st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = float(tuning["tol"])
        st.iterative_refinement_enable = bool(tuning["iterative_refinement"])
        # the Rust MPC switches static regularisation back on when P is not positive definite
        pd = bool(np.all(np.linalg.eigvalsh(P) > 0))
        st.static_regularization_enable = bool(tuning["static_regularization"]) or not pd
        st.equilibrate_enable = bool(tuning["equilibration"])
        self.s = clarabel.DefaultSolver(
            sp.csc_matrix(np.triu(P)),
            np.asarray(q, float),
            sp.csc_matrix(A),
            np.asarray(b, float),
            [clarabel.NonnegativeConeT(A.shape[0])],
            st,
        )

    def solve(self, q, b):
        self.s.update(q=q, b=b)
        sol = self.s.solve()
        ok = str(sol.status) in ("Solved", "AlmostSolved")
        return np.asarray(sol.x), ok


SOLVERS = (Osqp, Quadprog, ClarabelPy)
#: solvers that solve to the optimum (active set) or to 1e-8 (interior point): they must agree with ours
EXACT = ("quadprog", "Clarabel (Python)", "Rust Mpc::solve, shortcuts")


class _QuietStdout:
    """Send stdout to /dev/null: OSQP 1.x prints "Polishing not needed ..." even with verbose off. One fd swap around a solver's whole loop, so the timed calls are unaffected;
    the C stdio buffer is flushed before the swap back (else it would reach the terminal later)."""

    def __enter__(self):
        sys.stdout.flush()
        _libc_fflush()
        self.saved = os.dup(1)
        self.null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.null, 1)
        # OSQP's Python module prints through sys.stdout (PySys_WriteStdout): swap that too
        self.py_saved = sys.stdout
        sys.stdout = _Null()

    def __exit__(self, *exc):
        sys.stdout = self.py_saved
        sys.stdout.flush()
        _libc_fflush()
        os.dup2(self.saved, 1)
        os.close(self.saved)
        os.close(self.null)


class _Null:
    def write(self, s):
        return len(s)

    def flush(self):
        pass


def _libc_fflush() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


def canonical_q(header):
    q = np.zeros(header["n"])
    # the slacks follow the Hc * nu inputs (one, or one per horizon point: settings.per_point_slack)
    q[header["nu"] * header["hc"]:] = header["settings"]["slack_linear"]
    return q


def overhead_ns(repeat: int = 2000) -> dict[str, float]:
    """Median ns of an empty Python call and of each solver on a 1-variable QP."""
    out: dict[str, float] = {}

    def empty():
        return None

    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        empty()
        ts.append(time.perf_counter_ns() - t0)
    out["empty Python call"] = float(np.median(ts))
    P = np.array([[1.0]])
    A = np.array([[1.0]])
    q = np.array([0.0])
    b = np.array([1.0])
    tun = {"max_iter": 100, "tol": 1e-8, "iterative_refinement": False, "static_regularization": False, "equilibration": True}
    for cls in SOLVERS:
        with _QuietStdout():
            s = cls(P, A, q, b, tun)
            ts = []
            for _ in range(repeat // 4):
                t0 = time.perf_counter_ns()
                s.solve(q, b)
                ts.append(time.perf_counter_ns() - t0)
        out[cls.name] = float(np.median(ts))
    return out


def pct(v, p):
    return float(np.percentile(np.asarray(v, float), p)) if len(v) else math.nan


def bench(probs, repeat: int = 3, limit: int | None = None):
    """Solve every QP with every solver.

    Returns {problem: {solver: {"t": [ns per QP], "du0": [|u0 - u0_ours| per input, None on failure],
    "fail": n}, "_range": input ranges, "_check_du0": rebuilt-QP check, "_iters": our iterations}}.
    """
    res: dict[str, dict] = {}
    for name, pr in probs.items():
        h = pr["header"]
        P = np.asarray(h["P"], float)
        A = np.asarray(h["A"], float)
        qps = pr["qps"][:limit] if limit else pr["qps"]
        data = [(np.asarray(r["q"], float), np.asarray(r["b"], float)) for r in qps]
        zero = np.zeros(h["nu"])
        lo, hi = input_bounds(h)
        entry: dict[str, object] = {
            "Rust Clarabel (update+solve)": {
                "t": [min(r["t_clarabel_s"]) * 1e9 for r in qps],
                "du0": [zero] * len(qps),
                "fail": 0,
            },
            "Rust Mpc::solve (fill+solve)": {
                "t": [min(np.atleast_1d(r["t_mpc_s"])) * 1e9 for r in qps],
                "du0": [zero] * len(qps),
                "fail": sum(r["status"] == "Failed" for r in qps),
            },
            "_range": hi - lo,
            "_check_du0": max((r["check_du0"] for r in qps), default=0.0),
            "_iters": [r["iterations"] for r in qps],
        }
        if qps and "fast" in qps[0]:
            # the shipped MPC (shortcuts: certified optimum without Clarabel where the KKT check passes)
            entry["Rust Mpc::solve, shortcuts"] = {
                "t": [min(r["fast"]["t_s"]) * 1e9 for r in qps],
                "du0": [np.abs(np.asarray(r["fast"]["u0"], float) - np.asarray(r["u0"], float)) for r in qps],
                "fail": sum(r["fast"]["status"] == "Failed" for r in qps),
            }
        if qps and "scaled" in qps[0]:
            # qp_trace's experiment: our Clarabel on the same QP with the inputs scaled to their bounds
            # (its first-move difference is recorded as a fraction of the range, max over the inputs)
            entry["Rust Clarabel, scaled (exp.)"] = {
                "t": [min(r["scaled"]["t_s"]) * 1e9 for r in qps],
                "du0": [np.full(h["nu"], r["scaled"]["du0_rel_range"]) * (hi - lo) for r in qps],
                "fail": sum(r["scaled"]["status"] not in ("Solved", "AlmostSolved") for r in qps),
            }
        for cls in SOLVERS:
            with _QuietStdout():
                entry[cls.name] = _bench_one(cls, h, P, A, data, qps, repeat)
        entry["_certified"] = _certified_vs(entry.get("quadprog"), qps, hi - lo)
        res[name] = entry
    return res


def _certified_vs(qp_entry, qps, rng):
    """The shipped MPC's certified first moves (0 iterations: no Clarabel call) against quadprog's, as a
    fraction of the input range: {"n": certified QPs, "max_du0_rel_range": max over them}."""
    if qp_entry is None or not qps or "fast" not in qps[0]:
        return {"n": 0, "max_du0_rel_range": math.nan}
    worst, n = 0.0, 0
    for r, u0 in zip(qps, qp_entry["u0"]):
        if r["fast"]["iterations"] != 0 or u0 is None:
            continue
        n += 1
        worst = max(worst, float(np.max(np.abs(u0 - np.asarray(r["fast"]["u0"], float)) / rng)))
    return {"n": n, "max_du0_rel_range": worst if n else math.nan}


def _bench_one(cls, h, P, A, data, qps, repeat):
    """One solver over one problem's QPs: set up once, then (update +) solve per QP, min of repeats."""
    b0 = data[0][1] if data else np.ones(A.shape[0])
    s = cls(P, A, canonical_q(h), b0, h["tuning"])
    ts, du, u0s, fail = [], [], [], 0
    for (q, b), r in zip(data, qps):
        best = math.inf
        x, ok = None, False
        for _ in range(repeat):
            t0 = time.perf_counter_ns()
            x, ok = s.solve(q, b)
            best = min(best, time.perf_counter_ns() - t0)
        ts.append(best)
        if not ok or x is None or not np.all(np.isfinite(x)):
            fail += 1
            du.append(None)
            u0s.append(None)
            continue
        u0 = first_move(h, r["zc"], x)
        u0s.append(u0)
        du.append(np.abs(u0 - np.asarray(r["u0"], float)))
    return {"t": ts, "du0": du, "u0": u0s, "fail": fail}


def summarize(res, oh):
    """Per problem and solver: n, median/p99/max [us], ratios to the Rust Clarabel solve, agreement."""
    ref = "Rust Clarabel (update+solve)"
    out: dict[str, dict] = {}
    for pname, entry in res.items():
        rng = entry["_range"]
        rmed, rp99 = pct(entry[ref]["t"], 50), pct(entry[ref]["t"], 99)
        rows = {}
        for sname, e in entry.items():
            if sname.startswith("_"):
                continue
            t = e["t"]
            ok = [d for d in e["du0"] if d is not None]
            mdu = np.max(np.vstack(ok), axis=0) if ok else np.full(len(rng), np.nan)
            med = pct(t, 50)
            rows[sname] = {
                "n": len(t),
                "median_us": med / 1e3,
                "p99_us": pct(t, 99) / 1e3,
                "max_us": (max(t) / 1e3) if t else math.nan,
                "ratio_median": med / rmed,
                "ratio_p99": pct(t, 99) / rp99,
                "ratio_median_minus_overhead": (med - oh.get(sname, 0.0)) / rmed,
                "max_du0": [float(v) for v in mdu],
                "max_du0_rel_range": float(np.max(mdu / rng)),
                "fails": e["fail"],
            }
        out[pname] = {
            "solvers": rows,
            "certified": entry.get("_certified", {"n": 0, "max_du0_rel_range": math.nan}),
            "check_du0": entry["_check_du0"],
            "iterations_median": float(np.median(entry["_iters"])) if entry["_iters"] else math.nan,
            "iterations_max": max(entry["_iters"], default=0),
        }
    return out


def report(summ, oh, file=sys.stdout, tol=1e-4):
    """Prints the table; returns the (problem, solver, value) that break the agreement check."""
    bad = []
    print("MPC QPs of the closed loops, every solver on the same QPs, one process (min of repeats per QP)", file=file)
    print("Python call overhead (median): " + ", ".join(f"{k} {v / 1e3:.1f} us" for k, v in oh.items()), file=file)
    print(
        f"{'problem':<8} {'solver':<29} {'n':>4} {'med us':>8} {'p99 us':>8} {'max us':>8} {'x med':>6} "
        f"{'x p99':>6} {'x med-ovh':>9} {'max|du0|/range':>14} {'fails':>5}",
        file=file,
    )
    for pname, ps in summ.items():
        for sname, r in ps["solvers"].items():
            print(
                f"{pname:<8} {sname:<29} {r['n']:>4} {r['median_us']:>8.1f} {r['p99_us']:>8.1f} {r['max_us']:>8.1f} "
                f"{r['ratio_median']:>6.2f} {r['ratio_p99']:>6.2f} {r['ratio_median_minus_overhead']:>9.2f} "
                f"{r['max_du0_rel_range']:>14.1e} {r['fails']:>5}",
                file=file,
            )
            if sname in EXACT and (r["fails"] or not r["max_du0_rel_range"] <= tol):
                bad.append((pname, sname, r["max_du0_rel_range"], r["fails"]))
        cert = ps["certified"]
        if cert["n"] and not cert["max_du0_rel_range"] <= tol:
            bad.append((pname, "certified vs quadprog", cert["max_du0_rel_range"], 0))
        print(
            f"{pname:<8} shipped MPC: {cert['n']} of {ps['solvers'].get('Rust Mpc::solve, shortcuts', {}).get('n', 0)} "
            f"QPs certified without Clarabel, first move vs quadprog's max {cert['max_du0_rel_range']:.1e} of the range",
            file=file,
        )
        print(
            f"{pname:<8} max|du0| per input (abs): "
            + "; ".join(f"{s} {', '.join(f'{v:.1e}' for v in r['max_du0'])}" for s, r in ps["solvers"].items() if not s.startswith("Rust"))
            + f"; rebuilt QP vs Mpc::solve {ps['check_du0']:.1e}; our iterations median {ps['iterations_median']:.0f} max {ps['iterations_max']}",
            file=file,
        )
    print("x = ratio to the Rust Clarabel update+solve (>1: slower than ours); x med-ovh: the solver's median minus", file=file)
    print("its 1-variable-QP call time, over ours. du0: first move vs ours, divided by the input's range u_max - u_min.", file=file)
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dump", help="JSON lines from the qp_trace bin")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--limit", type=int, default=None, help="at most this many QPs per problem")
    ap.add_argument("--tol-du0", type=float, default=1e-4, help="agreement bound on |du0| / input range")
    ap.add_argument("--json", default=None, help="write the summary as JSON here")
    a = ap.parse_args(argv)
    probs = load_dump(a.dump)
    oh = overhead_ns()
    res = bench(probs, repeat=a.repeat, limit=a.limit)
    summ = summarize(res, oh)
    bad = report(summ, oh, tol=a.tol_du0)
    if a.json:
        summ["_overhead_us"] = {k: v / 1e3 for k, v in oh.items()}
        Path(a.json).write_text(json.dumps(summ, indent=1))
    for p, s, d, f in bad:
        print(f"DISAGREE: {p} {s}: max|du0|/range {d:.2e} (bound {a.tol_du0:.0e}), {f} failed solves", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
