"""Figures as inline SVG: deterministic, ids unique per page and every reference resolving,
no prolog, no metadata, no remote references."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from fieldc.report import svg
from fieldc.report.svg import figure_svg, new_figure, style


def _figure():
    with style():
        fig = new_figure(4, 3)
        ax = fig.add_subplot()
        ax.plot(np.arange(5), np.arange(5) ** 2, gid="data-line")
        ax.scatter([1, 2], [3, 1], rasterized=True)
        ax.set_title("ids and clips")
        return fig


def test_same_figure_same_bytes():
    assert figure_svg(_figure(), "a") == figure_svg(_figure(), "a")


def test_ids_prefixed_and_references_resolve():
    text = figure_svg(_figure(), "fig-x")
    assert text.startswith("<svg") and "<?xml" not in text and "<!DOCTYPE" not in text
    assert "<metadata" not in text and "matplotlib.org" not in text
    ids = re.findall(r'\bid="([^"]+)"', text)
    assert ids and len(ids) == len(set(ids))
    assert all(i.startswith("fig-x-") for i in ids)
    refs = re.findall(r'(?:href="#|url\(#)([^")]+)', text)
    assert refs, "a figure with text and clip paths references its definitions"
    assert set(refs) <= set(ids)
    assert 'id="fig-x-data-line"' in text
    ET.fromstring(text)  # well-formed XML


def test_two_figures_share_no_id():
    a, b = figure_svg(_figure(), "one"), figure_svg(_figure(), "two")
    ids_a = set(re.findall(r'\bid="([^"]+)"', a))
    ids_b = set(re.findall(r'\bid="([^"]+)"', b))
    assert ids_a and ids_b and not ids_a & ids_b


def test_scales_with_the_page_and_is_compact():
    text = figure_svg(_figure(), "s")
    root = ET.fromstring(text)
    assert root.get("viewBox") and root.get("width") is None and root.get("class") == "figure"
    assert root.get("data-figure") == "s"
    numbers = re.findall(r'\bd="([^"]*)"', text)
    assert not any(re.search(r"\d\.\d{3,}", d) for d in numbers)
    assert not any("\n" in d for d in numbers)


def _prefixed_by_alternation(text: str, ids: set[str], prefix: str) -> str:
    """The ids prefixed the slow way: one regex alternating every id, longest first."""
    if not ids:
        return text
    alternatives = "|".join(re.escape(i) for i in sorted(ids, key=len, reverse=True))
    pattern = rf'(\bid="|#)({alternatives})(?=["\)])'
    return re.sub(pattern, lambda m: f"{m.group(1)}{prefix}-{m.group(2)}", text)


_SVGISH = 'ab1-_ #"()=id url'


@given(
    st.text(alphabet=_SVGISH, max_size=60),
    st.sets(st.text(alphabet='ab1-_ #)(="', min_size=1, max_size=4), max_size=5),
)
@example('<g id="a"><use href="#a1"/><path fill="#a"/></g>#ab)', {"a", "a1"})
@example('id="a#b" #a#b" #b"', {"a#b", "b"})  # an id with "#": spelled out
@example('fill="#x#a" #b#a)', {"a"})  # a reference right after a "#" that is none
def test_ids_prefixed_as_the_alternation_does(text, ids):
    ids = {i for i in ids if '"' not in i}  # an id="..." value never holds a quote
    assert svg._prefix_ids(text, ids, "p") == _prefixed_by_alternation(text, ids, "p")


def test_ids_of_a_real_figure_prefixed_as_the_alternation_does():
    import io

    buf = io.StringIO()
    with style():
        _figure().savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    ids = set(re.findall(r'\bid="([^"]+)"', text))
    assert len(ids) > 10
    assert svg._prefix_ids(text, ids, "fig-q") == _prefixed_by_alternation(text, ids, "fig-q")
