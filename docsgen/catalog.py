"""The scanner catalog (fieldc.catalog.MODELS) as a markdown table: one column per model,
one row per field of the ScannerModel dataclass, whatever fields it has, so a field
added to the dataclass appears here without a change to this module. Each row is
described by the comment beside the field in fieldc/catalog.py, when it has one."""

from __future__ import annotations

import dataclasses
import inspect
import re
from fractions import Fraction

from docsgen.text import cell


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
