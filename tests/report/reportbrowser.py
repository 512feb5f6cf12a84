"""Looking at a report as a person would: headless Chromium (Debian's `chromium`).

check_figures_drawn(html, workdir) renders the page twice, once as it is and once with
every data-carrying element of the figures hidden (the groups whose id contains "-data-"
and the embedded images of rasterized artists), and counts per figure the screen pixels
that differ. A figure that is missing, empty, clipped away, or drawn in white on white
changes no pixels and fails. A probe script (injected into a copy, never into the report)
reports where the browser laid out every figure and its data elements.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SKIP_MESSAGE = (
    "Chromium is not installed: run `make chromium` (installs Debian's chromium package) "
    "to render the report in a headless browser"
)
WIDTH_PX = 1200
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
    "--force-device-scale-factor=1",
)
HIDE_DATA = '<style>[id*="-data-"], svg.figure image { visibility: hidden !important; }</style>'
PROBE = """<script>
(function () {
  const out = {height: document.documentElement.scrollHeight, figures: []};
  const box = (e) => { const b = e.getBoundingClientRect();
    return [b.left + window.scrollX, b.top + window.scrollY, b.width, b.height]; };
  for (const svg of document.querySelectorAll("svg.figure")) {
    const data = [...svg.querySelectorAll('[id*="-data-"], image')];
    out.figures.push({
      name: svg.getAttribute("data-figure"),
      rect: box(svg),
      data: data.map((e) => ({id: e.id, rect: box(e)})),
      shapes: svg.querySelectorAll('[id*="-data-"] path, [id*="-data-"] use, image').length,
    });
  }
  const pre = document.createElement("pre");
  pre.id = "fieldc-probe";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
</script>"""
MIN_INK = 0.0002  # share of a figure's pixels its data must change (10 dots pass)
MIN_PIXELS = 200  # and at least this many (an empty figure changes none)


def chromium() -> str | None:
    return shutil.which("chromium")


def _inject(html: bytes, extra: str) -> bytes:
    text = html.decode("utf-8")
    assert "</body>" in text, "the report has no </body>"
    return text.replace("</body>", extra + "\n</body>", 1).encode("utf-8")


def _run(args: list[str], workdir: Path, timeout_s: float = 120.0) -> subprocess.CompletedProcess:
    exe = chromium()
    assert exe, SKIP_MESSAGE
    profile = workdir / "chromium-profile"
    profile.mkdir(parents=True, exist_ok=True)
    return subprocess.run(
        [exe, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        timeout=timeout_s,
        check=False,
    )


def probe(html: bytes, workdir: Path) -> dict:
    """Where the browser laid out every figure: {"height", "figures": [{"name", "rect",
    "data": [{"id", "rect"}], "shapes"}]}, rects as [x, y, width, height] page pixels."""
    page = workdir / "probe.html"
    page.write_bytes(_inject(html, PROBE))
    done = _run([f"--window-size={WIDTH_PX},1000", "--dump-dom", page.as_uri()], workdir)
    dom = done.stdout.decode("utf-8", "replace")
    found = re.search(r'<pre id="fieldc-probe">(.*?)</pre>', dom, re.S)
    assert found, f"the probe did not run: {done.stderr.decode()[-2000:]}"
    text = found.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">")
    return json.loads(text.replace("&amp;", "&"))


def screenshot(html: bytes, workdir: Path, name: str, height_px: int) -> np.ndarray:
    """The whole page as (height, WIDTH_PX, 3) uint8 RGB."""
    from PIL import Image

    page = workdir / f"{name}.html"
    page.write_bytes(html)
    png = workdir / f"{name}.png"
    done = _run(
        [f"--window-size={WIDTH_PX},{height_px}", f"--screenshot={png}", page.as_uri()],
        workdir,
    )
    assert png.is_file(), f"no screenshot: {done.stderr.decode()[-2000:]}"
    with Image.open(png) as im:
        return np.asarray(im.convert("RGB"))


@dataclass(frozen=True)
class Drawn:
    """Per figure: its layout box, its data elements, and the pixels its data changes."""

    name: str
    rect: tuple[float, float, float, float]
    data_elements: int
    shapes: int
    changed_px: int
    share: float


def measure(html: bytes, workdir: Path, hide_in_both: bool = False) -> tuple[dict, list[Drawn]]:
    workdir.mkdir(parents=True, exist_ok=True)
    facts = probe(html, workdir)
    height = int(facts["height"]) + 10
    shown = _inject(html, HIDE_DATA) if hide_in_both else html
    a = screenshot(shown, workdir, "shown", height)
    b = screenshot(_inject(html, HIDE_DATA), workdir, "hidden", height)
    changed = (
        (np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > 16)
        if (a.shape == b.shape)
        else np.zeros(a.shape[:2], bool)
    )
    drawn = []
    for f in facts["figures"]:
        x, y, w, h = (int(round(v)) for v in f["rect"])
        region = changed[max(y, 0) : y + h, max(x, 0) : x + w]
        px = int(region.sum())
        drawn.append(
            Drawn(f["name"], tuple(f["rect"]), len(f["data"]), f["shapes"], px, px / max(w * h, 1))
        )
    return facts, drawn


@dataclass(frozen=True)
class Checked:
    problems: list[str]  # [] when every figure is drawn
    facts: dict  # the probe's layout (see probe())
    drawn: list[Drawn]


def check_figures_drawn(
    html: bytes, workdir: Path, expected: list[str], hide_in_both: bool = False
) -> Checked:
    """Problems with the figures as the browser draws them; none when every expected
    figure is laid out at a readable size and its data visibly changes the page.
    hide_in_both: the negative control (the data hidden in the page looked at, too)."""
    facts, drawn = measure(html, workdir, hide_in_both)
    problems = []
    names = [d.name for d in drawn]
    for name in expected:
        if name not in names:
            problems.append(f"{name}: not on the page")
    for d in drawn:
        x, y, w, h = d.rect
        if w < 0.75 * WIDTH_PX or h < 100:
            problems.append(f"{d.name}: laid out at {w:.0f} x {h:.0f} px, too small to read")
        if d.data_elements == 0 or d.shapes == 0:
            problems.append(f"{d.name}: no data elements in the SVG")
        if d.share < MIN_INK or d.changed_px < MIN_PIXELS:
            problems.append(
                f"{d.name}: its data changes {d.changed_px} px ({100 * d.share:.2f} % of the "
                "figure): not drawn"
            )
        for e in (f for f in facts["figures"] if f["name"] == d.name):
            for el in e["data"]:
                ex, ey, ew, eh = el["rect"]
                inside = (
                    ex >= x - 2 and ey >= y - 2 and ex + ew <= x + w + 2 and ey + eh <= y + h + 2
                )
                if ew <= 0 or eh <= 0 or not inside:
                    problems.append(f"{d.name}: {el['id']} laid out outside its figure")
    return Checked(problems, facts, drawn)
