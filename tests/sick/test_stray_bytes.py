"""A serial port opened while the device was sending: the tail of a cut frame before the
first answer is skipped; the same bytes later on, or the other dialect, are a fault."""

from __future__ import annotations

import pytest

from fieldc.sick.cola import Telegram, frame
from fieldc.sick.transport import MAX_STRAY_BYTES, LinkError, PortSettings, Transport


class FakePort:
    """What pyserial's port offers the transport; reads return `incoming` in order."""

    def __init__(self, incoming: bytes):
        self.incoming = bytearray(incoming)
        self.written = bytearray()
        self.timeout: float | None = None

    def read(self, n: int) -> bytes:
        out = bytes(self.incoming[:n])
        del self.incoming[:n]
        return out

    def write(self, data: bytes) -> int:
        self.written += data
        return len(data)

    def flush(self) -> None:
        pass

    def reset_input_buffer(self) -> None:
        pass  # what is already here arrived after the open: a buffer reset cannot help

    @property
    def in_waiting(self) -> int:
        return len(self.incoming)

    def close(self) -> None:
        pass


def event(dialect: str) -> bytes:
    body = bytes(range(4, 44)) if dialect == "b" else b"1 0 2 1 0 0"
    return frame(b"sSN LFErec " + body, dialect)


def answer(dialect: str) -> bytes:
    return frame(b"sRA DeviceIdent 6 LMS151 5 V1.00", dialect)


def transport(incoming: bytes, dialect: str = "b") -> Transport:
    port = FakePort(incoming)
    settings = PortSettings(url="/dev/ttyFAKE", timeout_s=0.5, dialect=dialect)
    return Transport(settings, opener=lambda *a, **k: port)


def ask(t: Transport) -> Telegram:
    return t.request(Telegram("sRN", "DeviceIdent", b"", t.settings.dialect), "sRA")


@pytest.mark.parametrize("dialect", ["b", "a"])
@pytest.mark.parametrize("cut", [1, 5, 9, 23])
def test_the_tail_of_a_cut_frame_before_the_first_answer_is_skipped(dialect, cut):
    tail = event(dialect)[cut:]
    t = transport(tail + event(dialect) + answer(dialect), dialect)
    assert ask(t).name == "DeviceIdent"
    assert t.latest_event("LFErec") is not None  # the whole event after it was kept
    t.close()


@pytest.mark.parametrize("dialect", ["b", "a"])
def test_stray_bytes_after_the_first_frame_are_a_fault(dialect):
    t = transport(answer(dialect) + event(dialect)[5:] + answer(dialect), dialect)
    assert ask(t).name == "DeviceIdent"
    with pytest.raises(LinkError, match="bytes outside a CoLa"):
        ask(t)


def test_only_so_many_stray_bytes_are_skipped():
    t = transport(b"\x55" * (MAX_STRAY_BYTES + 10) + answer("b"))
    with pytest.raises(LinkError, match="bytes outside a CoLa-B frame"):
        ask(t)


def test_the_other_dialect_is_still_named_at_once():
    t = transport(answer("a") + answer("b"), "b")
    with pytest.raises(LinkError, match="try --dialect a"):
        ask(t)
