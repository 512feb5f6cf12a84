"""SVG drawings for SICK Safety Designer's background image (it scales a BMP/JPG/PNG from
two points and the distance between them; convert the SVG at the stated scale).

One file per field: the polygon (id field-NN, points in scanner-frame millimetres inside a
group that flips y for display), drawn at a known scale 1:S (the page's width and height
are in millimetres of paper), a scale bar, and two marked reference points: A, the scanner
(0, 0), and B, straight ahead at (0, D) mm. Text states the frame and the scale."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET

import numpy as np

from fieldc.export.frame import frame_lines

SCALES = (5, 10, 20, 25, 50, 100, 200, 250, 500)  # 1:S, the first that fits PAPER_MM
PAPER_MM = 250.0


def file_name(index: int) -> str:
    return f"field_{index:02d}.svg"


def render(index: int, vertices: np.ndarray, model: str) -> bytes:
    v = np.asarray(vertices, dtype=np.float64)
    reach = max(1000.0, float(np.max(np.abs(v))))
    ref_mm = max(1000.0, 1000.0 * math.floor(float(np.max(v[:, 1], initial=0.0)) / 1000.0))
    margin = 0.25 * reach
    x0, x1 = min(float(v[:, 0].min()), 0.0) - margin, max(float(v[:, 0].max()), 0.0) + margin
    y0 = min(float(v[:, 1].min()), 0.0) - margin - 700.0 * reach / 1000.0
    y1 = max(float(v[:, 1].max()), ref_mm) + margin
    width, height = x1 - x0, y1 - y0
    scale = next((s for s in SCALES if max(width, height) / s <= PAPER_MM), SCALES[-1])
    font = 0.02 * max(width, height)
    points = " ".join(f"{x:g},{y:g}" for x, y in v)
    bar = 1000.0 if reach < 5000 else 5000.0
    mark = 0.03 * reach

    def cross(x: float, y: float, label: str) -> str:
        return (
            f'<g class="reference" data-x-mm="{x:g}" data-y-mm="{y:g}">'
            f'<line x1="{x - mark:g}" y1="{-y:g}" x2="{x + mark:g}" y2="{-y:g}" stroke="red" '
            f'stroke-width="{mark / 8:g}"/><line x1="{x:g}" y1="{-y - mark:g}" x2="{x:g}" '
            f'y2="{-y + mark:g}" stroke="red" stroke-width="{mark / 8:g}"/>'
            f'<text x="{x + mark:g}" y="{-y - mark / 2:g}" font-size="{font:g}" fill="red">'
            f"{label}</text></g>"
        )

    text_y = -y0 - 0.6 * reach
    lines = frame_lines(model) + [
        f"field {index}; scale 1:{scale} (1 mm on paper = {scale} mm)",
        f"reference points A (0, 0) and B (0, {ref_mm:g}) mm: {ref_mm:g} mm apart",
    ]
    texts = "".join(
        f'<text x="{x0 + margin / 4:g}" y="{text_y + 1.3 * font * r:g}" font-size="{font:g}">'
        f"{t}</text>"
        for r, t in enumerate(lines)
    )
    bx, by = x1 - margin / 4 - bar, -y0 - margin / 4
    svg = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width / scale:g}mm" '
        f'height="{height / scale:g}mm" viewBox="{x0:g} {-y1:g} {width:g} {height:g}" '
        f'data-scale="{scale}" data-units="mm">\n'
        f'<polygon id="field-{index:02d}" points="{points}" transform="scale(1,-1)" '
        f'fill="#f5c0c0" stroke="#c00000" stroke-width="{mark / 10:g}"/>\n'
        + cross(0.0, 0.0, "A (0, 0) scanner")
        + "\n"
        + cross(0.0, ref_mm, f"B (0, {ref_mm:g}) mm")
        + "\n"
        f'<g id="scale-bar" data-length-mm="{bar:g}"><rect x="{bx:g}" y="{by - font / 2:g}" '
        f'width="{bar:g}" height="{font / 2:g}" fill="black"/><text x="{bx:g}" '
        f'y="{by - font:g}" font-size="{font:g}">{bar / 1000:g} m</text></g>\n'
        + texts
        + "\n</svg>\n"
    )
    return svg.encode()


def read_polygon(data: bytes, index: int) -> np.ndarray:
    """The polygon of field `index` back, scanner-frame mm. Raises ValueError."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ValueError(f"not readable SVG ({exc})") from None
    for el in root.iter("{http://www.w3.org/2000/svg}polygon"):
        if el.get("id") == f"field-{index:02d}":
            if el.get("transform") != "scale(1,-1)":
                raise ValueError("the polygon's transform is not scale(1,-1)")
            nums = [float(t) for t in re.split(r"[ ,]+", el.get("points", "").strip()) if t]
            if len(nums) < 6 or len(nums) % 2:
                raise ValueError("the polygon's points are not pairs of numbers")
            return np.array(nums, dtype=np.float64).reshape(-1, 2)
    raise ValueError(f"no polygon with id field-{index:02d}")
