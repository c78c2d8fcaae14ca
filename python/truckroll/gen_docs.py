#!/usr/bin/env python3
"""Write the generated parts of docs/results.md and README.md from metrics.json and the crosswind
study's JSON, between marker comments:

    <!-- generated:NAME -->
    ...
    <!-- /generated -->

    python -m truckroll.gen_docs                                  # from results/metrics.json
    python -m truckroll.gen_docs --metrics tests/baseline/metrics.json
    python -m truckroll.gen_docs --check --metrics tests/baseline/metrics.json   # exit 1 and a diff if stale

Blocks: in docs/results.md `metrics-table` (every row of metrics.json, in its order), `claims` (the
claims table, from truckroll/docs_templates.py CLAIMS), `study-table` and `study-claims` (the critical
crosswind study), `robustness-table` (truckroll.robustness's summary, from --robustness, default
the committed tests/baseline/robustness.json that `make pin` writes); in README.md `headline`. The study's figures come from --study (default
tests/baseline/crosswind_study.json, the committed copy that `make pin-study` writes from
`make study`'s results/crosswind_study.json). Text outside the markers is never touched; a marker
that is missing or unbalanced is an error. `make reproduce` runs this on results/metrics.json,
`make pin` on the new baseline; tests/test_docs_current.py checks that the committed documents are
what this script makes from the committed baselines.
"""

from __future__ import annotations

import argparse
import difflib
import json
import re
import sys
import textwrap
from pathlib import Path

from truckroll import docs_templates as T
from truckroll.paths import BASELINE_DIR, REPO_ROOT

REPO = REPO_ROOT

RESULTS_MD = REPO / "docs" / "results.md"
README_MD = REPO / "README.md"
METRICS = REPO / "results" / "metrics.json"
STUDY = BASELINE_DIR / "crosswind_study.json"
ROBUSTNESS = BASELINE_DIR / "robustness.json"

#: a block: the markers each on a line of their own (a marker quoted inside a line is prose)
BLOCK = re.compile(r"^(<!-- generated:(?P<name>[\w-]+)[^>\n]*-->\n)(?P<body>.*?)^(<!-- /generated -->)$", re.S | re.M)


class TemplateError(KeyError):
    pass


# ------------------------------------------------------------------------------------ accessors
class _Row:
    def __init__(self, rid: str, m: dict):
        self._rid, self._m = rid, m

    def __getattr__(self, k):
        if k.startswith("_"):
            raise AttributeError(k)
        if k not in self._m:
            raise TemplateError(f"no figure {self._rid}.{k} in metrics.json")
        return self._m[k]


class _Scenario:
    def __init__(self, name: str, rows: dict):
        self._name, self._rows = name, rows

    def __getattr__(self, c):
        if c.startswith("_"):
            raise AttributeError(c)
        if c == "y_ref_end":  # the scenario's final lateral reference (harness definition)
            from truckroll.scenarios import SCENARIOS

            return float(SCENARIOS[self._name].y_ref(1e9))
        if c not in self._rows:
            raise TemplateError(f"no row {self._name}.{c} in metrics.json (rows: {', '.join(self._rows)})")
        return _Row(f"{self._name}.{c}", self._rows[c])


class Rows:
    """m.S1.MPC.peak_abs_ltr and, as mapping for str.format, 'S1' -> the scenario's rows."""

    def __init__(self, rows: list[dict]):
        self.by: dict[str, dict[str, dict]] = {}
        for r in rows:
            self.by.setdefault(r["scenario"], {})[r["controller"]] = r

    def __getattr__(self, s):
        if s.startswith("_") or s == "by":
            raise AttributeError(s)
        if s not in self.by:
            raise TemplateError(f"no scenario {s} in metrics.json (scenarios: {', '.join(self.by)})")
        return _Scenario(s, self.by[s])


class _Derived:
    def __init__(self, table: dict, arg, what: str):
        self._table, self._arg, self._what = table, arg, what

    def __getattr__(self, k):
        if k.startswith("_"):
            raise AttributeError(k)
        if k not in self._table:
            raise TemplateError(f"no derived figure {self._what}.{k} (truckroll/docs_templates.py)")
        return self._table[k](self._arg)


