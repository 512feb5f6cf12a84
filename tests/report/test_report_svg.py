"""Figures as inline SVG: deterministic, ids unique per page and every reference resolving,
no prolog, no metadata, no remote references."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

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
