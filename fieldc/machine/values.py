"""Typed readers for marked YAML values: numbers with bounds, integers, booleans,
choices, fixed-length lists, identifiers and mappings with known keys. Each problem is
located (file:line:col, key path) and says what was expected and what arrived; unknown
keys get the closest valid key suggested. fieldc.machine.check builds on them.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from fieldc.errors import Problem
from fieldc.machine.yamlmarks import Marked

NAME_PATTERN = r"[A-Za-z_][A-Za-z0-9_-]{0,63}"
_NAME_RE = re.compile(NAME_PATTERN)
_NAME_RULE = "letters, digits, '_' and '-', starting with a letter or '_', at most 64"


def fmt(x: float | Fraction, digits: int = 4) -> str:
    """A number as a person writes it: 30, -0.5, 0.3333 (for 1/3; digits after the point)."""
    if isinstance(x, Fraction) and x.denominator not in (1, 2, 4, 5, 8, 10, 20, 25, 50, 100):
        return f"{float(x):.{digits}f}".rstrip("0")
    x = float(x)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def got(node: Marked) -> str:
    v = node.value
    if isinstance(v, dict):
        return "a mapping" if v else "an empty mapping"
    if isinstance(v, list):
        return f"a list of {len(v)}" if v else "an empty list"
    if v is None:
        return node.text or "nothing"
    if isinstance(v, str):
        shown = v if len(v) <= 40 else v[:37] + "..."
        return repr(shown)
    return node.text or str(v)


def one_of(options: tuple[str, ...] | list[str]) -> str:
    quoted = [f"'{o}'" for o in options]
    if len(quoted) == 1:
        return quoted[0]
    return ", ".join(quoted[:-1]) + " or " + quoted[-1]


def suggest(word: str, options: tuple[str, ...] | list[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


@dataclass(frozen=True)
class Bound:
    """A constraint on a number: (operator, limit) pairs, all must hold."""

    ge: float | None = None
    gt: float | None = None
    le: float | None = None

    def text(self) -> str:
        if self.ge is not None and self.le is not None:
            return f" from {fmt(self.ge)} to {fmt(self.le)}"
        parts = []
        if self.gt is not None:
            parts.append(f"> {fmt(self.gt)}")
        if self.ge is not None:
            parts.append(f">= {fmt(self.ge)}")
        if self.le is not None:
            parts.append(f"<= {fmt(self.le)}")
        return (" " + " and ".join(parts)) if parts else ""

    def holds(self, x: float) -> bool:
        return (
            (self.ge is None or x >= self.ge)
            and (self.gt is None or x > self.gt)
            and (self.le is None or x <= self.le)
        )


POSITIVE = Bound(gt=0.0)
NON_NEGATIVE = Bound(ge=0.0)
ANY = Bound()


def join_key(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def number_hint(v: Any) -> str:
    """Why a value that looks like a number is not one."""
    if isinstance(v, str):
        try:
            float(v)
        except ValueError:
            return ""
        return " (text, not a number: remove the quotes)"
    return ""


class Reader:
    """Reads typed values from a Marked tree, collecting problems: each reader returns
    clean data, or None after adding a problem located at the node."""

    def __init__(self, path: str):
        self.path = path
        self.problems: list[Problem] = []

    def add(self, node: Marked, key: str, message: str) -> None:
        self.problems.append(Problem(self.path, node.line, node.col, key, message))

    def mapping(
        self,
        node: Marked,
        key: str,
        allowed: tuple[str, ...],
        required: tuple[str, ...] = (),
        optional_section: bool = False,
    ) -> dict[str, Marked] | None:
        if node.bad:
            return None
        if node.value is None and optional_section:
            return {}  # "switching:" with every key commented out: all defaults
        if not node.is_mapping:
            self.add(node, key, f"expected a mapping of {', '.join(allowed)}, got {got(node)}")
            return None
        values: dict[str, Marked] = node.value
        for name, key_node in node.keys.items():
            if name not in allowed:
                hint = suggest(name, allowed) or f"; expected one of {', '.join(allowed)}"
                self.add(key_node, join_key(key, name), f"unknown key{hint}")
        for name in required:
            if name not in values:
                self.add(node, join_key(key, name), "required key is missing")
        return {k: v for k, v in values.items() if k in allowed}

    def number(self, node: Marked, key: str, bound: Bound = ANY, unit: str = "") -> float | None:
        """A finite number within bound; unit ("m", "deg", ...) is named in messages."""
        if node.bad:
            return None
        v = node.value
        within = bound.text() + (f" {unit}" if unit and bound.text() else "")
        if not is_number(v):
            self.add(node, key, f"expected a number{within}, got {got(node)}{number_hint(v)}")
            return None
        if not math.isfinite(v):
            self.add(node, key, f"expected a finite number{within}, got {node.text}")
            return None
        if not bound.holds(v):
            self.add(node, key, f"expected a number{within}, got {node.text}")
            return None
        return float(v)

    def integer(self, node: Marked, key: str, bound: Bound) -> int | None:
        if node.bad:
            return None
        v = node.value
        if not isinstance(v, int) or isinstance(v, bool) or not bound.holds(v):
            expected = f"expected an integer{bound.text()}"
            self.add(node, key, f"{expected}, got {got(node)}{number_hint(v)}")
            return None
        return v

    def boolean(self, node: Marked, key: str) -> bool | None:
        if node.bad:
            return None
        if not isinstance(node.value, bool):
            self.add(node, key, f"expected true or false, got {got(node)}")
            return None
        return node.value

    def choice(
        self, node: Marked, key: str, options: tuple[str, ...], whose: str = ""
    ) -> str | None:
        if node.bad:
            return None
        v = node.value
        if not isinstance(v, str) or v not in options:
            hint = suggest(v, options) if isinstance(v, str) else ""
            self.add(node, key, f"expected {one_of(options)}{whose}, got {got(node)}{hint}")
            return None
        return v

    def numbers(
        self, node: Marked, key: str, n: int, what: str, bound: Bound = ANY, unit: str = ""
    ) -> list[float] | None:
        """A list of exactly n finite numbers within bound, e.g. what='[x, y]'."""
        if node.bad:
            return None
        if not node.is_sequence or len(node.value) != n:
            self.add(node, key, f"expected {what} ({n} numbers), got {got(node)}")
            return None
        out = [self.number(item, f"{key}[{i}]", bound, unit) for i, item in enumerate(node.value)]
        return None if any(x is None for x in out) else out  # type: ignore[return-value]

    def identifier(self, node: Marked, key: str, what: str) -> str | None:
        if node.bad:
            return None
        v = node.value
        if not isinstance(v, str) or not _NAME_RE.fullmatch(v):
            scalar = not isinstance(v, str | list | dict | type(None))
            quote = " (quote it to make it text)" if scalar else ""
            self.add(
                node,
                key,
                f"expected {what} ({_NAME_RULE} characters), got {got(node)}{quote}",
            )
            return None
        return v