class _Fields(dict):
    """str.format_map mapping: scenario names, `d` (derived), `study` (study derived)."""

    def __init__(self, m: Rows, study_table: dict | None):
        super().__init__()
        self.m, self.t = m, study_table

    def __missing__(self, key):
        if key == "d":
            return _Derived(T.DERIVED, self.m, "d")
        if key == "study":
            if self.t is None:
                raise TemplateError("no crosswind study JSON for a {study.*} field")
            return _Derived(T.STUDY_DERIVED, self.t, "study")
        return getattr(self.m, key)


def fill(template: str, fields: _Fields, what: str) -> str:
    try:
        return template.format_map(fields)
    except (TemplateError, AttributeError, KeyError, ValueError, TypeError) as e:
        raise SystemExit(f"gen_docs: template {what}: {e}") from None


# ------------------------------------------------------------------------------------ blocks
def _g3(x: float) -> str:
    return f"{x:.3g}"


def metrics_table(rows: list[dict]) -> str:
    head = [
        "scenario",
        "controller",
        "peak \\|LTR\\|",
        "mean \\|LTR\\|",
        "RMS LTR",
        "lift [s]",
        "settling [s]",
        "peak steer [deg]",
        "RMS Y err [m]",
        "F_w est. err",
        "bank est. err [deg]",
    ]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in rows:
        settle = _g3(m["settling_s"]) if m.get("settled", True) else f"> {m['settling_s']:.1f} (never)"
        cells = [
            m["scenario"],
            m["controller"],
            _g3(m["peak_abs_ltr"]),
            _g3(m["mean_abs_ltr"]),
            _g3(m["rms_ltr"]),
            _g3(m["lift_s"]),
            settle,
            _g3(m["peak_abs_steer_deg"]),
            _g3(m["rms_y_err"]),
            f"{100 * m['wind_force_est_rel_err']:.1f} %",
            _g3(m["bank_est_err_deg"]),
        ]
        out.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(out)


def claims_table(fields: _Fields) -> str:
    out = ["| # | claim | result |", "|---|---|---|"]
    for cid, (claim, result) in T.CLAIMS.items():
        out.append(f"| {cid} | {claim} | {fill(result, fields, f'claim {cid}')} |")
    return "\n".join(out)


