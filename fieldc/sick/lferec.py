"""LFErec, the scanner's field-evaluation record (`sSN LFErec ...` events, `sRA LFErec ...`
answers): decoded into frozen dataclasses and encoded back byte for byte.

Layout after `sSN LFErec ` (big-endian in CoLa-B; one token per value in CoLa-A):

    u16 field count, then per field:
      u16 version (1 in every recording)
      u8  field number, 1-based (LMS1xx/5xx: the evaluation case; TiM781: 1..3 in the
          active field set)
      u32 system counter (LMS511: the device's microseconds since power-on, modulo 2^32,
          when it built the record (?); TiM781: always 0)
      f32 distance scale, f32 distance offset, u32 angle scale, i32 angle offset (as in a
          field variable's header)
      u8  result: 0 invalid, 1 free, 2 infringed; any other value is kept as it came
          (`state` "unknown"), never read as free
      u16 infringement count, 0 or 1, then that many 15-byte blocks (below)
      u16 + bytes  name (flex string; empty in every recording)
      u16 + bytes  comment (flex string; empty in every recording)
      u16 time state, 0 or 1, then when 1 a time block: u16 year, u8 month, day, hour,
          minute, second, u32 microseconds

How the middle part was told apart. SICK's open-source driver (sick_scan_xd,
parseLFErecMsg) reads the three u16 after the result as "dummy" words and, for LMS1xx and
LMS5xx only, skips 15 more bytes when any of them is non-zero. SICK's LD-MRS library
(libsick_ldmrs, evalCaseResultDecoder) names the same positions: the length of an array
aFieldInfringement, then the case name and the comment as strings, then the time block's
count. The recordings fit that reading exactly: a free or invalid field has `0000 0000
0000` (no infringement, empty name, empty comment); every infringed LMS511 field has
`0001` (one infringement block), 15 bytes, then `0000 0000`. Both readings take the same
bytes on every recorded frame; this one also reads a non-empty name or comment.

The 15-byte infringement block (LMS511 only; a TiM781 sends none, also when infringed):
what can be told from 8 recorded blocks is its shape, u16 0, u8 3, four u16 values, u16 0,
u16 0xFFFF, e.g. `0000 03 0213 01b9 023a 0130 0000 ffff`. The four values look like two
(beam index, distance) pairs of the infringing object (beam 531 at 441, beam 570 at 304 on
a 1/6-degree LMS511; two pairs of one infringement are sometimes equal), but no document
confirms that, so they are not given a meaning: the block is kept as its 15 bytes
(`infringement`, CoLa-B order) and written back unchanged. In CoLa-A it is read and
written as the eight values u16 u8 u16 u16 u16 u16 u16 u16 (derived: no CoLa-A recording).

Time block: every recorded field carries one, and within one record the stamps differ:
they read as the time each entry last changed (its result; on a TiM781 also when the
field set was switched), on a device clock that starts at 1970-01-01 00:00 when it was
never set (?). LMS511: the field infringed since 00:00:26 after power-on, the free ones
since 03:31; its system counter, taken as microseconds modulo 2^32, is 4 s past the newest
stamp. All recorded stamps are whole milliseconds. Decoding never checks the date: it is
information, not evidence.

Refused (DecodeError): a time state or infringement count other than 0 or 1, truncated or
trailing data, the same field number twice. A record with 0 fields decodes (an LMS511
sends `0000` when no evaluation case is configured); `read_record` turns that into an
error that names the cause.
"""

from __future__ import annotations

from dataclasses import dataclass

from fieldc.errors import DeviceError
from fieldc.sick.fieldvar import FieldHeader
from fieldc.sick.values import DecodeError, Reader, Writer, reader, writer

RESULT_NAMES = {0: "invalid", 1: "free", 2: "infringed"}
INFRINGED = 2
BLOCK_KINDS = ("u16", "u8", "u16", "u16", "u16", "u16", "u16", "u16")  # 15 bytes
BLOCK_BYTES = 15
HEX_LIMIT = 2048  # bytes of an unreadable record shown in the error message
_WIDTH = {"u8": 1, "u16": 2}


@dataclass(frozen=True)
class TimeStamp:
    """The device clock (1970-01-01 00:00 at power-on when it was never set)."""

    year: int  # u16
    month: int  # u8
    day: int  # u8
    hour: int  # u8
    minute: int  # u8
    second: int  # u8
    microsecond: int  # u32

    def __str__(self) -> str:
        return (
            f"{self.year:04d}-{self.month:02d}-{self.day:02d} "
            f"{self.hour:02d}:{self.minute:02d}:{self.second:02d}.{self.microsecond:06d}"
        )


@dataclass(frozen=True)
class FieldResult:
    """One field's entry of an LFErec record."""

    number: int  # u8, 1-based field number
    result: int  # u8: 0 invalid, 1 free, 2 infringed, anything else unknown
    header: FieldHeader = FieldHeader(1.0, 0.0, 5000, -450000)
    version: int = 1  # u16
    system_counter: int = 0  # u32
    infringement: bytes | None = None  # the 15-byte block (CoLa-B order), or none
    name: str = ""
    comment: str = ""
    time: TimeStamp | None = None

    def __post_init__(self) -> None:
        if self.infringement is not None and len(self.infringement) != BLOCK_BYTES:
            raise ValueError(f"an infringement block is {BLOCK_BYTES} bytes")

    @property
    def state(self) -> str:
        """invalid | free | infringed | unknown (a result value outside 0..2)."""
        return RESULT_NAMES.get(self.result, "unknown")


