"""Shared fixtures: small machines written to tmp folders and built with the real
`fieldc build` (session-scoped: each is built once), plus helpers to copy and damage a
build folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from machinetext import build_text
from verifyhelpers import GENERATED

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def builds(tmp_path_factory) -> dict[str, Path]:
    """Good builds: every generated machine (name -> output folder)."""
    base = tmp_path_factory.mktemp("verify-builds")
    return {name: build_text(base, name, text) for name, text in GENERATED.items()}


@pytest.fixture
def small(builds, tmp_path) -> Path:
    """A private copy of the two-joint build, free to damage."""
    dst = tmp_path / "small"
    shutil.copytree(builds["small"], dst)
    return dst