def study_table(study: dict | None) -> str:
    if study is None:
        return "(no crosswind study JSON: run `make pin-study`)"
    t = study_lookup(study)[T.STUDY_CRITERION]
    ctrls = [c for c in T.STUDY_CONTROLLERS if c in t]
    speeds = sorted({v for c in ctrls for v in t[c]})
    out = ["| vehicle speed [km/h] | " + " | ".join(ctrls) + " |", "|---|" + "---|" * len(ctrls)]
    for v in speeds:
        cells = []
        for c in ctrls:
            x = t[c].get(v)
            cells.append("-" if x is None else (f"> {study_hi(study):g}" if x == float("inf") else f"{x:.0f}"))
        out.append(f"| {v:g} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def study_hi(study: dict) -> float:
    return float(study.get("config", {}).get("bracket_kmh", [0, float("nan")])[1])


def study_lookup(study: dict) -> dict:
    """t[criterion][controller][vx_kmh] -> v_crit_kmh (inf: no lift within the bracket)."""
    t: dict = {}
    for p in study["points"]:
        v = p["v_crit_kmh"]
        t.setdefault(p["criterion"], {}).setdefault(p["controller"], {})[float(p["vx_kmh"])] = (
            float("inf") if v is None else float(v)
        )
    return t


def study_claims(fields: _Fields) -> str:
    if fields.t is None:
        return "(no crosswind study JSON: run `make pin-study`)"
    return "\n".join(
        textwrap.fill(fill(c, fields, f"study claim {i}"), 100, initial_indent="- ", subsequent_indent="  ")
        for i, c in enumerate(T.STUDY_CLAIMS, 1)
    )


def headline(fields: _Fields) -> str:
    return textwrap.fill(fill(T.HEADLINE, fields, "README headline"), 100, break_on_hyphens=False)


# ------------------------------------------------------------------------------------ documents
def robustness_table(rob: dict | None) -> str:
    """The summary of truckroll.robustness (its JSON's "summary"), one row per set x controller."""
    if rob is None:
        return "(no robustness JSON: run `make pin`)"
    head = ["set", "controller", "runs", "lifted", "max peak \\|LTR\\|", "max lift [s]", "max bank err [deg]",
            "max F_w err", "max \\|Y - Y_ref\\| at 15 s [m]", "lifted in"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rob["summary"]:
        ye = f"{r['max_y_err_end_m']:.2f}" if "max_y_err_end_m" in r else "-"
        lifted_in = ", ".join(r["lifted_in"])
        if len(r["lifted_in"]) > 4:
            lifted_in = f"{len(r['lifted_in'])} of {r['runs']} runs"
        out.append(
            f"| {r['set']} | {r['controller']} | {r['runs']} | {r['lifted']} | {_g3(r['max_peak_abs_ltr'])} | "
            f"{r['max_lift_s']:.2f} | {r['max_bank_est_err_deg']:.2f} | {100 * r['max_wind_force_est_rel_err']:.1f} % | "
            f"{ye} | {lifted_in or '-'} |"
        )
    return "\n".join(out)


def render(rows: list[dict], study: dict | None, rob: dict | None = None) -> dict[Path, dict[str, str]]:
    fields = _Fields(Rows(rows), study_lookup(study) if study is not None else None)
    return {
        RESULTS_MD: {
            "metrics-table": metrics_table(rows),
            "claims": claims_table(fields),
            "study-table": study_table(study),
            "study-claims": study_claims(fields),
            "robustness-table": robustness_table(rob),
        },
        README_MD: {"headline": headline(fields)},
    }


def replace_blocks(text: str, blocks: dict[str, str], path: Path) -> str:
    seen = set()

    def sub(mt):
        name = mt.group("name")
        if name not in blocks:
            raise SystemExit(f"gen_docs: {path}: unknown generated block {name!r} (known: {', '.join(blocks)})")
        seen.add(name)
        return mt.group(1) + blocks[name].rstrip("\n") + "\n" + mt.group(4)

    new = BLOCK.sub(sub, text)
    missing = set(blocks) - seen
    if missing:
        raise SystemExit(f"gen_docs: {path}: no marker for {sorted(missing)} (<!-- generated:NAME --> ... <!-- /generated -->)")
    opened = len(re.findall(r"^<!-- generated:", text, re.M))
    closed = len(re.findall(r"^<!-- /generated -->$", text, re.M))
    if opened != closed or opened != len(seen):
        raise SystemExit(f"gen_docs: {path}: unbalanced markers ({opened} open, {closed} close)")
    return new


def load_rows(path: Path) -> list[dict]:
    doc = json.loads(Path(path).read_text())
    return doc["rows"] if isinstance(doc, dict) else doc


def generate(metrics: Path, study: Path | None, robustness: Path | None = ROBUSTNESS) -> dict[Path, tuple[str, str]]:
    """path -> (current text, generated text)."""
    rows = load_rows(metrics)
    st = json.loads(Path(study).read_text()) if study is not None and Path(study).is_file() else None
    rb = json.loads(Path(robustness).read_text()) if robustness is not None and Path(robustness).is_file() else None
    out = {}
    for path, blocks in render(rows, st, rb).items():
        cur = path.read_text()
        out[path] = (cur, replace_blocks(cur, blocks, path))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--metrics", type=Path, default=METRICS)
    ap.add_argument("--study", type=Path, default=STUDY)
    ap.add_argument("--robustness", type=Path, default=ROBUSTNESS, help="robustness JSON (truckroll.robustness)")
    ap.add_argument("--check", action="store_true", help="do not write; exit 1 with a diff if a document is stale")
    args = ap.parse_args(argv)
    if not args.metrics.is_file():
        print(f"gen_docs: no {args.metrics} (run `make reproduce`)", file=sys.stderr)
        return 2
    stale = 0
    for path, (cur, new) in generate(args.metrics, args.study, args.robustness).items():
        rel = path.relative_to(REPO)
        if cur == new:
            print(f"gen_docs: {rel} is current")
            continue
        if args.check:
            stale += 1
            sys.stdout.writelines(
                difflib.unified_diff(cur.splitlines(True), new.splitlines(True), f"{rel} (committed)", f"{rel} (generated)")
            )
        else:
            path.write_text(new)
            print(f"gen_docs: wrote {rel}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
