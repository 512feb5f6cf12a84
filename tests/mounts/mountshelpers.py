"""Shared by the mounts tests: the small machine they search."""

from pathlib import Path

HERE = Path(__file__).parent
TINY = HERE / "tiny_mounts.yaml"
