import shutil
from pathlib import Path

import pytest
from mountshelpers import TINY


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    """tiny_mounts.yaml copied into tmp_path (outputs land beside it)."""
    target = tmp_path / "tiny_mounts.yaml"
    shutil.copy(TINY, target)
    return target
