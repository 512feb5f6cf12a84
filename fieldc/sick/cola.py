"""CoLa framing: telegrams, CoLa-B and CoLa-A frames, an incremental frame splitter, sFA names.

CoLa-B frame: 02 02 02 02, u32 big-endian payload length, payload, XOR of the payload bytes.
CoLa-A frame: STX (0x02), payload text, ETX (0x03). The payload in both: the command type
(sRN, sWN, sMN, ...), one space, the name, then one space and the arguments if there are any
(binary in CoLa-B, space-separated tokens in CoLa-A). An error answer is `sFA` followed by a
u16 code (CoLa-B: directly, no space; CoLa-A: one space, then the code in hex).
Split CoLa-B frames by the length field only: 0x02 and 0x03 occur inside payloads.
"""

from __future__ import annotations

from dataclasses import dataclass, field

MAGIC = b"\x02\x02\x02\x02"
STX, ETX = 0x02, 0x03
MAX_PAYLOAD = 1 << 20  # a field variable is a few kB; anything larger is garbage
DIALECTS = ("b", "a")
DIALECT_NAMES = {"b": "CoLa-B", "a": "CoLa-A"}

SFA_NAMES = {
    0x01: "method access denied",
    0x02: "unknown method",
    0x03: "unknown variable",
    0x04: "local condition failed (value out of range)",
    0x05: "invalid data",
    0x07: "buffer overflow (too much data)",
    0x08: "buffer underflow (truncated write)",
    0x09: "unknown type",
    0x0A: "variable write access denied (not logged in, or level too low)",
    0x0C: "unknown CoLa command",
    0x0D: "server busy",
    0x0E: "flex array out of bounds",
    0x0F: "unknown event",
    0x10: "CoLa-A value overflow",
    0x11: "CoLa-A invalid character",
    0x14: "internal error",
}


def sfa_text(code: int) -> str:
    """'sFA 0x0A variable write access denied (...)' for an error code."""
    return f"sFA 0x{code:02X} {SFA_NAMES.get(code, 'unknown error code')}"


class FrameError(ValueError):
    """Bytes that are not a valid frame of the expected dialect."""


class StrayBytesError(FrameError):
    """`count` bytes before the next frame's start that are not a frame of either dialect
    (as the tail of a frame cut off when a serial port was opened mid-stream)."""

    def __init__(self, message: str, count: int):
        super().__init__(message)
        self.count = count


@dataclass(frozen=True)
class Telegram:
    """One CoLa telegram. `body` holds the arguments already encoded for `dialect`
    (never shown by repr: a login's body is a password hash)."""

    command: str  # sRN sWN sMN sEN (requests), sRA sWA sAN sEA sSN sFA (answers)
    name: str  # variable, method or event; "" for sFA
    body: bytes = field(default=b"", repr=False)
    dialect: str = "b"
    error_code: int | None = None  # sFA only

    @property
    def label(self) -> str:
        """What a message may name: command and name, never the arguments."""
        if self.command == "sFA":
            return sfa_text(self.error_code or 0)
        return f"{self.command} {self.name}"

    def payload(self) -> bytes:
        if self.command == "sFA":
            code = self.error_code or 0
            if self.dialect == "b":
                return b"sFA" + code.to_bytes(2, "big")
            return f"sFA {code:X}".encode("ascii")
        head = f"{self.command} {self.name}".encode("ascii")
        return head + (b" " + self.body if self.body else b"")

    def frame(self) -> bytes:
        return frame(self.payload(), self.dialect)


def error_telegram(code: int, dialect: str) -> Telegram:
    return Telegram("sFA", "", dialect=dialect, error_code=code)


def checksum(payload: bytes) -> int:
    x = 0
    for b in payload:
        x ^= b
    return x


def frame(payload: bytes, dialect: str = "b") -> bytes:
    """Wrap a payload into a CoLa-B or CoLa-A frame."""
    if dialect == "b":
        return MAGIC + len(payload).to_bytes(4, "big") + payload + bytes([checksum(payload)])
    if STX in payload or ETX in payload:
        raise ValueError("a CoLa-A payload cannot contain STX or ETX")
    return bytes([STX]) + payload + bytes([ETX])


