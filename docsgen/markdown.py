"""What the docs tests read from a markdown page: fenced code blocks (with the marker
comment just above them), inline code spans, links and headings with their anchors.

Anchors are made with Python-Markdown's own `toc` slugify, as mkdocs makes them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from markdown.extensions.toc import slugify

FENCE = re.compile(r"^(?P<indent> *)(?P<fence>```+|~~~+)\s*(?P<info>[^\n`]*)$")
MARKER = re.compile(r"^\s*<!--\s*fieldc:(?P<name>[a-z][a-z0-9-]*)(?P<args>[^>]*?)\s*-->\s*$")
INLINE_CODE = re.compile(r"(?<!`)(`+)(?!`)(?P<code>.+?)(?<!`)\1(?!`)")
LINK = re.compile(r"!?\[(?P<text>[^\]]*)\]\((?P<target>[^)\s]+)(?:\s+\"[^\"]*\")?\)")
HTML_LINK = re.compile(r"""<(?:img|a)\b[^>]*?\b(?:src|href)=["'](?P<target>[^"']+)["']""")
HEADING = re.compile(r"^(?P<hashes>#{1,6})\s+(?P<title>.+?)\s*#*\s*$")
ATTR_ID = re.compile(r"\{\s*#(?P<id>[\w-]+)\s*\}\s*$")


@dataclass(frozen=True)
class Block:
    """One fenced code block: language ('' if none), its text, the 1-based line of its
    opening fence, and the marker comment right above it (name, args) if any."""

    path: Path
    line: int
    language: str
    text: str
    marker: tuple[str, str] | None

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


@dataclass(frozen=True)
class Page:
    path: Path
    blocks: tuple[Block, ...]
    prose: tuple[tuple[int, str], ...]  # (1-based line, text) outside fenced blocks

    def inline_code(self) -> list[tuple[int, str]]:
        return [
            (n, m.group("code").strip())
            for n, text in self.prose
            for m in INLINE_CODE.finditer(text)
        ]

    def links(self) -> list[tuple[int, str]]:
        found = []
        for n, text in self.prose:
            bare = INLINE_CODE.sub("", text)
            found += [(n, m.group("target")) for m in LINK.finditer(bare)]
            found += [(n, m.group("target")) for m in HTML_LINK.finditer(bare)]
        return found

    def anchors(self) -> set[str]:
        """The ids of the page's headings, as mkdocs's toc extension makes them."""
        ids: dict[str, int] = {}
        out = set()
        for _, text in self.prose:
            m = HEADING.match(text)
            if not m:
                continue
            title = m.group("title")
            explicit = ATTR_ID.search(title)
            if explicit:
                out.add(explicit.group("id"))
                continue
            shown = re.sub(r"`([^`]*)`", r"\1", title)
            shown = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", shown)
            slug = slugify(shown, "-")
            if slug in ids:  # toc numbers repeated headings: x, x_1, x_2
                ids[slug] += 1
                slug = f"{slug}_{ids[slug]}"
            else:
                ids[slug] = 0
            out.add(slug)
        return out


def read_page(path: Path, text: str | None = None) -> Page:
    """The page at path (its text, unless text is given: e.g. with markers expanded)."""
    lines = (path.read_text(encoding="utf-8") if text is None else text).splitlines()
    blocks: list[Block] = []
    prose: list[tuple[int, str]] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            prose.append((i + 1, lines[i]))
            i += 1
            continue
        fence, indent = m.group("fence"), len(m.group("indent"))
        info = m.group("info").strip()
        language = info.split()[0].lstrip("{.").rstrip("}") if info else ""
        marker = _marker_above(lines, i)
        body: list[str] = []
        j = i + 1
        while j < len(lines) and not re.match(
            rf"^ *{re.escape(fence[0])}{{{len(fence)},}}\s*$", lines[j]
        ):
            body.append(lines[j][indent:] if lines[j][:indent].strip() == "" else lines[j])
            j += 1
        if j >= len(lines):
            raise ValueError(f"{path}:{i + 1}: a code fence that is never closed")
        blocks.append(Block(path, i + 1, language, "\n".join(body) + "\n", marker))
        i = j + 1
    return Page(path, tuple(blocks), tuple(prose))


def _marker_above(lines: list[str], i: int) -> tuple[str, str] | None:
    k = i - 1
    while k >= 0 and not lines[k].strip():
        k -= 1
    if k < 0:
        return None
    m = MARKER.match(lines[k])
    return (m.group("name"), m.group("args").strip()) if m else None
