"""LFErec events end to end: the emulator's `sEN LFErec 1|0` subscription per connection,
its `sSN LFErec` records (at once, on a change, periodically) and the transport's event
cache (subscribe, poll, next_event), over TCP and a pty, in CoLa-B and CoLa-A."""

from __future__ import annotations

import time

import pytest

from fieldc.catalog import MODELS
from fieldc.runtime.monitor import decode_lferec
from fieldc.sick.cola import Telegram
from fieldc.sick.device import EmulatedScanner, Session
from fieldc.sick.emulator import Emulator
from fieldc.sick.fieldvar import FieldHeader, FieldVariable, SegmentPoint, encode_field
from fieldc.sick.transport import LinkError, RefusedError

FIELD = FieldVariable(
    FieldHeader(1.0, 0.0, 5000, -450000), 2, 1, (SegmentPoint(250, 0xFFFF, 1200),)
)
ONLY_ON_CHANGE = 3600.0  # an event interval no test waits for: records come on a change only
FAST = 0.02  # s between periodic records where a test wants many


@pytest.fixture
def emulator():
    """start(dialect, interval, pty) -> (Emulator, URL); every emulator is stopped after."""
    running: list[Emulator] = []

    def start(dialect: str = "b", interval: float = ONLY_ON_CHANGE, pty: bool = False):
        scanner = EmulatedScanner(MODELS["LMS111"])
        scanner.variables["field000"] = encode_field(FIELD)  # LFErec field 1, free
        emu = Emulator(scanner, dialect, event_interval_s=interval)
        running.append(emu)
        if pty:
            return emu, emu.start_pty()
        host, port = emu.start_tcp()
        return emu, f"socket://{host}:{port}"

    yield start
    for emu in running:
        emu.stop()


def results(telegram: Telegram) -> dict[int, int]:
    assert (telegram.command, telegram.name) == ("sSN", "LFErec")
    return decode_lferec(telegram.body, telegram.dialect)


@pytest.mark.parametrize("dialect", ["b", "a"])
@pytest.mark.parametrize("over", ["tcp", "pty"])
def test_subscription_reports_every_change(emulator, connect, over, dialect):
    emu, url = emulator(dialect, pty=over == "pty")
    t = connect(url, dialect)
    mark = t.event_seq
    t.subscribe("LFErec")
    first = results(t.next_event("LFErec", after=mark))  # sent right after sEA LFErec 1
    assert first == {1: 1}  # field000 free; an LMS reports only configured fields
    for result in (2, 1, 2):  # infringed, cleared, infringed again
        mark = t.event_seq
        emu.scanner.set_result("field000", result)
        assert results(t.next_event("LFErec", after=mark))[1] == result
    t.subscribe("LFErec", on=False)


@pytest.mark.parametrize("over, dialect", [("tcp", "b"), ("pty", "a")])
def test_events_between_requests_are_kept(emulator, connect, over, dialect):
    emu, url = emulator(dialect, pty=over == "pty")
    t = connect(url, dialect)
    t.subscribe("LFErec")
    t.next_event("LFErec", after=0)
    mark, sent = t.event_seq, emu.events_sent
    emu.scanner.set_result("field000", 2)
    assert emu.wait_events_sent(sent + 1, timeout_s=10)  # on the wire before the request
    answer = t.request(Telegram("sRN", "field010", dialect=dialect), "sRA")
    assert answer.name == "field010"
    event = t.latest_event("LFErec")  # read while waiting for the answer, not dropped
    assert event is not None and event.seq == mark + 1
    assert results(event.telegram)[1] == 2
    assert t.next_event("LFErec", after=mark) == event.telegram  # no waiting: it is there


def test_periodic_records_and_none_after_unsubscribing(emulator, connect):
    _, url = emulator(interval=FAST)
    a, b = connect(url), connect(url)
    for t in (a, b):
        t.subscribe("LFErec")
        for _ in range(3):  # no change: these are the periodic ones
            t.next_event("LFErec")
    a.subscribe("LFErec", on=False)
    seen = a.event_seq  # every record sent before sEA LFErec 0 was read up to it
    start = time.monotonic()
    for _ in range(10):  # b keeps getting records meanwhile: so would a if it were sent any
        b.next_event("LFErec")
    per_record_s = (time.monotonic() - start) / 10
    a.request(Telegram("sRN", "field010"), "sRA")
    a.poll()
    assert a.event_seq == seen
    assert per_record_s < 1.0  # 0.02 s asked; generous for a loaded machine


def test_unknown_event_and_bad_values(emulator, connect):
    _, url = emulator()
    t = connect(url)
    with pytest.raises(RefusedError, match="sEN LMDscandata refused: sFA 0x0F unknown event"):
        t.subscribe("LMDscandata")
    assert t.request(Telegram("sRN", "field010"), "sRA").body == b"\x00"  # still fine
    scanner = EmulatedScanner(MODELS["LMS111"])
    session = Session()
    (answer,) = scanner.handle(Telegram("sEN", "LFErec", b"\x02"), session, "b")
    assert answer.error_code == 0x04 and not session.events
    (answer,) = scanner.handle(Telegram("sEN", "LFErec", b""), session, "b")
    assert answer.error_code == 0x08  # truncated


def test_no_event_in_time_is_a_link_error(emulator, connect):
    _, url = emulator()
    t = connect(url, timeout_s=0.3)
    t.subscribe("LFErec")
    t.next_event("LFErec", after=0)
    with pytest.raises(LinkError, match=r"no LFErec event from socket://\S+ within 0\.3 s"):
        t.next_event("LFErec")  # nothing changes, and no periodic record for an hour
    assert t.is_open  # nothing was cut short: the connection is still good
    t.subscribe("LFErec", on=False)


@pytest.mark.parametrize("over", ["tcp", "pty"])
def test_dropped_connection_while_waiting_for_events(emulator, connect, over):
    emu, url = emulator(pty=over == "pty")
    t = connect(url)
    t.subscribe("LFErec")
    t.next_event("LFErec", after=0)
    emu.stop()  # the scanner goes away
    with pytest.raises(LinkError, match=f"connection to {url} lost") as info:
        t.next_event("LFErec")
    assert info.value.exit_code == 4
    assert not t.is_open
    with pytest.raises(LinkError, match="not connected"):
        t.next_event("LFErec")