def parse_payload(payload: bytes, dialect: str = "b") -> Telegram:
    """Split a frame's payload into a Telegram. Raises FrameError if it is not one."""
    command = payload[:3].decode("latin-1")
    if len(payload) < 3 or not command.isalpha():
        raise FrameError(f"not a CoLa telegram: {payload[:16]!r}")
    if command == "sFA":
        rest = payload[3:]
        if dialect == "b" and len(rest) == 2:
            code = int.from_bytes(rest, "big")
        elif dialect == "a" and rest[:1] == b" ":
            try:
                code = int(rest[1:].decode("ascii"), 16)
            except ValueError:
                raise FrameError(f"bad sFA code: {rest!r}") from None
        else:
            raise FrameError(f"bad sFA answer: {payload!r}")
        return error_telegram(code, dialect)
    if payload[3:4] != b" ":
        raise FrameError(f"no space after the command type: {payload[:16]!r}")
    end = payload.find(b" ", 4)
    name_bytes, body = (payload[4:], b"") if end < 0 else (payload[4:end], payload[end + 1 :])
    try:
        name = name_bytes.decode("ascii")
    except UnicodeDecodeError:
        raise FrameError(f"name is not ASCII: {name_bytes[:16]!r}") from None
    if not name:
        raise FrameError(f"telegram without a name: {payload[:16]!r}")
    return Telegram(command, name, body, dialect)


def _looks_like_cola_a(data: bytes) -> bool:
    return len(data) >= 2 and data[0] == STX and chr(data[1]).isalpha()


class FrameSplitter:
    """Incremental splitter: feed bytes, take complete payloads.

    `needed` is how many more bytes complete the unit being read (the 8-byte CoLa-B header,
    then exactly length + 1 bytes), so a reader never reads past a frame. `take()` returns
    the next complete payload or None; it raises FrameError (after discarding the bad
    bytes) on a wrong checksum, bytes outside a frame, or a frame of the other dialect.
    """

    def __init__(self, dialect: str = "b") -> None:
        if dialect not in DIALECTS:
            raise ValueError(f"unknown dialect {dialect!r}")
        self.dialect = dialect
        self._buf = bytearray()

    def feed(self, data: bytes) -> None:
        self._buf.extend(data)

    @property
    def needed(self) -> int:
        if self.dialect == "a":
            return 1
        if len(self._buf) < 8:
            return 8 - len(self._buf)
        length = int.from_bytes(self._buf[4:8], "big")
        return max(1, 8 + length + 1 - len(self._buf))

    @property
    def pending(self) -> int:
        """Bytes received but not yet part of a complete frame."""
        return len(self._buf)

    def take(self) -> bytes | None:
        return self._take_b() if self.dialect == "b" else self._take_a()

    def _take_b(self) -> bytes | None:
        buf = self._buf
        if len(buf) < 4:
            if buf and bytes(buf) != MAGIC[: len(buf)]:
                return self._discard_until_magic()
            return None
        if bytes(buf[:4]) != MAGIC:
            return self._discard_until_magic()
        if len(buf) < 8:
            return None
        length = int.from_bytes(buf[4:8], "big")
        if length > MAX_PAYLOAD:
            del buf[:4]
            raise FrameError(f"CoLa-B length {length} is implausible")
        if len(buf) < 8 + length + 1:
            return None
        payload = bytes(buf[8 : 8 + length])
        check = buf[8 + length]
        del buf[: 8 + length + 1]
        if checksum(payload) != check:
            raise FrameError(
                f"bad CoLa-B checksum: got {check:02x}, computed {checksum(payload):02x}"
            )
        return payload

    def _discard_until_magic(self) -> bytes | None:
        buf = self._buf
        start = bytes(buf).find(MAGIC, 1)
        junk = bytes(buf) if start < 0 else bytes(buf[:start])
        if start < 0:
            # keep a tail that may be the start of the magic
            keep = 0
            while keep < 3 and keep < len(junk) and junk[len(junk) - keep - 1] == STX:
                keep += 1
            junk = junk[: len(junk) - keep]
        del buf[: len(junk)]
        message = f"bytes outside a CoLa-B frame: {junk[:24]!r}"
        if _looks_like_cola_a(junk):
            hint = " (this looks like a CoLa-A answer: the port speaks CoLa-A, try --dialect a)"
            raise FrameError(message + hint)
        raise StrayBytesError(message, len(junk))

    def _take_a(self) -> bytes | None:
        buf = self._buf
        if not buf:
            return None
        if buf[0] != STX:
            end = buf.find(bytes([STX]))
            junk = bytes(buf) if end < 0 else bytes(buf[:end])
            del buf[: len(junk)]
            raise StrayBytesError(f"bytes outside a CoLa-A frame: {junk[:24]!r}", len(junk))
        if len(buf) >= 2 and buf[1] == STX:
            buf.clear()
            raise FrameError(
                "CoLa-B framing (02 02 02 02) received: the port speaks CoLa-B, try --dialect b"
            )
        end = buf.find(bytes([ETX]))
        if end < 0:
            if len(buf) > MAX_PAYLOAD:
                buf.clear()
                raise FrameError("CoLa-A frame without ETX")
            return None
        payload = bytes(buf[1:end])
        del buf[: end + 1]
        if STX in payload:
            raise FrameError(f"STX inside a CoLa-A frame: {payload[:24]!r}")
        return payload
