"""Fixtures of the report tests: small real builds (built once per session).

tiny3       three joints (capsules and a polygon outline), coarse cells: `fieldc build`
tiny3_paper the same with --method paper, then `fieldc verify` (fails: counterexamples)
onejoint    one joint, a mirrored scanner with a narrowed fov: build, then verify (ok)
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from machinetext import (
    SCANNER,
    TINY3_FIELDS,
    TINY3_JOINTS,
    build_text,
    capsule,
    machine_yaml,
    section,
)

TINY3 = machine_yaml("tiny3", TINY3_JOINTS, SCANNER, TINY3_FIELDS)
ONEJOINT = machine_yaml(
    "onejoint",
    [capsule("swing", [-30, 40], 7, 1.5, 0.2)],
    section(
        "scanner",
        model="LMS111",
        position=[-0.5, 0.6],
        rotation=90,
        mirrored=True,
        resolution=0.5,
        fov=[0, 180],
    ),
    section("fields", count=3, margin=0.15),
    base=[0.2, 0.1],
)

VERIFY_SAMPLES = 300


@pytest.fixture(scope="session")
def builds(tmp_path_factory) -> dict[str, Path]:
    """Pristine build folders by name; tests copy them before changing anything."""
    from fieldc.verify import verify_build

    root = tmp_path_factory.mktemp("report-builds")
    out = {
        "tiny3": build_text(root, "tiny3", TINY3),
        "tiny3_paper": build_text(root, "tiny3", TINY3, method="paper"),
        "onejoint": build_text(root, "onejoint", ONEJOINT),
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
