"""Fixtures of the report tests: small real builds (built once per session).

tiny3       three joints (capsules and a polygon outline), coarse cells: `fieldc build`
tiny3_paper the same with --method paper, then `fieldc verify` (fails: counterexamples)
onejoint    one joint, a mirrored scanner with a narrowed fov: build, then verify (ok)
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

TINY3 = """\
name: tiny3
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
  resolution: 0.5
fields:
  count: 4
  margin: 0.2
  tolerance: 0.05
"""

ONEJOINT = """\
name: onejoint
arm:
  base: [0.2, 0.1]
  joints:
    - name: swing
      range: [-30, 40]
      step: 7
      link: {length: 1.5, width: 0.2}
scanner:
  model: LMS111
  position: [-0.5, 0.6]
  rotation: 90
  mirrored: true
  resolution: 0.5
  fov: [0, 180]
fields:
  count: 3
  margin: 0.15
"""

VERIFY_SAMPLES = 300


def _build(root: Path, name: str, text: str, method: str = "fieldc") -> Path:
    from fieldc.build import build_machine_file

    source = root / f"{name}.yaml"
    source.write_text(text)
    out = root / f"{name}-{method}"
    build_machine_file(str(source), str(out), method=method)
    return out


@pytest.fixture(scope="session")
def builds(tmp_path_factory) -> dict[str, Path]:
    """Pristine build folders by name; tests copy them before changing anything."""
    from fieldc.verify import verify_build

    root = tmp_path_factory.mktemp("report-builds")
    out = {
        "tiny3": _build(root, "tiny3", TINY3),
        "tiny3_paper": _build(root, "tiny3", TINY3, method="paper"),
        "onejoint": _build(root, "onejoint", ONEJOINT),
    }
    for name in ("tiny3_paper", "onejoint"):
        verify_build(out[name], samples=VERIFY_SAMPLES)
    return out


@pytest.fixture
def folder(builds, tmp_path):
    """A private copy of a named build folder: folder("tiny3") -> Path."""

    def copy(name: str) -> Path:
        target = tmp_path / name
        shutil.copytree(builds[name], target)
        return target

    return copy
