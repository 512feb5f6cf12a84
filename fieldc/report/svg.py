"""Matplotlib figures as inline SVG for one HTML page: deterministic, self-contained.

Same figure, same bytes: the SVG backend's ids are hashed with a fixed salt and no date
is written. Several SVGs share one HTML document, so every id (glyphs, clip paths,
markers) gets a per-figure prefix; the root element gets a viewBox-preserving width of
100% so the page can scale it.
"""

from __future__ import annotations

import io
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.backends.backend_agg  # noqa: E402, F401 - rasterized artists, before any fork
import matplotlib.backends.backend_svg  # noqa: E402, F401
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

RC = {
    "svg.hashsalt": "fieldc-report",
    "svg.fonttype": "path",  # text as glyph paths: no fonts needed to render it
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.color": "#dddddd",
    "grid.linewidth": 0.6,
    "path.simplify": True,
}
RASTER_DPI = 110  # artists drawn with rasterized=True (dense maps) are embedded at this dpi

_ID = re.compile(r'\bid="([^"]+)"')
_METADATA = re.compile(r"\s*<metadata>.*?</metadata>", re.S)
_PATH_DATA = re.compile(r'\b(d|x|y)="([^"]*)"')
_FLOAT = re.compile(r"-?\d+\.\d+")
_REFERENCE = re.compile(r'(\bid="|#)([^"\)#]*)(?=["\)])')  # an id or a reference to one
DECIMALS = 2  # coordinates in points (1/72 inch): 0.01 pt is far below a pixel


def style():
    """The report's matplotlib settings; draw and save every figure inside it."""
    return plt.rc_context(RC)


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure of fixed size (inches) outside pyplot's global state (call inside style())."""
    return Figure(figsize=(width_in, height_in), layout="constrained")


def figure_svg(fig: Figure, prefix: str) -> str:
    """The figure as an <svg> element (no XML prolog) whose ids all start with prefix."""
    buf = io.StringIO()
    with style():
        fig.savefig(buf, format="svg", metadata={"Date": None}, dpi=RASTER_DPI)
    text = buf.getvalue()
    text = _METADATA.sub("", text[text.index("<svg") :], count=1)
    text = _PATH_DATA.sub(_compact, text)
    text = _prefix_ids(text, set(_ID.findall(text)), prefix)
    text = re.sub(
        r'<svg([^>]*?) width="[^"]*" height="[^"]*"',
        rf'<svg\1 class="figure" data-figure="{prefix}"',
        text,
        count=1,
    )
    return text.strip() + "\n"


def _prefix_ids(text: str, ids: set[str], prefix: str) -> str:
    """Every id="X" and every reference #X (ended by a quote or a parenthesis) of an id X
    of the figure, as prefix-X."""
    if any(")" in i or "#" in i for i in ids):  # never from matplotlib; spelled out then
        alternatives = "|".join(re.escape(i) for i in sorted(ids, key=len, reverse=True))
        pattern = re.compile(rf'(\bid="|#)({alternatives})(?=["\)])')
        return pattern.sub(lambda m: f"{m.group(1)}{prefix}-{m.group(2)}", text)

    # X is all up to the next quote or parenthesis: one match per candidate, no need for
    # an alternation of all ids (slow to compile: a figure has hundreds)
    def rename(m: re.Match) -> str:
        return f"{m.group(1)}{prefix}-{m.group(2)}" if m.group(2) in ids else m.group(0)

    return _REFERENCE.sub(rename, text) if ids else text


def _round(m: re.Match) -> str:
    text = f"{float(m.group(0)):.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text == "-0" else text


def _compact(m: re.Match) -> str:
    """Path data and positions with fewer digits and no line breaks (smaller pages)."""
    value = " ".join(_FLOAT.sub(_round, m.group(2)).split())
    return f'{m.group(1)}="{value}"'
