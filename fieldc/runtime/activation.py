"""Selection modes: what the controller does with the scanner to make field k the one
it acts on (DESIGN section 6, reference/sick-protocol.md "Selecting fields at run time").

Field k of a build is field variable field%03d k with field number k + 1 (fieldc.sick's
upload). Two device families:

- Evaluation cases (LMS1xx, LMS5xx): every configured field is evaluated and reported by
  LFErec as field k + 1.
  host: all at once; the controller acts on LFErec field k + 1.
  inputs: evaluation case k + 1, set up once in SOPAS ET, evaluates field k + 1 while
  the inputs show combination k (input 1 is bit 0); the controller drives the inputs.
- Field sets (TiM7xx): 16 sets of 3 consecutive variables, set s (1-based) holding
  field%03d 3(s-1) .. 3(s-1)+2; LFErec reports the active set's 3 fields as 1..3. So
  field k is in set k // 3 + 1, reported as LFErec field k % 3 + 1.
  telegram: `sWN ActiveFieldSet <u16 set>` (after `sWN FieldSetSelectionMethod 1`).
  inputs: combination k // 3 selects set k // 3 + 1.
  The set numbering is 1-based as in SICK's open-source driver (sick_scan_xd asserts
  1 <= active field set and maps LFErec field i of set s to variable i - 1 + 3 (s - 1));
  no public capture of an ActiveFieldSet write confirms it (?).
"""

from __future__ import annotations

from dataclasses import dataclass

from fieldc.catalog import ScannerModel
from fieldc.errors import InputError, Problem

# models that switch field sets (of this many fields) rather than evaluate cases
FIELD_SET_SIZE = {"TiM781": 3}


@dataclass(frozen=True, slots=True)
class Activation:
    """How field `field` (0-based index into fields.json) is activated and read back.

    value: host -> the LFErec field number; inputs -> the input combination (an integer,
    bit i is input i + 1); telegram -> the ActiveFieldSet value (1-based set).
    lferec_field: the LFErec field number (1-based) that reports this field's result.
    inputs: inputs mode only, the level of each input, input 1 first.
    """

    mode: str
    field: int
    value: int
    lferec_field: int
    inputs: tuple[bool, ...] = ()

    def describe(self) -> str:
        read = f"act on LFErec field {self.lferec_field}"
        if self.mode == "host":
            return read
        if self.mode == "inputs":
            levels = " ".join(f"IN{i + 1}={int(b)}" for i, b in enumerate(self.inputs))
            return f"set inputs {levels} (combination {self.value}), {read}"
        return f"sWN ActiveFieldSet {self.value}, {read}"

    def as_dict(self) -> dict:
        data: dict = {"mode": self.mode, "value": self.value, "lferec_field": self.lferec_field}
        if self.mode == "inputs":
            data["inputs"] = [int(b) for b in self.inputs]
        return data


def input_count(model: ScannerModel) -> int:
    """Digital inputs needed for the model's input combinations (LMS1xx: 4 -> 2)."""
    combinations = model.max_fields("inputs") or 1
    return max(1, (combinations - 1).bit_length())


def activations(
    mode: str, model: ScannerModel, n_fields: int, where: str
) -> tuple[Activation, ...]:
    """The activation of every field, index order. Raises InputError (naming `where`, the
    lookup file) when the model does not offer the mode or has too few fields for it."""
    limit = model.max_fields(mode)
    if limit is None:
        offered = ", ".join(model.selections)
        raise InputError(
            Problem(
                where,
                None,
                None,
                "selection",
                f"{model.name} does not offer selection {mode!r} (it offers {offered})",
            )
        )
    if n_fields > limit:
        raise InputError(
            Problem(
                where,
                None,
                None,
                "selection",
                f"{n_fields} fields, but {model.name} selects at most {limit} by {mode}",
            )
        )
    set_size = FIELD_SET_SIZE.get(model.name)
    out = []
    for k in range(n_fields):
        if set_size is None:  # evaluation cases: field k is LFErec field k + 1
            lferec, combination = k + 1, k
        else:  # field sets: field k is in set k // size + 1
            lferec, combination = k % set_size + 1, k // set_size
        if mode == "host":
            out.append(Activation(mode, k, k + 1, lferec))
        elif mode == "inputs":
            bits = tuple(bool(combination >> i & 1) for i in range(input_count(model)))
            out.append(Activation(mode, k, combination, lferec, bits))
        else:
            out.append(Activation(mode, k, combination + 1, lferec))
    return tuple(out)
