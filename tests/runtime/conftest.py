"""Fixtures of the runtime tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from runtimehelpers import write_folder


@pytest.fixture
def small_folder(tmp_path: Path) -> Path:
    return write_folder(tmp_path / "small")