@dataclass(frozen=True)
class Record:
    fields: tuple[FieldResult, ...]

    def results(self) -> dict[int, int]:
        """Field number -> result value."""
        return {f.number: f.result for f in self.fields}


# --- decoding ------------------------------------------------------------------------------


def decode_record(body: bytes, dialect: str = "b") -> Record:
    """The record in `body` (after `sSN LFErec `). Raises DecodeError when it is not one."""
    r = reader(dialect, body)
    fields = tuple(_read_field(r) for _ in range(r.int("u16")))
    r.done()
    numbers = [f.number for f in fields]
    if len(set(numbers)) != len(numbers):
        raise DecodeError(f"field numbers repeat: {numbers}")
    return Record(fields)


def _read_field(r: Reader) -> FieldResult:
    version = r.int("u16")
    number = r.int("u8")
    counter = r.int("u32")
    header = FieldHeader(r.f32(), r.f32(), r.int("u32"), r.int("i32"))
    result = r.int("u8")
    count = r.int("u16")
    if count not in (0, 1):
        raise DecodeError(f"field {number}: infringement count {count}, expected 0 or 1")
    block = _read_block(r) if count else None
    name, comment = r.flex(), r.flex()
    time_state = r.int("u16")
    if time_state not in (0, 1):
        raise DecodeError(f"field {number}: time state {time_state}, expected 0 or 1")
    time = None
    if time_state:
        year = r.int("u16")
        month, day, hour, minute, second = (r.int("u8") for _ in range(5))
        time = TimeStamp(year, month, day, hour, minute, second, r.int("u32"))
    return FieldResult(number, result, header, version, counter, block, name, comment, time)


def _read_block(r: Reader) -> bytes:
    return b"".join(r.int(k).to_bytes(_WIDTH[k], "big") for k in BLOCK_KINDS)


# --- encoding ------------------------------------------------------------------------------


def encode_record(record: Record, dialect: str = "b") -> bytes:
    """The body of `sSN LFErec ` for `record` (decode_record's inverse, byte for byte)."""
    w = writer(dialect)
    w.int("u16", len(record.fields))
    for f in record.fields:
        _write_field(w, f)
    return w.getvalue()


def _write_field(w: Writer, f: FieldResult) -> None:
    w.int("u16", f.version)
    w.int("u8", f.number)
    w.int("u32", f.system_counter)
    w.f32(f.header.distance_scale)
    w.f32(f.header.distance_offset_mm)
    w.int("u32", f.header.angle_scale)
    w.int("i32", f.header.angle_offset)
    w.int("u8", f.result)
    w.int("u16", 0 if f.infringement is None else 1)
    if f.infringement is not None:
        pos = 0
        for kind in BLOCK_KINDS:
            w.int(kind, int.from_bytes(f.infringement[pos : pos + _WIDTH[kind]], "big"))
            pos += _WIDTH[kind]
    w.flex(f.name)
    w.flex(f.comment)
    w.int("u16", 0 if f.time is None else 1)
    if f.time is not None:
        t = f.time
        w.int("u16", t.year)
        for value in (t.month, t.day, t.hour, t.minute, t.second):
            w.int("u8", value)
        w.int("u32", t.microsecond)


def infringement_block(values: tuple[int, int, int, int]) -> bytes:
    """A block shaped like the recorded ones (u16 0, u8 3, the four u16 `values`, u16 0,
    u16 0xFFFF); what the four values mean on a real device is unconfirmed."""
    words = (0, 3, *values, 0, 0xFFFF)
    return b"".join(v.to_bytes(_WIDTH[k], "big") for k, v in zip(BLOCK_KINDS, words, strict=True))


# --- for the monitor -----------------------------------------------------------------------


def frame_hex(body: bytes, dialect: str, command: str = "sSN") -> str:
    """The whole frame of an LFErec record in hex (as in vectors/lferec-real.txt), cut at
    HEX_LIMIT bytes of body."""
    from fieldc.sick.cola import Telegram

    shown = body[:HEX_LIMIT]
    text = Telegram(command, "LFErec", shown, dialect).frame().hex()
    if len(body) > HEX_LIMIT:
        text += f" (first {HEX_LIMIT} of {len(body)} bytes)"
    return text


def read_record(body: bytes, dialect: str = "b") -> Record:
    """decode_record for the monitor: DeviceError (exit 4) when the record cannot be read,
    with its hex so that a user can send it in, or when it holds no field at all."""
    try:
        record = decode_record(body, dialect)
    except DecodeError as exc:
        raise DeviceError(
            f"the scanner's LFErec record cannot be read: {exc}; please report it with "
            f"this frame: {frame_hex(body, dialect)}"
        ) from None
    if not record.fields:
        raise DeviceError(
            "the scanner's LFErec record holds no field: no fields or evaluation cases are "
            "configured in the scanner; upload the build (fieldc upload), then set up the "
            "evaluation cases (docs: selection-modes.md)"
        )
    return record
