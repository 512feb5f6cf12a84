"""Infringing the emulator's fields from outside: `fieldc emulate --infringe FIELD[@FROM[-TO]]`
(a schedule fixed at start) and the control lines of `--control` (stdin, at any time).

FIELD is a build's field index k (what `fieldc select` prints, stored in variable
`field%03d k`) or the variable's name `fieldNNN`. FROM and TO are seconds after the
emulator started, plain decimal numbers; without them the field is infringed from the
start, without TO for good. While any of its intervals holds, the field's LFErec result is
2 (infringed), else 1 (free); a configured field only (an unconfigured one stays 0).

Control lines (one per line, `#` starts a comment): `infringe FIELD`, `free FIELD`,
`result FIELD CODE` (any u8, e.g. 3 to try a controller with an unknown result).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from fieldc.catalog import ScannerModel
from fieldc.sick.telegrams import evaluable_variables, variable_name

FREE, INFRINGED = 1, 2
_NUMBER = r"[0-9]+(?:\.[0-9]+)?"
_SPEC = re.compile(rf"(?P<field>[^@]+?)(?:@(?P<start>{_NUMBER})(?:-(?P<end>{_NUMBER}))?)?")


class SpecError(ValueError):
    """An --infringe spec or a control line that cannot be read (the message says why)."""


@dataclass(frozen=True)
class Infringement:
    variable: str  # fieldNNN
    start_s: float  # seconds after the emulator started
    end_s: float | None  # None: for good

    def holds(self, t_s: float) -> bool:
        return self.start_s <= t_s and (self.end_s is None or t_s < self.end_s)


def parse_field(text: str, model: ScannerModel) -> str:
    """The variable that FIELD names: `3` or `field003`; only an evaluable one."""
    text = text.strip()
    n = evaluable_variables(model)
    if re.fullmatch(r"[0-9]+", text):
        index = int(text)
    elif re.fullmatch(r"field[0-9]{3}", text):
        index = int(text[5:])
    else:
        raise SpecError(f"expected a field index 0..{n - 1} or fieldNNN, got {text!r}")
    if not 0 <= index < n:
        raise SpecError(f"field {index}: a {model.name} evaluates fields 0..{n - 1}")
    return variable_name(index)


def parse_infringement(spec: str, model: ScannerModel) -> Infringement:
    """`3`, `3@2.5`, `field003@2.5-4` -> Infringement."""
    m = _SPEC.fullmatch(spec.strip())
    if m is None:
        raise SpecError(f"expected FIELD[@FROM[-TO]] (seconds, e.g. 3@2.5-4), got {spec!r}")
    variable = parse_field(m["field"], model)
    start = float(m["start"] or 0.0)
    end = None if m["end"] is None else float(m["end"])
    if end is not None and end <= start:
        raise SpecError(f"{spec!r}: TO {m['end']} is not after FROM {m['start']}")
    return Infringement(variable, start, end)


def schedule(infringements: list[Infringement]) -> list[tuple[float, str, int]]:
    """(seconds after the start, variable, result) at every start and end, in time order:
    the result the variable has from then on (infringed while any interval holds)."""
    steps = []
    for variable in sorted({i.variable for i in infringements}):
        mine = [i for i in infringements if i.variable == variable]
        times = sorted({i.start_s for i in mine} | {i.end_s for i in mine if i.end_s is not None})
        last = None
        for t in times:
            result = INFRINGED if any(i.holds(t) for i in mine) else FREE
            if result != last:
                steps.append((t, variable, result))
                last = result
    return sorted(steps, key=lambda s: s[0])


def parse_control(line: str, model: ScannerModel) -> tuple[str, int] | None:
    """A control line -> (variable, result); None for a blank line or a comment."""
    words = line.split("#", 1)[0].split()
    if not words:
        return None
    if words[0] in ("infringe", "free") and len(words) == 2:
        return parse_field(words[1], model), INFRINGED if words[0] == "infringe" else FREE
    if words[0] == "result" and len(words) == 3:
        if not re.fullmatch(r"[0-9]{1,3}", words[2]) or int(words[2]) > 0xFF:
            raise SpecError(f"expected a result 0..255, got {words[2]!r}")
        return parse_field(words[1], model), int(words[2])
    raise SpecError(
        f"expected `infringe FIELD`, `free FIELD` or `result FIELD CODE`, got {line.strip()!r}"
    )
