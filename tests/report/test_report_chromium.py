"""The report in a real browser (headless Chromium): every figure is laid out at a
readable size and its data visibly drawn (see reportbrowser.py for how that is measured).
Skipped, naming `make chromium`, where Chromium is not installed."""

from __future__ import annotations

import re

import pytest
import reportbrowser
from reportbrowser import check_figures_drawn

from fieldc.report import render_report

pytestmark = pytest.mark.skipif(reportbrowser.chromium() is None, reason=reportbrowser.SKIP_MESSAGE)

FIGURES = ["fig-machine", "fig-centres", "fig-fields", "fig-distances", "fig-lookup"]


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("tiny3_paper", FIGURES + ["fig-counterexamples"]),
        ("onejoint", FIGURES),
    ],
)
def test_figures_are_drawn(builds, tmp_path, name, expected):
    html = render_report(builds[name])
    checked = check_figures_drawn(html, tmp_path, expected)
    facts, drawn = checked.facts, checked.drawn
    assert [d.name for d in drawn] == expected
    assert checked.problems == []
    # every field drawn in the plane and as distances, each as its own visible element
    n_fields = len(re.findall(rb'id="fig-fields-data-field-\d+"', html))
    fields = next(f for f in facts["figures"] if f["name"] == "fig-fields")
    ids = {e["id"] for e in fields["data"]}
    assert {f"fig-fields-data-field-{k}" for k in range(n_fields)} <= ids
    # figures follow each other down the page, none overlapping
    tops = [d.rect[1] for d in drawn]
    assert tops == sorted(tops)
    for a, b in zip(drawn, drawn[1:], strict=False):
        assert a.rect[1] + a.rect[3] <= b.rect[1]


def test_check_fails_when_figures_are_not_drawn(builds, tmp_path):
    """The negative control: the same page with one figure removed and the data of the
    others hidden must fail the check for every figure."""
    text = render_report(builds["onejoint"]).decode()
    start = text.index('data-figure="fig-lookup"')
    start = text.rindex("<svg", 0, start)
    end = text.index("</svg>", start) + len("</svg>")
    damaged = (text[:start] + text[end:]).encode()
    problems = check_figures_drawn(damaged, tmp_path, FIGURES, hide_in_both=True).problems
    assert problems[0] == "fig-lookup: not on the page"
    assert sorted(p.split(":")[0] for p in problems[1:]) == sorted(FIGURES[:-1])
    assert all(p.endswith("not drawn") for p in problems[1:])
