"""Pinned figures: a fresh `make reproduce` (every row of metrics.json, the full 15 s) against the
committed baseline tests/baseline/metrics.json, within the tolerances of truckroll/pin.py (2 % with an
absolute floor per kind of figure; lift_s to 0.02 s; booleans and counts exactly). A row or a
figure added or removed fails too. After an intended change: `make pin` (re-runs, rewrites the
baseline and the generated docs, prints what moved), then commit the baseline with the change.
"""

from __future__ import annotations

import pytest

from truckroll import pin

pytestmark = pytest.mark.slow


def test_reported_figures_match_the_pinned_baseline(reproduction):
    new = pin.normalize(pin.load_rows(reproduction / "metrics.json"))
    base = pin.load_rows(pin.BASELINE)
    fails, notes = pin.compare(base, new)
    text = pin.report(fails, notes)
    print(text)
    assert not fails, (
        f"reported figures moved beyond the pinned tolerances ({pin.BASELINE.relative_to(pin.REPO)}):\n{text}\n"
        "if intended: `make pin` and commit tests/baseline/metrics.json and the regenerated docs"
    )


def test_tolerances_catch_a_few_percent():
    """The comparison itself: a 3 % move of an LTR figure, a lifted wheel two samples longer, a
    flipped flag, a new row and a dropped figure each fail; a 1 % move passes."""
    base = [
        {"scenario": "S", "controller": "C", "peak_abs_ltr": 0.7, "lift_s": 0.5, "settled": True, "settling_s": 2.0},
    ]

    def with_(**kw):
        return [dict(base[0], **kw)]

    assert not pin.compare(base, with_(peak_abs_ltr=0.7 * 1.01))[0]
    assert pin.compare(base, with_(peak_abs_ltr=0.7 * 1.03))[0]
    assert pin.compare(base, with_(lift_s=0.53))[0]
    assert not pin.compare(base, with_(lift_s=0.51))[0]
    assert pin.compare(base, with_(settled=False))[0]
    assert pin.compare(base, with_(settling_s=2.05))[0]
    assert pin.compare(base, base + [dict(base[0], controller="D")])[0]
    dropped = [{k: v for k, v in base[0].items() if k != "settling_s"}]
    assert pin.compare(base, dropped)[0]
    assert pin.compare(base, with_(extra_figure=1.0))[0]
    # wall-clock figures are never pinned
    assert not pin.compare(base, with_(wall_s=99.0))[0]
