"""The monitor: joint angles in (one pose per line), for each pose whether the field the
lookup selects is free or infringed out (JSON lines), read from the scanner's LFErec.

LFErec (sick-protocol.md; layout as SICK's open-source driver parses it and as recorded
from a TiM781S): u16 field count, then per field u16 version, u8 field number (1-based),
u32 system counter, f32 distance scale, f32 distance offset, u32 angle scale, i32 angle
offset, u8 result (0 invalid, 1 free, 2 infringed), 3 x u16 (unknown), u16 time state and,
when it is 1, a time stamp (u16 year, 5 x u8 month..second, u32 microseconds).

The link asks for the current record per pose (`sRN LFErec`) over fieldc.sick's transport,
so every answer is fresh; in telegram mode it first switches the field set
(`sWN ActiveFieldSet`) when the pose needs another one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from fieldc.errors import DeviceError, InputError
from fieldc.runtime.lookup import Runtime, parse_angles

RESULT_NAMES = {0: "invalid", 1: "free", 2: "infringed"}


@dataclass(frozen=True)
class FieldResult:
    number: int  # LFErec field number, 1-based
    result: int  # 0 invalid, 1 free, 2 infringed


def decode_lferec(body: bytes, dialect: str = "b") -> dict[int, int]:
    """The results of an LFErec record's body (after `sSN LFErec ` / `sRA LFErec `):
    field number -> result. Raises DeviceError when it is not an LFErec record."""
    from fieldc.sick.values import DecodeError

    for always_timestamp in (False, True):
        try:
            return {f.number: f.result for f in _read_lferec(body, dialect, always_timestamp)}
        except DecodeError as exc:
            error = exc
    raise DeviceError(f"the scanner's LFErec record cannot be read: {error}")


def _read_lferec(body: bytes, dialect: str, always_timestamp: bool) -> list[FieldResult]:
    from fieldc.sick.values import reader

    r = reader(dialect, body)
    out = []
    for _ in range(r.int("u16")):
        r.int("u16")  # version
        number = r.int("u8")
        r.int("u32")  # system counter
        r.f32()  # distance scale
        r.f32()  # distance offset
        r.int("u32")  # angle scale
        r.int("i32")  # angle offset
        result = r.int("u8")
        for _ in range(3):
            r.int("u16")
        if r.int("u16") or always_timestamp:  # time state 1: a time stamp follows
            r.int("u16")
            for _ in range(5):
                r.int("u8")
            r.int("u32")
        out.append(FieldResult(number, result))
    r.done()
    return out


class ScannerLink:
    """LFErec results and field-set switching over one fieldc.sick Transport."""

    def __init__(self, transport):
        self.transport = transport
        self.dialect = transport.settings.dialect
        self.active_set: int | None = None

    def results(self) -> dict[int, int]:
        from fieldc.sick.cola import Telegram

        answer = self.transport.request(Telegram("sRN", "LFErec", b"", self.dialect), "sRA")
        return decode_lferec(answer.body, self.dialect)

    def activate_field_set(self, value: int) -> None:
        """`sWN ActiveFieldSet <u16 value>`, only when it changes."""
        from fieldc.sick.cola import Telegram
        from fieldc.sick.transport import RefusedError
        from fieldc.sick.values import writer

        if value == self.active_set:
            return
        w = writer(self.dialect)
        w.int("u16", value)
        try:
            self.transport.request(
                Telegram("sWN", "ActiveFieldSet", w.getvalue(), self.dialect), "sWA"
            )
        except RefusedError as exc:
            raise DeviceError(
                f"{exc}: the scanner does not take field sets by telegram; set "
                "FieldSetSelectionMethod to telegram once in SOPAS ET (it needs a higher "
                "access level)"
            ) from None
        self.active_set = value


def pose_record(rt: Runtime, line_no: int, text: str, link: ScannerLink) -> dict:
    """The JSON record for one input line. `state`: free | infringed | invalid (the scanner
    does not evaluate that field) | missing (LFErec does not report it) | stop (outside
    the joint box) | error (the line is no pose). Only `free` means the field is clear."""
    try:
        angles = parse_angles(text.replace(",", " ").split(), rt.joint_names)
        sel = rt.select(angles)
    except InputError as exc:
        return {"line": line_no, "state": "error", "free": False, "error": str(exc)}
    record: dict = {
        "line": line_no,
        "angles_deg": angles,
        "field": sel.field,
        "outside": sel.outside,
    }
    if sel.stop:
        record.update(state="stop", free=False)
        return record
    activation = sel.activation
    assert activation is not None
    if activation.mode == "telegram":
        link.activate_field_set(activation.value)
    code = link.results().get(activation.lferec_field)
    state = "missing" if code is None else RESULT_NAMES.get(code, "invalid")
    record.update(
        state=state,
        free=state == "free",
        lferec_field=activation.lferec_field,
        activation=activation.as_dict(),
    )
    return record


def run_monitor(
    rt: Runtime, lines: Iterable[str], link: ScannerLink, emit: Callable[[dict], None]
) -> int:
    """One record per pose line (blank lines and # comments skipped) until the input ends.
    Returns how many lines were no pose. DeviceError ends it (the link failed)."""
    bad = 0
    for line_no, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        record = pose_record(rt, line_no, text, link)
        bad += record["state"] == "error"
        emit(record)
    return bad
