"""The page: one self-contained HTML file (inline CSS and SVG; no scripts, no remote
resources), and the small builders the tables use. Everything text is escaped here."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from html import escape

CSS = """
:root { --ok: #1b7f3b; --warn: #a66300; --bad: #b3261e; --line: #d9dce1; --muted: #5f6670; }
* { box-sizing: border-box; }
body { font: 14px/1.45 "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; color: #1d2127;
  margin: 0; background: #f4f5f7; }
main { max-width: 1120px; margin: 0 auto; padding: 24px 28px 48px; background: #fff; }
h1 { font-size: 24px; margin: 0 0 4px; }
h2 { font-size: 18px; margin: 36px 0 10px; padding-bottom: 4px; border-bottom: 2px solid #1d2127; }
h3 { font-size: 15px; margin: 20px 0 8px; }
p { margin: 6px 0 10px; }
.sub { color: var(--muted); margin: 0 0 16px; }
nav { font-size: 13px; margin: 10px 0 0; }
nav a { margin-right: 14px; color: #2c5c9a; text-decoration: none; }
.verdict { border-left: 6px solid; padding: 10px 16px; margin: 16px 0; background: #fafafa; }
.verdict strong { font-size: 16px; }
.verdict.ok { border-color: var(--ok); background: #eef7f0; }
.verdict.warn { border-color: var(--warn); background: #fdf5e8; }
.verdict.bad { border-color: var(--bad); background: #fbeeed; }
table { border-collapse: collapse; margin: 6px 0 14px; font-size: 13px; }
th, td { border-bottom: 1px solid var(--line); padding: 4px 10px; text-align: left;
  vertical-align: top; }
th { background: #f0f2f5; font-weight: 600; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.kv th { width: 15em; background: none; font-weight: 600; color: #3b4048; }
code, .mono { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 12px; }
.hash { word-break: break-all; }
.ok { color: var(--ok); } .bad { color: var(--bad); } .warn { color: var(--warn); }
.muted { color: var(--muted); }
.swatch { display: inline-block; width: 12px; height: 12px; border-radius: 2px;
  vertical-align: -1px; margin-right: 6px; }
figure { margin: 14px 0 26px; }
figure svg.figure { width: 100%; height: auto; display: block; }
figcaption { font-size: 13px; color: #3b4048; margin-top: 6px; }
figcaption b { color: #1d2127; }
ul.problems { margin: 4px 0 12px; padding-left: 20px; }
ul.problems li { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 12px; }
@media print { body { background: #fff; } main { padding: 0; } figure { break-inside: avoid; } }
"""


def esc(value: object) -> str:
    return escape(str(value), quote=True)


@dataclass(frozen=True)
class Html:
    """Markup that is already safe (built by this module from escaped parts)."""

    text: str

    def __str__(self) -> str:
        return self.text


def cell(value: object) -> str:
    """A value as table content: Html as is, None as a dash, anything else escaped."""
    if isinstance(value, Html):
        return value.text
    if value is None:
        return '<span class="muted">—</span>'
    return esc(value)


def table(
    header: Sequence[str], rows: Iterable[Sequence[object]], numeric: Sequence[bool] = ()
) -> Html:
    numeric = list(numeric) + [False] * (len(header) - len(numeric))
    cls = [' class="num"' if n else "" for n in numeric]
    head = "".join(f"<th{c}>{esc(h)}</th>" for h, c in zip(header, cls, strict=True))
    body = "".join(
        "<tr>" + "".join(f"<td{c}>{cell(v)}</td>" for v, c in zip(row, cls, strict=True)) + "</tr>"
        for row in rows
    )
    return Html(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def key_values(rows: Iterable[tuple[str, object]]) -> Html:
    body = "".join(f"<tr><th>{esc(k)}</th><td>{cell(v)}</td></tr>" for k, v in rows)
    return Html(f'<table class="kv"><tbody>{body}</tbody></table>')


def span(cls: str, text: object) -> Html:
    return Html(f'<span class="{esc(cls)}">{esc(text)}</span>')


def code(text: object) -> Html:
    return Html(f"<code>{esc(text)}</code>")


def swatch(colour: str, label: object) -> Html:
    return Html(f'<span class="swatch" style="background:{esc(colour)}"></span>{esc(label)}')


def paragraph(text: object) -> Html:
    return Html(f"<p>{cell(text)}</p>")


def problems_list(items: Sequence[str], limit: int = 30) -> Html:
    shown = "".join(f"<li>{esc(p)}</li>" for p in items[:limit])
    more = len(items) - limit
    if more > 0:
        shown += f"<li>… and {more} more</li>"
    return Html(f'<ul class="problems">{shown}</ul>')


def figure(number: int, anchor: str, svg: str, caption: Html | str, title: str) -> Html:
    return Html(
        f'<figure id="{esc(anchor)}">{svg}<figcaption><b>Figure {number}. {esc(title)}.</b> '
        f"{cell(caption)}</figcaption></figure>"
    )


def verdict(cls: str, headline: str, detail: Html | str) -> Html:
    return Html(
        f'<div class="verdict {esc(cls)}"><strong>{esc(headline)}</strong>'
        f"<div>{cell(detail)}</div></div>"
    )


@dataclass(frozen=True)
class Section:
    anchor: str
    title: str
    parts: tuple[Html, ...]


def page(title: str, subtitle: Html, top: Sequence[Html], sections: Sequence[Section]) -> bytes:
    nav = "".join(f'<a href="#{esc(s.anchor)}">{esc(s.title)}</a>' for s in sections)
    body = "".join(
        f'<section id="{esc(s.anchor)}"><h2>{esc(s.title)}</h2>'
        + "".join(p.text for p in s.parts)
        + "</section>\n"
        for s in sections
    )
    text = (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{esc(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<main>\n"
        f'<h1>{esc(title)}</h1>\n<p class="sub">{subtitle.text}</p>\n'
        + "".join(t.text for t in top)
        + f"\n<nav>{nav}</nav>\n"
        + body
        + "</main>\n</body>\n</html>\n"
    )
    return text.encode("utf-8")
