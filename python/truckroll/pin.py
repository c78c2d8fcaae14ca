#!/usr/bin/env python3
"""Pinned figures: the committed baseline of what we report (tests/baseline/metrics.json) and the
tolerance each figure may move by before the pinned-figure test (tests/test_pinned_figures.py) fails.

    python -m truckroll.pin                       # compare results/metrics.json with the baseline
    python -m truckroll.pin --write               # re-pin: rewrite the baseline, print what moved
    python -m truckroll.pin --metrics DIR/metrics.json [--baseline FILE]
    python -m truckroll.pin --study results/crosswind_study.json   # re-pin the study the docs quote

`make pin` runs `make reproduce` and then `--write` (and regenerates the docs from the new
baseline, truckroll.gen_docs). Nothing here knows today's rows, scenarios or numbers: every row of
metrics.json (scenario x controller) and every figure in it is pinned, except the wall-clock ones
(UNPINNED). A row or figure that appears or disappears is a difference, as is a figure that moves
beyond its tolerance.

Tolerances (|new - old| <= max(REL * |old|, floor)), REL = 2 %:
the closed loop is deterministic (fixed noise seeds, the same FMUs give the same bits), so on one
machine a rerun repeats exactly; the tolerance is for what a different compiler, CPU or libm may move
(last-bit differences that a 15 s nonlinear closed loop with a solver in it amplifies), and is far
below what a physics or tuning change moves (the audit's mutations moved figures by 10-30 %). The
absolute floors keep figures near zero from failing on noise-level changes, each about a tenth of
the resolution at which we read the figure:
- LTR figures (peak/mean/RMS/final LTR, over- and undershoot): 0.005, a tenth of the 0.05 settling
  band and half the last digit of the reported 0.xx figures.
- settling time: 0.02 s, two communication steps (it is measured on the 0.01 s grid).
- lift_s: absolute 0.02 s only (no relative part): it is a count of 0.01 s samples with a wheel
  lifted, and a wheel that lifts two samples longer is a change worth seeing.
- booleans (settled, lane_kept), integers (solver_failures) and the observer window: exact.
- angles: 0.05 deg (steer, bank-estimate error), rates 0.5 deg/s, heading 0.5 deg.
- lengths (RMS lateral error, Y figures): 0.02 m. Lateral acceleration: 0.02 m/s^2.
- relative observer error: 0.005 (half a percentage point). Forces: 10 N. Brake torques: 5 N m.
- anything else numeric: 2 % with a floor of 1e-6.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import subprocess
import sys
from pathlib import Path

from truckroll.paths import BASELINE_DIR, REPO_ROOT

REPO = REPO_ROOT
BASELINE = BASELINE_DIR / "metrics.json"
RESULTS = REPO / "results" / "metrics.json"

REL = 0.02
#: wall-clock figures: machine load, not behaviour
UNPINNED = frozenset({"wall_s", "max_solve_time_ms"})
KEY_FIELDS = ("scenario", "controller")


def tolerance(key: str, value) -> tuple[float, float, str]:
    """(relative, absolute floor, kind) for one figure; kind 'exact' compares with ==."""
    if isinstance(value, bool) or isinstance(value, (list, tuple, str)) or value is None:
        return 0.0, 0.0, "exact"
    if isinstance(value, int) and not key.endswith("_s"):
        return 0.0, 0.0, "exact"
    if key == "lift_s":
        return 0.0, 0.02, "abs"
    if key.endswith("_ltr") or key.endswith("_LTR"):
        return REL, 0.005, "rel"
    if key.endswith("_deg_s"):
        return REL, 0.5, "rel"
    if key.endswith("_s"):
        return REL, 0.02, "rel"
    if key.endswith("_heading_deg"):
        return REL, 0.5, "rel"
    if key.endswith("_deg"):
        return REL, 0.05, "rel"
    if key.endswith("_m") or key.endswith("_y_err") or key.endswith("_Y_m"):
        return REL, 0.02, "rel"
    if key.endswith("_ay"):
        return REL, 0.02, "rel"
    if key.endswith("_rel_err"):
        return REL, 0.005, "rel"
    if key.endswith("_N"):
        return REL, 10.0, "rel"
    if key.endswith("_Nm"):
        return REL, 5.0, "rel"
    return REL, 1e-6, "rel"


def row_id(m: dict) -> str:
    return "/".join(str(m[k]) for k in KEY_FIELDS)


def normalize(rows: list[dict]) -> list[dict]:
    """The pinned part of metrics.json rows (order kept, wall-clock figures dropped)."""
    return [{k: v for k, v in m.items() if k not in UNPINNED} for m in rows]


def within(key: str, old, new) -> tuple[bool, float]:
    """(new within tolerance of old, allowed distance)."""
    rel, floor, kind = tolerance(key, old)
    if kind == "exact" or isinstance(new, (bool, list, tuple, str)) or new is None:
        return old == new, 0.0
    if not (isinstance(new, (int, float)) and math.isfinite(float(new))):
        return False, 0.0
    allowed = max(rel * abs(float(old)), floor)
    return abs(float(new) - float(old)) <= allowed, allowed


def compare(base: list[dict], new: list[dict], show_all_moved: bool = True) -> tuple[list[str], list[str]]:
    """(failures, notes): failures are rows/figures added or removed and figures beyond tolerance;
    notes are figures that moved within tolerance."""
    b = {row_id(m): m for m in base}
    n = {row_id(m): m for m in new}
    fails, notes = [], []
    for rid in b:
        if rid not in n:
            fails.append(f"row removed: {rid}")
    for rid in n:
        if rid not in b:
            fails.append(f"row added:   {rid}")
    for rid in (r for r in n if r in b):
        old, cur = b[rid], n[rid]
        for k in old:
            if k in UNPINNED or k in KEY_FIELDS:
                continue
            if k not in cur:
                fails.append(f"{rid}: figure removed: {k} (was {_fmt(old[k])})")
                continue
            ok, allowed = within(k, old[k], cur[k])
            if ok and old[k] == cur[k]:
                continue
            line = _moved(rid, k, old[k], cur[k], allowed)
            (notes if ok else fails).append(line if not ok else line + "  (within tolerance)")
        for k in cur:
            if k not in old and k not in UNPINNED:
                fails.append(f"{rid}: figure added: {k} = {_fmt(cur[k])}")
    if not show_all_moved:
        notes = []
    return fails, notes


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return json.dumps(v)


def _moved(rid, k, old, new, allowed) -> str:
    if isinstance(old, (int, float)) and not isinstance(old, bool) and isinstance(new, (int, float)):
        d = float(new) - float(old)
        rel = f"{d / abs(old):+.2%}" if old else "   n/a"
        return f"{rid:<22s} {k:<26s} {_fmt(old):>12s} -> {_fmt(new):<12s} ({d:+.4g}, {rel}; tol {allowed:.3g})"
    return f"{rid:<22s} {k:<26s} {_fmt(old):>12s} -> {_fmt(new):<12s} (must be equal)"


def load_rows(path: Path) -> list[dict]:
    doc = json.loads(Path(path).read_text())
    return doc["rows"] if isinstance(doc, dict) else doc


def _git_head() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
        return out.stdout.strip() + ("+uncommitted" if dirty else "")
    except OSError:
        return "unknown"


def write_baseline(rows: list[dict], path: Path = BASELINE, source: str = "", commit: str | None = None) -> None:
    doc = {
        "about": "pinned figures of `make reproduce` (results/metrics.json without wall-clock figures); "
        "re-pin with `make pin`; tolerances in truckroll/pin.py",
        "pinned_from": source,
        "commit": commit or _git_head(),
        "date": _dt.date.today().isoformat(),
        "rows": normalize(rows),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1) + "\n")


STUDY_BASELINE = REPO / "tests" / "baseline" / "crosswind_study.json"
STUDY_RESULTS = REPO / "results" / "crosswind_study.json"
STUDY_POINT_KEYS = ("vx_kmh", "controller", "criterion", "v_crit_kmh", "lo_kmh", "hi_kmh", "status", "n_runs")


def write_study_baseline(src: Path = STUDY_RESULTS, path: Path = STUDY_BASELINE, commit: str | None = None) -> None:
    """The committed copy of `make study`'s JSON that the docs quote: its configuration and the
    bisection result of every point (not the single runs, nor machine paths or wall times)."""
    doc = json.loads(Path(src).read_text())
    cfg = {k: v for k, v in doc.get("config", {}).items() if not k.endswith("_fmu")}
    out = {
        "about": "critical-crosswind study of `make study` as quoted in docs/results.md; re-pin with `make pin-study`",
        "commit": commit or _git_head(),
        "date": _dt.date.today().isoformat(),
        "config": cfg,
        "points": [{k: p.get(k) for k in STUDY_POINT_KEYS} for p in doc["points"]],
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1) + "\n")


def report(fails: list[str], notes: list[str]) -> str:
    lines = []
    if fails:
        lines.append(f"{len(fails)} difference(s) beyond tolerance or in the set of rows/figures:")
        lines += ["  " + f for f in fails]
    if notes:
        lines.append(f"{len(notes)} figure(s) moved within tolerance:")
        lines += ["  " + f for f in notes]
    if not lines:
        lines.append("no figure moved")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--metrics", type=Path, default=RESULTS, help="metrics.json of a reproduce run")
    ap.add_argument("--baseline", type=Path, default=BASELINE)
    ap.add_argument("--write", action="store_true", help="re-pin: write the baseline from --metrics")
    ap.add_argument("--commit", help="the commit the figures were made from (default: git HEAD, '+uncommitted' if dirty)")
    ap.add_argument("--study", type=Path, help="re-pin the crosswind study from this JSON of `make study` instead")
    args = ap.parse_args(argv)
    if args.study is not None:
        write_study_baseline(args.study, commit=args.commit)
        print(f"re-pinned: wrote {STUDY_BASELINE} from {args.study}")
        return 0
    new = normalize(load_rows(args.metrics))
    if args.baseline.is_file():
        fails, notes = compare(load_rows(args.baseline), new)
    else:
        fails, notes = [f"no baseline at {args.baseline}"], []
    print(report(fails, notes))
    if args.write:
        src = args.metrics.resolve()
        source = str(src.relative_to(REPO)) if REPO in src.parents else "metrics.json of `make reproduce` on a clean checkout"
        write_baseline(new, args.baseline, source=source, commit=args.commit)
        print(f"re-pinned: wrote {args.baseline} ({len(new)} rows)")
        return 0
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
