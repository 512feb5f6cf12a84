"""docsgen.figures draws every figure of the docs with fieldc's own report code from
real builds (`fieldc build`, `--method paper`, `fieldc verify`): run here on a small
machine, and every figure the pages show is one it draws."""

from __future__ import annotations

import re

from conftest import DOCS, README, ROOT, page_paths

from docsgen import figures
from docsgen.markdown import read_page

SMALL = """\
name: small
arm:
  joints:
    - name: boom
      range: [-10, 80]
      step: 15
      link: {length: 2.0, width: 0.3}
    - name: arm
      range: [-130, -20]
      step: 22
      link: {length: 1.6, width: 0.25}
    - name: tool
      range: [-110, 30]
      step: 35
      link:
        length: 0.8
        outline: [[0, -0.15], [0.8, 0], [0.6, 0.35], [0.05, 0.2]]
scanner:
  model: LMS111
  position: [-0.6, 0.9]
  rotation: -90
fields:
  count: 4
  margin: 0.2
  tolerance: 0.05
"""


def test_every_figure_is_drawn_from_real_builds(tmp_path):
    machine = tmp_path / "small.yaml"
    machine.write_text(SMALL)
    folders = figures.build_folders(machine, tmp_path / "builds")
    written = figures.draw(folders, tmp_path / "img")
    assert sorted(p.name for p in written) == sorted(figures.FIGURES)
    for path in written:
        text = path.read_text()
        assert text.startswith("<?xml") and "<svg" in text
        assert re.search(r'<svg width="\d+pt" height="\d+pt"', text), path.name
        assert 'id="' + path.stem + "-" in text  # the report's per-figure id prefix
        assert "data-" in text, f"{path.name}: no data drawn"  # the report's data artists
    paper = (tmp_path / "img" / "proof-paper-counterexamples.svg").read_text()
    assert "data-cex-arm-0" in paper


def test_the_pages_show_the_checked_in_figures():
    shown = set()
    for path in page_paths():
        for _, target in read_page(path).links():
            if target.endswith(".svg"):
                shown.add((path.parent / target).resolve())
    drawn = {(DOCS / "img" / name).resolve() for name in figures.FIGURES}
    assert drawn <= shown, f"figures no page shows: {sorted(drawn - shown)}"
    assert "docs/img/readme-fields.svg" in README.read_text()
    for path in drawn:
        assert path.is_file(), f"{path.relative_to(ROOT)}: run make figures"
