"""The repository's pages for the docs tests: every .md under docs/, and README.md. The
tests work on whatever pages exist, so a page added later is checked without a change
here. (A module of its own, not conftest: every test folder has a conftest, and the one
imported first would answer `from conftest import ...` in all of them.)"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
README = ROOT / "README.md"


def page_paths() -> list[Path]:
    """Every markdown page of the site, and the README."""
    return [*sorted(DOCS.rglob("*.md")), README]


def shown(path: Path) -> str:
    return str(path.relative_to(ROOT))
