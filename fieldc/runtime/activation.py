"""Selection modes: what the controller does with the scanner to make field k the one
it acts on (DESIGN section 6, reference/sick-protocol.md "Selecting fields at run time").

- host: every field is evaluated at once (LMS1xx/LMS5xx evaluation cases); the controller
  acts on LFErec's result for field number k + 1 (evaluation case k + 1).
- inputs: the controller drives the scanner's digital inputs to combination k; evaluation
  case k + 1 is set up once in SOPAS ET to be active on that combination and to evaluate
  field k + 1. Input 1 is bit 0 of k.
- telegram: TiM7xx field sets, switched with `sWN ActiveFieldSet k` (after
  `sWN FieldSetSelectionMethod 1`). The public driver documentation calls the value "the
  index of the active field set" without fixing its base; fieldc writes k, 0-based,
  unconfirmed by a public capture (?).
"""

from __future__ import annotations

from dataclasses import dataclass

from fieldc.catalog import ScannerModel
from fieldc.errors import InputError, Problem


@dataclass(frozen=True, slots=True)
class Activation:
    """How field `field` (0-based index into fields.json) is activated.

    value: host -> LFErec field number (1-based); inputs -> the input combination (an
    integer whose bit i is input i + 1); telegram -> the ActiveFieldSet value.
    inputs: inputs mode only, the level of each input, input 1 first.
    """

    mode: str
    field: int
    value: int
    inputs: tuple[bool, ...] = ()

    def describe(self) -> str:
        if self.mode == "host":
            return f"act on LFErec field {self.value} (evaluation case {self.value})"
        if self.mode == "inputs":
            levels = " ".join(f"IN{i + 1}={int(b)}" for i, b in enumerate(self.inputs))
            return f"set inputs {levels} (combination {self.value})"
        return f"sWN ActiveFieldSet {self.value}"

    def as_dict(self) -> dict:
        data: dict = {"mode": self.mode, "value": self.value}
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
    if mode == "host":
        return tuple(Activation(mode, k, k + 1) for k in range(n_fields))
    if mode == "inputs":
        n_inputs = input_count(model)
        return tuple(
            Activation(mode, k, k, tuple(bool(k >> i & 1) for i in range(n_inputs)))
            for k in range(n_fields)
        )
    return tuple(Activation(mode, k, k) for k in range(n_fields))
