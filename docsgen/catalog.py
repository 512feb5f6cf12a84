"""The scanner catalog (fieldc.catalog.MODELS) as markdown: one column per model, one row
per field of the ScannerModel dataclass, whatever fields it has, so a field added to the
dataclass appears here without a change to this module. Each row is described by the
comment beside the field in fieldc/catalog.py, when it has one.

`catalog_table()` is every model and every field in one table. `family_section(FAMILY)`
is one family's models (`measurement`: the LMS/TiM scanners; `safety`: the certified
safety scanners, `safety_rated`), made to be read: a figure the model's `unconfirmed`
names is marked (?); a field with the same value for every model of the family is said
once below the table, and one set for none of them is named there; `notes` and `sources`
(long text) follow as one item per model. Every field still appears somewhere."""

from __future__ import annotations

import dataclasses
import inspect
import re
from fractions import Fraction
from typing import TYPE_CHECKING

from docsgen.text import cell

if TYPE_CHECKING:
    from fieldc.catalog import ScannerModel


def field_comments() -> dict[str, str]:
    """`name: type  # comment` lines of the ScannerModel class body."""
    from fieldc.catalog import ScannerModel

    comments: dict[str, str] = {}
    above: list[str] = []  # comment lines right above a field describe it too
    for line in inspect.getsource(ScannerModel).splitlines():
        alone = re.match(r"^\s+#\s*(.+)$", line)
        if alone:
            above.append(alone.group(1).strip())
            continue
        m = re.match(r"^\s+(\w+):[^#=]*(?:=[^#]*)?(?:#\s*(.+))?$", line)
        if m and not line.strip().startswith("def "):
            said = [*above, m.group(2).strip()] if m.group(2) else above
            if said:
                comments[m.group(1)] = "; ".join(said)
        above = []
    return comments


def fmt_value(value: object) -> str:
    """A catalog value for people: 1/3 for a Fraction, `host: 10` for (name, n) pairs."""
    if isinstance(value, Fraction):
        return str(value) if value.denominator != 1 else str(value.numerator)
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        if all(isinstance(v, tuple) and len(v) == 2 for v in value):
            return ", ".join(f"{fmt_value(a)}: {fmt_value(b)}" for a, b in value)
        return ", ".join(fmt_value(v) for v in value)
    if value == "":
        return ""
    return str(value)


def catalog_table() -> str:
    from fieldc.catalog import MODELS, ScannerModel

    models = list(MODELS.values())
    comments = field_comments()
    fields = [f for f in dataclasses.fields(ScannerModel) if f.name != "name"]
    head = "| field | " + " | ".join(f"`{m.name}`" for m in models) + " | meaning |"
    rows = [head, "|---" * (len(models) + 2) + "|"]
    for f in fields:
        values = " | ".join(cell(fmt_value(getattr(m, f.name))) for m in models)
        rows.append(f"| `{f.name}` | {values} | {cell(comments.get(f.name, ''))} |")
    return "\n".join(rows)


FAMILIES = ("measurement", "safety")
MARKS = "unconfirmed"  # shown as (?) on the figures it names, not as a row
LONG = ("notes", "sources")  # long text: one item per model below the table


def family_models(family: str) -> list[ScannerModel]:
    """The models of one family, in the catalog's order."""
    from fieldc.catalog import MODELS

    if family not in FAMILIES:
        known = ", ".join(FAMILIES)
        raise ValueError(f"fieldc:catalog knows {known} (or nothing), got {family!r}")
    safety = family == "safety"
    return [m for m in MODELS.values() if bool(getattr(m, "safety_rated", False)) == safety]


def _unset(value: object) -> bool:
    return value is None or value == "" or value == ()


def family_section(family: str) -> str:
    """One family's table, its shared and unset fields, and each model's notes and
    sources (see the module's docstring)."""
    from fieldc.catalog import ScannerModel

    models = family_models(family)
    comments = field_comments()
    rows: list[str] = []
    same: list[str] = []
    unset: list[str] = []
    marked = False
    for f in dataclasses.fields(ScannerModel):
        if f.name in ("name", MARKS, *LONG):
            continue
        values = [getattr(m, f.name) for m in models]
        flags = [f.name in getattr(m, MARKS, ()) for m in models]
        if len(models) > 1 and all(v == values[0] for v in values) and not any(flags):
            (unset if _unset(values[0]) else same).append(f.name)
            continue
        shown = []
        for value, flag in zip(values, flags, strict=True):
            text = "-" if _unset(value) else fmt_value(value)
            shown.append(cell(f"{text} (?)" if flag else text))
            marked = marked or flag
        rows.append(f"| `{f.name}` | {' | '.join(shown)} | {cell(comments.get(f.name, ''))} |")
    head = "| field | " + " | ".join(f"`{m.name}`" for m in models) + " | meaning |"
    out = [head, "|---" * (len(models) + 2) + "|", *rows, ""]
    if marked:
        out += [
            f"(?) marks a figure named in the model's `{MARKS}`: no source the catalog cites "
            "confirms it. Check it against your device's operating instructions.",
            "",
        ]
    if same:
        said = ", ".join(f"`{n}` {fmt_value(getattr(models[0], n))}" for n in same)
        out += [f"The same for every model here: {said}.", ""]
    if unset:
        out += [f"Set for none of these models: {', '.join(f'`{n}`' for n in unset)}.", ""]
    items = []
    for m in models:
        parts = []
        for k, name in enumerate(LONG):
            text = cell(str(getattr(m, name, "")))
            if text:  # the first (notes) bare, the others named: "Sources: ..."
                text = text if k == 0 else f"{name.capitalize()}: {text}"
                parts.append(text if text.endswith(".") else text + ".")
        if parts:
            items.append(f"- `{m.name}`: " + " ".join(parts))
    if items:
        out += [f"Each model's `{'` and `'.join(LONG)}`:", "", *items, ""]
    return "\n".join(out).rstrip("\n")
