"""The generated parts of docs/results.md and README.md (between `<!-- generated:NAME -->` markers)
are what truckroll.gen_docs makes from the committed baselines (tests/baseline/metrics.json and
tests/baseline/crosswind_study.json), so a quoted figure cannot drift from the pinned ones. Fix:
`python -m truckroll.gen_docs --metrics tests/baseline/metrics.json` (or `make pin`)."""

from __future__ import annotations

import difflib

from truckroll import gen_docs
from truckroll import pin


def test_committed_docs_are_generated_from_the_baseline():
    stale = []
    for path, (cur, new) in gen_docs.generate(pin.BASELINE, gen_docs.STUDY).items():
        if cur != new:
            rel = path.relative_to(gen_docs.REPO)
            stale.append("".join(difflib.unified_diff(
                cur.splitlines(True), new.splitlines(True), f"{rel} (committed)", f"{rel} (generated)")))
    assert not stale, "documents not generated from the pinned figures:\n" + "\n".join(stale)


def test_every_template_field_resolves():
    """Every claim, the headline and the study claims fill from the baseline (a missing row or
    figure names its template instead of printing a blank)."""
    blocks = gen_docs.render(gen_docs.load_rows(pin.BASELINE), gen_docs.json.loads(gen_docs.STUDY.read_text())
                             if gen_docs.STUDY.is_file() else None)
    text = "\n".join(b for d in blocks.values() for b in d.values())
    assert "{" not in text and "}" not in text, text
