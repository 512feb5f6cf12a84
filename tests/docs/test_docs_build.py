"""The site builds with `mkdocs build --strict` (as `make docs` does), with the generated
parts expanded; a broken page fails the strict build. The docs' figures are drawn by
docsgen.figures with fieldc's own report code from real builds."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from docspages import DOCS, ROOT

MKDOCS = Path(sys.executable).parent / "mkdocs"


def mkdocs_build(config: Path, site: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    return subprocess.run(
        [str(MKDOCS), "build", "--strict", "--config-file", str(config), "--site-dir", str(site)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    site = tmp_path_factory.mktemp("site")
    done = mkdocs_build(ROOT / "mkdocs.yml", site)
    assert done.returncode == 0, done.stdout + done.stderr
    return site


def text_of(html: Path) -> str:
    return re.sub(r"<[^>]+>", "", html.read_text(encoding="utf-8"))


def test_the_strict_build_succeeds_with_every_page(site):
    for page in DOCS.rglob("*.md"):
        built = site / page.relative_to(DOCS).with_suffix(".html")
        assert built.is_file(), f"{page} was not built"
        html = built.read_text()
        for name in ("reference", "catalog", "options", "commands"):
            assert f"<!-- fieldc:{name}" not in html, f"{built}: a marker left unexpanded"


def test_the_generated_tables_are_in_the_site(site):
    from docsgen import machine_ref
    from fieldc.catalog import MODELS
    from fieldc.cli import main

    reference = text_of(site / "machine-reference.html")
    for row in machine_ref.rows():
        assert row.path in reference
    scanners = text_of(site / "scanners.html")
    for name in MODELS:
        assert name in scanners
    options = text_of(site / "commands" / "reference.html")
    for name in main.commands:
        assert f"fieldc {name}" in options


def test_nothing_is_loaded_from_elsewhere(site):
    index = (site / "index.html").read_text()
    assert "fonts.googleapis" not in index and "fonts.gstatic" not in index
    for src in re.findall(r'<(?:script|link)\b[^>]*\b(?:src|href)="([^"]+)"', index):
        assert not src.startswith(("http:", "https:", "//")), src


def broken_copy(tmp_path: Path, index_text: str) -> subprocess.CompletedProcess[str]:
    """Build a copy of the docs whose home page is index_text (with the repo's hook)."""
    docs = tmp_path / "docs"
    shutil.copytree(DOCS, docs)
    (docs / "index.md").write_text(index_text)
    config = tmp_path / "mkdocs.yml"
    text = (ROOT / "mkdocs.yml").read_text()
    config.write_text(text.replace("docs/hooks.py", str(DOCS / "hooks.py")))
    return mkdocs_build(config, tmp_path / "site")


def test_a_broken_link_fails_the_strict_build(tmp_path):
    done = broken_copy(tmp_path, "# Home\n\n[gone](no-such-page.md)\n")
    assert done.returncode != 0
    assert "no-such-page.md" in done.stdout + done.stderr


def test_an_unknown_marker_fails_the_strict_build(tmp_path):
    done = broken_copy(tmp_path, "# Home\n\n<!-- fieldc:catalogue -->\n")
    assert done.returncode != 0
    assert "unknown marker fieldc:catalogue" in done.stdout + done.stderr
