"""The number syntax of the runtime's input: joint angles on select's command line and on
monitor's stdin (docs/runtime-input.md).

Only plain decimal numbers: an optional sign, the ASCII digits 0-9 with at most one
decimal point, and an optional exponent (`-12.5`, `+3`, `.5`, `7.`, `1e-05`). Python's
float() reads much more, silently: `15_0` as 150, Arabic-Indic or full-width digits as
numbers, surrounding spaces. A controller that writes any of those has a bug, and a pose
read from it must not select a field. `nan` and `inf` (any case, signed) are recognised
only so that select can refuse them as not finite.
"""

from __future__ import annotations

import math
import re
import unicodedata

_DECIMAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NOT_FINITE = {"nan": math.nan, "inf": math.inf, "infinity": math.inf}
MAX_WORD_CHARS = 64  # a double needs at most 24; longer is no angle a controller wrote


def parse_decimal(word: str) -> float | None:
    """The value of a plain decimal number (or a spelled-out nan/inf), None otherwise."""
    if len(word) > MAX_WORD_CHARS:
        return None
    if _DECIMAL.fullmatch(word):
        return float(word)
    sign, body = (word[0], word[1:]) if word[:1] in ("+", "-") else ("", word)
    special = _NOT_FINITE.get(body.lower())
    if special is None:
        return None
    return -special if sign == "-" else special


def why_not_decimal(word: str) -> str:
    """A hint why word is no plain decimal number, for the error message ("" if none)."""
    if len(word) > MAX_WORD_CHARS:
        return f" (longer than {MAX_WORD_CHARS} characters)"
    for ch in word:
        if ch == "\ufffd":
            return " (bytes there are not UTF-8 text)"
        if ord(ch) > 127:
            name = unicodedata.name(ch, "")
            kind = "a digit, but only 0-9 are read" if ch.isdigit() else "not ASCII"
            return f" ({ch!r} is U+{ord(ch):04X} {name}: {kind})".replace("  ", " ")
    if "_" in word:
        return " (no underscores: Python would read it as a number without them)"
    if word.lower().startswith(("0x", "-0x", "+0x", "0b", "0o")):
        return " (decimal only, no base prefix)"
    return ""
