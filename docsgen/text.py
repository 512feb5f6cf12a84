"""Markdown text helpers of the generators: table cells and help paragraphs."""

from __future__ import annotations

import html


def cell(text: str) -> str:
    """text fit for one markdown table cell: one line, `|` escaped, `<` and `>` as
    entities outside inline code (so `out/<name>/` is not taken for a tag)."""
    flat = " ".join(text.replace("\b", "").split())
    pieces = flat.split("`")
    for i in range(0, len(pieces), 2):  # outside backticks
        pieces[i] = html.escape(pieces[i], quote=False)
    return "`".join(pieces).replace("|", "\\|")


def paragraphs(text: str) -> str:
    """A click help text as markdown paragraphs (click's `\\b` no-rewrap marker dropped,
    `<` and `>` escaped outside inline code)."""
    out = []
    for para in text.replace("\b\n", "").split("\n\n"):
        lines = " ".join(para.split())
        if lines:
            out.append(cell(lines).replace("\\|", "|"))
    return "\n\n".join(out)
