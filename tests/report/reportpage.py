"""Reading a rendered report back with the standard library's HTML parser: its tables
(as rows of cell text), its figures, its verdict, the text of its sections."""

from __future__ import annotations

from dataclasses import dataclass, field
from html.parser import HTMLParser


@dataclass
class Page:
    tables: list[list[list[str]]] = field(default_factory=list)  # [table][row][cell]
    figures: dict[str, str] = field(default_factory=dict)  # figure id -> caption text
    sections: dict[str, str] = field(default_factory=dict)  # section id -> text
    verdict: tuple[str, str] = ("", "")  # (class, text)
    tags: list[tuple[str, dict]] = field(default_factory=list)  # every start tag

    def table_with(self, header: str) -> list[list[str]]:
        for t in self.tables:
            if t and header in t[0]:
                return t
        raise AssertionError(f"no table with a column {header!r}")

    def value(self, key: str) -> str:
        """The value of a key-value row, first match."""
        for t in self.tables:
            for row in t:
                if len(row) == 2 and row[0] == key:
                    return row[1]
        raise AssertionError(f"no row {key!r}")


class _Reader(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.page = Page()
        self.stack: list[str] = []
        self.table: list[list[str]] | None = None
        self.row: list[str] | None = None
        self.cell: list[str] | None = None
        self.section: str | None = None
        self.section_text: list[str] = []
        self.figure: str | None = None
        self.caption: list[str] | None = None
        self.verdict_class: str | None = None
        self.verdict_text: list[str] = []
        self.in_svg = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.page.tags.append((tag, a))
        if tag == "svg":
            self.in_svg += 1
        if self.in_svg:
            return
        if tag == "table":
            self.table = []
        elif tag == "tr" and self.table is not None:
            self.row = []
        elif tag in ("td", "th") and self.row is not None:
            self.cell = []
        elif tag == "section":
            self.section, self.section_text = a.get("id"), []
        elif tag == "figure":
            self.figure = a.get("id")
        elif tag == "figcaption":
            self.caption = []
        elif tag == "div" and "verdict" in (a.get("class") or ""):
            self.verdict_class = a["class"].split()[-1]
            self.verdict_text = []

    def handle_endtag(self, tag):
        if tag == "svg":
            self.in_svg -= 1
            return
        if self.in_svg:
            return
        if tag in ("td", "th") and self.cell is not None and self.row is not None:
            self.row.append(" ".join("".join(self.cell).split()))
            self.cell = None
        elif tag == "tr" and self.row is not None and self.table is not None:
            self.table.append(self.row)
            self.row = None
        elif tag == "table" and self.table is not None:
            self.page.tables.append(self.table)
            self.table = None
        elif tag == "figcaption" and self.caption is not None:
            self.page.figures[self.figure or "?"] = " ".join("".join(self.caption).split())
            self.caption = None
        elif tag == "section" and self.section:
            self.page.sections[self.section] = " ".join("".join(self.section_text).split())
            self.section = None
        elif tag == "div" and self.verdict_class is not None:
            self.page.verdict = (self.verdict_class, " ".join("".join(self.verdict_text).split()))
            self.verdict_class = None

    def handle_data(self, data):
        if self.in_svg:
            return
        for sink in (self.cell, self.caption, self.verdict_text if self.verdict_class else None):
            if sink is not None:
                sink.append(data)
        if self.section:
            self.section_text.append(data)


def read_page(html: bytes) -> Page:
    reader = _Reader()
    reader.feed(html.decode("utf-8"))
    reader.close()
    return reader.page
