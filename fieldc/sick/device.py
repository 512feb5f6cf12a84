"""The emulated scanner's behaviour, independent of how telegrams reach it (emulator.py).

It keeps field variables as CoLa-B payloads in memory; `mEEwriteall` writes them to the
state file (atomically), as the real device stores parameters permanently only then. It
checks the login hash per level, validates written structures and answers with the sFA
codes a device would: unknown variable 3, not logged in 0x0A, truncated 8, too long 7,
malformed 5, not fitting this device 4 (also a distance beyond the model's range).
`LFErec` records come in each model's recorded layout with time stamps (evaluation.py:
LMS1xx/LMS5xx every configured field k as field k + 1, with the infringement block when
infringed; TiM781 the active set's 3 fields as 1..3); every configured field is free
unless its result is set (`set_result`, `fieldc emulate --infringe`). `LIDinputstate` gets
a minimal record. Field-set models (TiM781: 16 sets of 3 consecutive variables) take
`sWN FieldSetSelectionMethod 1` (logged in) and then `sWN ActiveFieldSet <u16 1..16>`.

Events: `sEN LFErec 1` -> `sEA LFErec 1` and the current record as `sSN LFErec` right
away; the subscription belongs to the connection (its Session) until `sEN LFErec 0` ->
`sEA LFErec 0`. Other event names answer sFA 0x0F (unknown event), a value other than 0 or
1 sFA 0x04. While a connection is subscribed, emulator.py sends it `events(session)`
whenever `generation` moves (a result override, a field written, a field set selected:
what can change a field's result) and periodically. `wait_change` is what it waits on.
"""

from __future__ import annotations

import json
import os
import tempfile
import threading
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from fieldc.catalog import ScannerModel, angle_scale
from fieldc.errors import InputError
from fieldc.sick.cola import Telegram, error_telegram
from fieldc.sick.evaluation import Evaluation
from fieldc.sick.fieldvar import (
    FieldHeader,
    FieldVariable,
    Unavailable,
    decode_field,
    encode_field,
    unconfigured,
)
from fieldc.sick.lferec import encode_record
from fieldc.sick.login import FACTORY_PASSWORDS, password_hash
from fieldc.sick.telegrams import evaluable_variables, variable_name
from fieldc.sick.values import DecodeError, reader, writer

STATE_FORMAT = "fieldc.emulator/1"
WRITE_LEVEL = 3  # field variables need the authorized client level (or higher)
FIELD_SET_SIZE = {"TiM781": 3}  # models that switch field sets of this many variables
FIELD_SETS = 16
EVENTS = ("LFErec",)  # what `sEN` subscribes to; anything else is sFA 0x0F


@dataclass
class Session:
    """Per connection: the access level reached by SetAccessMode (0 = not logged in) and
    the events subscribed with `sEN name 1`."""

    level: int = 0
    events: set[str] = field(default_factory=set)


def factory_header(model: ScannerModel) -> FieldHeader:
    res = Fraction(1, 2) if Fraction(1, 2) in model.resolutions_deg else model.resolutions_deg[0]
    return FieldHeader(
        model.distance_scale, 0.0, angle_scale(res), round(model.angle_offset_deg * 1e4)
    )


def factory_variables(model: ScannerModel) -> dict[str, bytes]:
    """Evaluable variables unconfigured, the rest the one-byte answer (as the recordings)."""
    header = factory_header(model)
    n = evaluable_variables(model)
    return {
        variable_name(i): encode_field(unconfigured(header) if i < n else Unavailable())
        for i in range(model.field_variables)
    }


