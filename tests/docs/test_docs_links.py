"""Every internal link of the docs and the README resolves: the file exists (a page, an
image), and an anchor names a heading of its page (with the generated parts expanded, as
the site shows them). Links to other sites are not followed (nothing is fetched)."""

from __future__ import annotations

from pathlib import Path
from urllib.parse import unquote, urlsplit

from docspages import page_paths, shown

from docsgen.markdown import Page, read_page
from docsgen.markers import expand


def expanded(path: Path) -> Page:
    return read_page(path, expand(path.read_text(encoding="utf-8"), str(path)))


def broken_links(paths: list[Path]) -> list[str]:
    pages = {p.resolve(): expanded(p) for p in paths}
    broken = []
    checked = 0
    for path, page in pages.items():
        for line, target in page.links():
            parts = urlsplit(target)
            if parts.scheme or target.startswith("//"):
                continue  # another site, or mailto:
            checked += 1
            where = f"{path}:{line}: {target}"
            file = (path.parent / unquote(parts.path)).resolve() if parts.path else path
            if not file.exists():
                broken.append(f"{where}: no such file")
                continue
            if parts.fragment:
                if file.suffix != ".md":
                    broken.append(f"{where}: an anchor into a file that is not a page")
                    continue
                target_page = pages.get(file) or expanded(file)
                if parts.fragment not in target_page.anchors():
                    broken.append(f"{where}: no heading with id '{parts.fragment}' there")
    if not checked:
        broken.append("no internal link found: is the scan broken?")
    return broken


def test_every_internal_link_resolves():
    broken = broken_links(page_paths())
    assert not broken, "\n".join(broken)


def test_a_broken_link_is_found(tmp_path):
    (tmp_path / "a.md").write_text(
        "# A page\n\n## Second part\n\n[ok](b.md#the-title) [ok](#second-part)\n"
        "[gone](missing.md) [bad anchor](b.md#nowhere) ![img](img/none.svg)\n"
        "`[not a link](x.md)`\n"
    )
    (tmp_path / "b.md").write_text("# The title\n")
    broken = broken_links([tmp_path / "a.md", tmp_path / "b.md"])
    assert len(broken) == 3, broken
    assert "missing.md: no such file" in broken[0]
    assert "no heading with id 'nowhere'" in broken[1]
    assert "img/none.svg: no such file" in broken[2]


def test_the_readme_links_into_the_docs():
    readme = [p for p in page_paths() if p.name == "README.md"][0]
    targets = [t for _, t in read_page(readme).links()]
    assert any(t.startswith("docs/") and t.endswith(".md") for t in targets), shown(readme)
