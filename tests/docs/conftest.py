"""Fixtures of the docs tests: the repository's pages (every .md under docs/, and
README.md), read with docsgen.markdown. The tests work on whatever pages exist, so a page
added later is checked without a change here."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DOCS = ROOT / "docs"
README = ROOT / "README.md"


def page_paths() -> list[Path]:
    """Every markdown page of the site, and the README."""
    return [*sorted(DOCS.rglob("*.md")), README]


def shown(path: Path) -> str:
    return str(path.relative_to(ROOT))