class EmulatedScanner:
    """A scanner's field variables and command handling. Thread-safe."""

    def __init__(
        self,
        model: ScannerModel,
        state_file: Path | None = None,
        password: str = FACTORY_PASSWORDS[3],
        deny_write: frozenset[str] = frozenset(),
    ):
        self.model = model
        self.state_file = Path(state_file) if state_file is not None else None
        self.passwords = {2: FACTORY_PASSWORDS[2], 3: password}
        self.deny_write = deny_write  # fault injection: writes answer sFA 0x0A
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self.generation = 0  # moves whenever a field's LFErec result may have changed
        self._clock = 0
        self.variables = self._load()
        self.results: dict[str, int] = {}  # variable -> LFErec result override (2 infringed)
        self.selection_method = 0  # FieldSetSelectionMethod: 0 inputs, 1 telegram
        self.active_field_set = 1  # 1-based
        self.evaluation = Evaluation(FIELD_SET_SIZE.get(model.name))
        self.evaluation.record(self.variables, self.results, 1)  # time stamps start now

    def set_result(self, variable: str, result: int) -> None:
        """Make LFErec report `result` for `variable` while it is configured (1 free, 2
        infringed; 0 invalid or any other u8 for tests); subscribed connections get a
        record (a real device reports a change at once)."""
        if not 0 <= result <= 0xFF:
            raise ValueError(f"an LFErec result is a u8, not {result}")
        with self._lock:
            if self.results.get(variable) != result:
                self.results[variable] = result
                self._bump()

    def _bump(self) -> None:
        """Called with the lock held: the LFErec results may differ now (and the entries
        that changed get their time stamp now)."""
        self.evaluation.record(self.variables, self.results, self.active_field_set)
        self.generation += 1
        self._changed.notify_all()

    def wait_change(self, seen: int, timeout_s: float) -> int:
        """Block until `generation` differs from `seen` or `timeout_s` passed; return it."""
        with self._changed:
            self._changed.wait_for(lambda: self.generation != seen, timeout_s)
            return self.generation

    def events(self, session: Session, dialect: str) -> list[Telegram]:
        """The `sSN` telegrams a subscribed connection gets now (none if not subscribed)."""
        with self._lock:
            self._clock += 1
            return [
                Telegram("sSN", name, self._record(name, dialect), dialect)
                for name in EVENTS
                if name in session.events
            ]

    # --- state ---------------------------------------------------------------------------

    def _load(self) -> dict[str, bytes]:
        if self.state_file is None or not self.state_file.exists():
            return factory_variables(self.model)
        where = str(self.state_file)
        try:
            doc = json.loads(self.state_file.read_text())
            if doc.get("format") != STATE_FORMAT:
                raise InputError(f"{where}: format: expected {STATE_FORMAT!r}")
            if doc.get("model") != self.model.name:
                raise InputError(
                    f"{where}: model: the state is of a {doc.get('model')}, not a {self.model.name}"
                )
            return {str(k): bytes.fromhex(v) for k, v in doc["variables"].items()}
        except (OSError, ValueError, KeyError, AttributeError, TypeError) as exc:
            raise InputError(f"{where}: not an emulator state file: {exc}") from None

    def snapshot(self) -> dict[str, bytes]:
        with self._lock:
            return dict(self.variables)

    def persist(self) -> None:
        """Write the variables to the state file atomically (temp file + os.replace)."""
        if self.state_file is None:
            return
        doc = {
            "format": STATE_FORMAT,
            "model": self.model.name,
            "variables": {k: v.hex() for k, v in self.variables.items()},
        }
        folder = self.state_file.parent
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".state-", dir=folder)
        try:
            with os.fdopen(fd, "w") as f:
                json.dump(doc, f, indent=1, sort_keys=True)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.state_file)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    # --- commands ------------------------------------------------------------------------

    def handle(self, request: Telegram, session: Session, dialect: str) -> list[Telegram]:
        """The answers (usually one) to `request`, encoded in `dialect`."""
        with self._lock:
            self._clock += 1
            return self._handle(request, session, dialect)

    def _handle(self, t: Telegram, session: Session, dialect: str) -> list[Telegram]:
        def answer(command: str, values: list[tuple[str, int]] | bytes = b"") -> Telegram:
            if isinstance(values, bytes):
                return Telegram(command, t.name, values, dialect)
            w = writer(dialect)
            for kind, value in values:
                w.int(kind, value)
            return Telegram(command, t.name, w.getvalue(), dialect)

        def fail(code: int) -> list[Telegram]:
            return [error_telegram(code, dialect)]

        if t.command == "sMN" and t.name == "SetAccessMode":
            try:
                r = reader(t.dialect, t.body)
                level, pw_hash = r.int("u8"), r.int("u32")
                r.done()
            except DecodeError as exc:
                return fail(exc.sfa_code)
            password = self.passwords.get(level)
            ok = password is not None and pw_hash == password_hash(password)
            session.level = level if ok else 0
            return [answer("sAN", [("u8", int(ok))])]
        if t.command == "sMN" and t.name == "mEEwriteall":
            if session.level < 2:
                return fail(0x01)
            self.persist()
            return [answer("sAN", [("u8", 1)])]
        if t.command == "sMN" and t.name == "Run":
            session.level = 0
            return [answer("sAN", [("u8", 1)])]
        if t.command == "sMN":
            return fail(0x02)
        if t.command == "sRN":
            if t.name in self.variables:
                data = self.variables[t.name]
                if dialect != "b":
                    data = encode_field(decode_field(data), dialect)
                return [answer("sRA", data)]
            if t.name in ("LFErec", "LIDinputstate"):
                return [answer("sRA", self._record(t.name, dialect))]
            if t.name in ("ActiveFieldSet", "FieldSetSelectionMethod") and self._sets:
                if t.name == "ActiveFieldSet":
                    return [answer("sRA", [("u16", self.active_field_set)])]
                return [answer("sRA", [("u8", self.selection_method)])]
            return fail(0x03)
        if t.command == "sWN" and t.name in ("ActiveFieldSet", "FieldSetSelectionMethod"):
            return self._write_field_set(t, session, dialect)
        if t.command == "sWN":
            return self._write(t, session, dialect)
        if t.command == "sEN":
            if t.name not in EVENTS:
                return fail(0x0F)
            try:
                r = reader(t.dialect, t.body)
                on = r.int("u8")
                r.done()
            except DecodeError as exc:
                return fail(exc.sfa_code)
            if on not in (0, 1):
                return fail(0x04)
            answers = [answer("sEA", [("u8", on)])]
            if on:
                session.events.add(t.name)
                answers.append(Telegram("sSN", t.name, self._record(t.name, dialect), dialect))
            else:
                session.events.discard(t.name)
            return answers
        return fail(0x0C)

    @property
    def _sets(self) -> int | None:
        return FIELD_SET_SIZE.get(self.model.name)

    def _write_field_set(self, t: Telegram, session: Session, dialect: str) -> list[Telegram]:
        if not self._sets:
            return [error_telegram(0x03, dialect)]
        try:
            r = reader(t.dialect, t.body)
            value = r.int("u16" if t.name == "ActiveFieldSet" else "u8")
            r.done()
        except DecodeError as exc:
            return [error_telegram(exc.sfa_code, dialect)]
        if t.name == "FieldSetSelectionMethod":
            if session.level < WRITE_LEVEL:
                return [error_telegram(0x0A, dialect)]
            if value not in (0, 1):
                return [error_telegram(0x04, dialect)]
            self.selection_method = value
        else:
            if self.selection_method != 1 or not 1 <= value <= FIELD_SETS:
                return [error_telegram(0x04, dialect)]
            self.active_field_set = value
            self._bump()  # a TiM reports the (new) set's fields
        return [Telegram("sWA", t.name, b"", dialect)]

    def _write(self, t: Telegram, session: Session, dialect: str) -> list[Telegram]:
        if t.name not in self.variables:
            return [error_telegram(0x03, dialect)]
        if session.level < WRITE_LEVEL or t.name in self.deny_write:
            return [error_telegram(0x0A, dialect)]
        try:
            var = decode_field(t.body, t.dialect)
        except DecodeError as exc:
            return [error_telegram(exc.sfa_code, dialect)]
        current = decode_field(self.variables[t.name])
        if isinstance(current, Unavailable) or not isinstance(var, FieldVariable):
            return [error_telegram(0x04, dialect)]
        if not self._fits(var):
            return [error_telegram(0x04, dialect)]
        self.variables[t.name] = encode_field(var, "b")
        self._bump()
        return [Telegram("sWA", t.name, b"", dialect)]

    def _fits(self, var: FieldVariable) -> bool:
        """Does `var` make sense on this device (header, type, angles, distances)? A
        distance beyond the model's range does not (a rectangle's: its reference point)."""
        h, m = var.header, self.model
        reach_raw = m.range_max_m * 1000.0 / m.distance_scale  # raw units; offset is 0
        scales = {angle_scale(r): r for r in m.resolutions_deg}  # exact resolution per scale
        if (
            h.distance_scale != m.distance_scale
            or h.distance_offset_mm != 0.0
            or h.angle_offset != round(m.angle_offset_deg * 1e4)
            or h.angle_scale not in scales
            or var.field_type not in (1, 2, 3)
        ):
            return False
        if var.segmented is not None:
            last = -1
            for p in var.segmented:
                angle_deg = p.angle_index * scales[h.angle_scale] + Fraction(m.angle_offset_deg)
                if p.angle_index <= last or not (m.angle_min_deg <= angle_deg <= m.angle_max_deg):
                    return False
                if p.start != 0xFFFF and p.start > p.stop:
                    return False
                if p.stop > reach_raw:
                    return False
                last = p.angle_index
        rectangles = [var.rectangle, var.dynamic.rectangle if var.dynamic else None]
        return all(r is None or r.ref_distance <= reach_raw for r in rectangles)

    def _record(self, name: str, dialect: str) -> bytes:
        """The LFErec record (evaluation.py) or a minimal LIDinputstate (4 inputs, all 0)."""
        if name == "LFErec":
            record = self.evaluation.record(self.variables, self.results, self.active_field_set)
            return encode_record(record, dialect)
        w = writer(dialect)
        w.int("u16", 0)
        w.int("u32", self._clock)
        for _ in range(4):
            w.int("u8", 0)
        w.int("u16", 0)
        return w.getvalue()
