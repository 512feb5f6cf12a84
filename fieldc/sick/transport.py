"""The client side of a CoLa connection over pyserial: a device path (/dev/ttyUSB0, a pty) or
anything else `serial.serial_for_url` takes (socket://HOST:2112).

A request writes one frame and reads frames until its answer: the 8-byte CoLa-B header,
then exactly length + 1 bytes, under one overall deadline. Event frames (sSN) in between
and answers to other requests (late answers after a timeout on a serial line, which a
reopen does not cut off) are skipped. Every failure is a DeviceError: `LinkError` when the
connection can no longer be trusted (timeout, bad checksum, closed, wrong dialect: reopen
before going on), `RefusedError` when the device answered sFA (the connection is fine).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from fieldc.errors import DeviceError
from fieldc.sick.cola import DIALECT_NAMES, FrameError, FrameSplitter, Telegram, parse_payload

DEFAULT_TIMEOUT_S = 30.0  # the device can be silent for up to 30 s after some changes
ANSWERS = ("sRA", "sWA", "sAN", "sEA", "sSN")  # answer and event telegrams


class LinkError(DeviceError):
    """The connection failed or cannot be trusted any more."""


class RefusedError(DeviceError):
    """The device answered a request with sFA `code`."""

    def __init__(self, message: str, code: int):
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class PortSettings:
    url: str  # /dev/ttyUSB0, /dev/pts/3, socket://192.168.0.1:2112, ...
    baudrate: int = 115200  # serial only; must match the device
    bytesize: int = 8
    parity: str = "N"  # N E O M S
    stopbits: float = 1
    timeout_s: float = DEFAULT_TIMEOUT_S
    dialect: str = "b"  # b: CoLa-B, a: CoLa-A

    @classmethod
    def from_options(cls, url, baudrate, bytesize, parity, stopbits, timeout_s, dialect):
        """From the command line's serial options (bytesize and stopbits as the text
        click's choices give)."""
        return cls(
            url=url,
            baudrate=baudrate,
            bytesize=int(bytesize),
            parity=parity,
            stopbits=float(stopbits) if stopbits == "1.5" else int(stopbits),
            timeout_s=timeout_s,
            dialect=dialect,
        )


class Transport:
    """One connection to a scanner. Opens lazily; `reopen()` starts a fresh connection."""

    def __init__(self, settings: PortSettings, opener: Callable | None = None):
        self.settings = settings
        self._opener = opener
        self._ser: Any = None  # a pyserial port once open
        self._splitter = FrameSplitter(settings.dialect)
        self._answered = False  # has anything answered on this connection yet?

    @property
    def url(self) -> str:
        return self.settings.url

    def open(self) -> None:
        if self._ser is not None:
            return
        import serial

        opener = self._opener or serial.serial_for_url
        s = self.settings
        try:
            self._ser = opener(
                s.url,
                baudrate=s.baudrate,
                bytesize=s.bytesize,
                parity=s.parity,
                stopbits=s.stopbits,
                timeout=s.timeout_s,
            )
        except (serial.SerialException, ValueError, OSError) as exc:
            raise LinkError(f"cannot open {s.url}: {exc}") from None
        self._splitter = FrameSplitter(s.dialect)
        self._answered = False
        try:
            self._ser.reset_input_buffer()  # whatever a previous connection left unread
        except (serial.SerialException, OSError, AttributeError):
            pass

    def close(self) -> None:
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except Exception:  # noqa: BLE001 - closing a broken port must not mask the cause
                pass

    def reopen(self) -> None:
        self.close()
        self.open()

    def __enter__(self) -> Transport:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def request(self, telegram: Telegram, answer: str, timeout_s: float | None = None) -> Telegram:
        """Send `telegram`, return its answer (command `answer`, same name).
        Raises RefusedError on sFA and LinkError on any connection problem."""
        import serial

        self.open()
        assert self._ser is not None
        timeout = self.settings.timeout_s if timeout_s is None else timeout_s
        try:
            self._ser.write(telegram.frame())
            self._ser.flush()
        except (serial.SerialException, OSError) as exc:
            self.close()
            raise LinkError(f"cannot send {telegram.label} to {self.url}: {exc}") from None
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_telegram(deadline, telegram, timeout)
            self._answered = True
            if reply.command == "sFA":
                code = reply.error_code or 0
                raise RefusedError(f"{telegram.label} refused: {reply.label}", code)
            if reply.command in ANSWERS and (reply.command, reply.name) != (answer, telegram.name):
                continue  # an event, or a late answer to an earlier request
            if reply.command != answer:
                self.close()
                raise LinkError(
                    f"unexpected telegram {reply.label} from {self.url} to {telegram.label}"
                )
            return reply

    def _read_telegram(self, deadline: float, request: Telegram, timeout: float) -> Telegram:
        import serial

        assert self._ser is not None
        while True:
            try:
                payload = self._splitter.take()
                if payload is not None:
                    return parse_payload(payload, self.settings.dialect)
            except FrameError as exc:
                self.close()
                raise LinkError(f"bad answer from {self.url} to {request.label}: {exc}") from None
            left = deadline - time.monotonic()
            if left <= 0:
                pending = self._splitter.pending
                self.close()
                hint = (
                    f" ({pending} bytes of an incomplete frame arrived)"
                    if pending
                    else ""
                    if self._answered
                    else f" (is {self.url} a scanner port speaking "
                    f"{DIALECT_NAMES[self.settings.dialect]}? a port of the other dialect "
                    "stays silent: check --dialect; raise --timeout if the device is slow)"
                )
                raise LinkError(
                    f"no answer from {self.url} within {timeout:.1f} s to {request.label}{hint}"
                )
            try:
                self._ser.timeout = left
                want = self._splitter.needed
                if self.settings.dialect == "a":
                    want = max(want, self._ser.in_waiting)
                chunk = self._ser.read(want)
            except (serial.SerialException, OSError) as exc:
                self.close()
                raise LinkError(
                    f"connection to {self.url} lost while waiting for the answer to "
                    f"{request.label}: {exc}"
                ) from None
            self._splitter.feed(chunk)
