"""The emulated scanner's field evaluation: what its LFErec records hold, in each model's
recorded layout (fieldc/sick/lferec.py).

- LMS1xx / LMS5xx: one entry per configured evaluable field variable k, as evaluation
  case k + 1 on field k + 1 (the README's one-time setup); nothing configured gives the
  empty record `0000`, as a real LMS511 sends. System counter: microseconds since the
  emulator started, modulo 2^32. An infringed entry carries the 15-byte infringement
  block, shaped like the recorded ones; its four values are the emulator's choice (the
  middle point of the field: angle index and stop distance in mm, twice), since what they
  mean on a real device is unconfirmed. An entry's header is its field's, with distance
  scale 1.0 as in every recorded LFErec (also the LMS511's, whose field variables say 2.0).
- TiM781: the active field set's 3 variables as fields 1..3 (result 0 when unconfigured),
  system counter 0 and no infringement block, as recorded.

Every entry has a time block: the emulator's device clock (1970-01-01 00:00 at its start,
as a real device whose clock was never set) at the moment the entry last changed, i.e. its
variable or its result, in whole milliseconds. A result is 1 free unless set otherwise
(`EmulatedScanner.set_result`: 2 infringed, or any other value for tests); unconfigured
fields are 0 invalid.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from datetime import datetime, timedelta
from functools import lru_cache

from fieldc.sick.fieldvar import FieldHeader, FieldVariable, decode_field
from fieldc.sick.lferec import INFRINGED, FieldResult, Record, TimeStamp, infringement_block

EPOCH = datetime(1970, 1, 1)  # a device clock that was never set starts here


@dataclass(frozen=True)
class Evaluated:
    """What the evaluation needs of a field variable."""

    header: FieldHeader
    configured: bool
    block_values: tuple[int, int, int, int]  # for the infringement block


@lru_cache(maxsize=256)
def evaluated(data: bytes) -> Evaluated | None:
    """A variable's header, whether it is configured and its block values; None when it is
    no field. Cached: decoding every field for every record (several a second) costs
    milliseconds."""
    f = decode_field(data)
    if not isinstance(f, FieldVariable):
        return None
    values = (0, 0, 0, 0)
    if f.segmented:
        p = f.segmented[len(f.segmented) // 2]
        stop_mm = min(round(p.stop * f.header.distance_scale), 0xFFFF)
        values = (p.angle_index, stop_mm, p.angle_index, stop_mm)
    h = f.header  # LFErec's distance scale is 1.0 in every recording (LMS511's fields: 2.0)
    header = FieldHeader(1.0, h.distance_offset_mm, h.angle_scale, h.angle_offset)
    return Evaluated(header, f.configured, values)


class Evaluation:
    """Per emulated scanner: its clock and each entry's last change. Not thread-safe on its
    own: EmulatedScanner calls it with its lock held."""

    def __init__(self, field_set_size: int | None):
        self.field_set_size = field_set_size
        self.started = time.monotonic()
        self._seen: dict[int, tuple[str, int, float]] = {}  # number -> variable, result, when

    def elapsed_s(self) -> float:
        return time.monotonic() - self.started

    def record(
        self, variables: dict[str, bytes], results: dict[str, int], active_set: int
    ) -> Record:
        """The LFErec record now; notes every entry that changed since the last call."""
        now = self.elapsed_s()
        fields = []
        for number, name, ev in self._entries(variables, active_set):
            result = results.get(name, 1) if ev.configured else 0
            last = self._seen.get(number)
            if last is None or last[:2] != (name, result):
                last = (name, result, now)
                self._seen[number] = last
            fields.append(
                FieldResult(
                    number,
                    result,
                    ev.header,
                    system_counter=0 if self.field_set_size else int(now * 1e6) % (1 << 32),
                    infringement=(
                        infringement_block(ev.block_values)
                        if result == INFRINGED and not self.field_set_size
                        else None
                    ),
                    time=clock(last[2]),
                )
            )
        return Record(tuple(fields))

    def _entries(self, variables: dict[str, bytes], active_set: int):
        """(field number, variable, Evaluated) of what a record reports."""
        fields = [(k, evaluated(v)) for k, v in sorted(variables.items())]
        evaluable = [(k, ev) for k, ev in fields if ev is not None]
        if self.field_set_size:
            first = self.field_set_size * (active_set - 1)
            chosen = evaluable[first : first + self.field_set_size]
            return [(i + 1, k, ev) for i, (k, ev) in enumerate(chosen)]
        return [(int(k[len("field") :]) + 1, k, ev) for k, ev in evaluable if ev.configured]


def clock(elapsed_s: float) -> TimeStamp:
    """The device clock `elapsed_s` after the start, whole milliseconds (as recorded)."""
    t = EPOCH + timedelta(milliseconds=int(elapsed_s * 1000))
    return TimeStamp(t.year, t.month, t.day, t.hour, t.minute, t.second, t.microsecond)
