"""The emulated scanner: login, sFA codes for bad writes, persistence only on mEEwriteall,
LFErec / LIDinputstate, dialects; directly and over loopback TCP."""

from __future__ import annotations

import json
import socket
import struct

import pytest
from sickhelpers import load_vectors

from fieldc.catalog import MODELS
from fieldc.errors import InputError
from fieldc.sick.cola import Telegram
from fieldc.sick.device import EmulatedScanner, Session, factory_variables
from fieldc.sick.emulator import Emulator
from fieldc.sick.fieldvar import (
    FieldHeader,
    FieldVariable,
    Rectangle,
    SegmentPoint,
    Unavailable,
    decode_field,
    encode_field,
)
from fieldc.sick.login import login_telegram
from fieldc.sick.transport import LinkError, PortSettings, RefusedError, Transport
from fieldc.sick.values import BinaryReader

HEADER = FieldHeader(1.0, 0.0, 5000, -450000)
FIELD = FieldVariable(HEADER, 2, 1, (SegmentPoint(250, 0xFFFF, 1200),), name="FIELD1")


def ask(scanner, session, t):
    answers = scanner.handle(t, session, "b")
    assert len(answers) == 1
    return answers[0]


def logged_in(scanner, level=3, password="client"):
    session = Session()
    a = ask(scanner, session, login_telegram(level, password))
    assert (a.command, a.body) == ("sAN", b"\x01")
    return session


def sfa(answer):
    assert answer.command == "sFA", answer
    return answer.error_code


@pytest.fixture
def scanner(tmp_path):
    return EmulatedScanner(MODELS["LMS111"], tmp_path / "state.json")


def test_factory_state_matches_the_recordings(scanner):
    recorded = {v: d for v, a, d in load_vectors("lms111-fields.txt") if a == "sRA"}
    factory = factory_variables(MODELS["LMS111"])
    for name in [f"field{i:03d}" for i in range(1, 30)]:
        assert factory[name] == recorded[name]
    assert set(factory) == set(recorded)


def test_login_levels_and_passwords(scanner):
    s = Session()
    assert ask(scanner, s, login_telegram(3, "wrong")).body == b"\x00"
    assert s.level == 0
    assert ask(scanner, s, login_telegram(4, "client")).body == b"\x00"
    assert ask(scanner, s, login_telegram(2, "main")).body == b"\x01" and s.level == 2
    custom = EmulatedScanner(MODELS["LMS111"], password="s3cret")
    assert ask(custom, Session(), login_telegram(3, "client")).body == b"\x00"
    assert ask(custom, Session(), login_telegram(3, "s3cret")).body == b"\x01"
    assert sfa(ask(scanner, s, Telegram("sMN", "SetAccessMode", b"\x03\x00"))) == 0x08


def test_write_refusals(scanner):
    body = encode_field(FIELD)
    anon = Session()
    assert sfa(ask(scanner, anon, Telegram("sWN", "field000", body))) == 0x0A
    s = logged_in(scanner)
    assert (
        sfa(ask(scanner, logged_in(scanner, 2, "main"), Telegram("sWN", "field000", body))) == 0x0A
    )
    assert sfa(ask(scanner, s, Telegram("sWN", "field030", body))) == 0x03
    assert sfa(ask(scanner, s, Telegram("sWN", "field000", body[:-3]))) == 0x08
    assert sfa(ask(scanner, s, Telegram("sWN", "field000", body + b"\x00"))) == 0x07
    assert sfa(ask(scanner, s, Telegram("sWN", "field010", body))) == 0x04
    wrong_scale = FieldVariable(FieldHeader(2.0, 0.0, 5000, -450000), 2, 1, FIELD.segmented)
    assert sfa(ask(scanner, s, Telegram("sWN", "field000", encode_field(wrong_scale)))) == 0x04
    outside = FieldVariable(HEADER, 2, 1, (SegmentPoint(541, 0xFFFF, 100),))
    assert sfa(ask(scanner, s, Telegram("sWN", "field000", encode_field(outside)))) == 0x04
    before = scanner.snapshot()
    assert scanner.snapshot() == before == factory_variables(MODELS["LMS111"])
    a = ask(scanner, s, Telegram("sWN", "field000", body))
    assert (a.command, a.name) == ("sWA", "field000")
    assert ask(scanner, s, Telegram("sRN", "field000")).body == body
    assert sfa(ask(scanner, s, Telegram("sRN", "field030"))) == 0x03
    assert sfa(ask(scanner, s, Telegram("sMN", "mNoSuchMethod"))) == 0x02
    assert sfa(ask(scanner, s, Telegram("sXY", "field000"))) == 0x0C


def test_persisted_only_by_meewriteall(scanner, tmp_path):
    state = tmp_path / "state.json"
    s = logged_in(scanner)
    ask(scanner, s, Telegram("sWN", "field000", encode_field(FIELD)))
    ask(scanner, s, Telegram("sMN", "Run"))
    assert not state.exists()
    assert EmulatedScanner(MODELS["LMS111"], state).snapshot() == factory_variables(
        MODELS["LMS111"]
    )
    assert sfa(ask(scanner, Session(), Telegram("sMN", "mEEwriteall"))) == 0x01
    s = logged_in(scanner)
    assert ask(scanner, s, Telegram("sMN", "mEEwriteall")).body == b"\x01"
    restarted = EmulatedScanner(MODELS["LMS111"], state)
    assert decode_field(restarted.snapshot()["field000"]) == FIELD
    assert restarted.snapshot() == scanner.snapshot()
    assert [p.name for p in tmp_path.iterdir()] == ["state.json"]  # no temp files left
    # Run logs out
    ask(scanner, s, Telegram("sMN", "Run"))
    assert sfa(ask(scanner, s, Telegram("sWN", "field000", encode_field(FIELD)))) == 0x0A


def test_state_file_of_another_model_is_refused(scanner, tmp_path):
    s = logged_in(scanner)
    ask(scanner, s, Telegram("sMN", "mEEwriteall"))
    with pytest.raises(InputError, match="state is of a LMS111, not a LMS511"):
        EmulatedScanner(MODELS["LMS511"], tmp_path / "state.json")
    (tmp_path / "bad.json").write_text("{nope")
    with pytest.raises(InputError, match="not an emulator state file"):
        EmulatedScanner(MODELS["LMS111"], tmp_path / "bad.json")


def test_lferec_and_inputs(scanner):
    s = logged_in(scanner)
    ask(scanner, s, Telegram("sWN", "field000", encode_field(FIELD)))
    answers = scanner.handle(Telegram("sEN", "LFErec", b"\x01"), s, "b")
    assert [(a.command, a.name, a.body[:1]) for a in answers][0] == ("sEA", "LFErec", b"\x01")
    record = answers[1]
    assert (record.command, record.name) == ("sSN", "LFErec")
    # an LMS reports its configured fields only: one entry of 43 bytes, as a recorded free
    # entry (no infringement, empty name and comment, a time block)
    r = BinaryReader(record.body)
    assert r.int("u16") == 1 and len(record.body) == 2 + 43
    assert (r.int("u16"), r.int("u8")) == (1, 1)  # version, field number
    r.int("u32")  # system counter
    assert (r.f32(), r.f32(), r.int("u32"), r.int("i32")) == (1.0, 0.0, 5000, -450000)
    assert r.int("u8") == 1  # free
    assert [r.int("u16") for _ in range(4)] == [0, 0, 0, 1]  # time state 1
    assert r.int("u16") == 1970
    [r.int("u8") for _ in range(5)]
    assert r.int("u32") % 1000 == 0  # whole milliseconds, as recorded
    r.done()
    inputs = ask(scanner, s, Telegram("sRN", "LIDinputstate"))
    assert len(inputs.body) == 12
    assert sfa(ask(scanner, s, Telegram("sEN", "LMDscandata", b"\x01"))) == 0x0F


def test_cola_a_answers(scanner):
    s = Session()
    a = scanner.handle(login_telegram(3, "client", "a"), s, "a")[0]
    assert a.payload() == b"sAN SetAccessMode 1"
    a = scanner.handle(Telegram("sRN", "field003", dialect="a"), s, "a")[0]
    assert a.payload() == b"sRA field003 3F800000 00000000 1388 FFF92230 2 0 0 0 0 0 1 0 0"
    a = scanner.handle(Telegram("sRN", "field010", dialect="a"), s, "a")[0]
    assert a.payload() == b"sRA field010 0"
    body = encode_field(FIELD, "a")
    assert scanner.handle(Telegram("sWN", "field000", body, "a"), s, "a")[0].command == "sWA"
    assert decode_field(scanner.snapshot()["field000"]) == FIELD
    assert isinstance(decode_field(scanner.snapshot()["field010"]), Unavailable)
    bad = scanner.handle(Telegram("sWN", "field000", b"3F80000Z", "a"), s, "a")[0]
    assert bad.payload() == b"sFA 11"


def test_over_tcp_silence_in_the_other_dialect(emulators, connect):
    _, url = emulators.start()
    b = connect(url)
    assert b.request(Telegram("sRN", "field010"), "sRA").body == b"\x00"
    with pytest.raises(RefusedError, match="sFA 0x03 unknown variable") as info:
        b.request(Telegram("sRN", "field099"), "sRA")
    assert info.value.code == 3
    a = connect(url, dialect="a", timeout_s=0.3)
    with pytest.raises(
        LinkError,
        match=r"no answer from socket://127\.0\.0\.1:\d+ within 0\.3 s "
        r"to sRN field000 \(is .* check --dialect",
    ):
        a.request(Telegram("sRN", "field000", dialect="a"), "sRA")


def test_state_file_is_json_with_hex(scanner, tmp_path):
    s = logged_in(scanner)
    ask(scanner, s, Telegram("sMN", "mEEwriteall"))
    doc = json.loads((tmp_path / "state.json").read_text())
    assert doc["format"] == "fieldc.emulator/1" and doc["model"] == "LMS111"
    assert bytes.fromhex(doc["variables"]["field010"]) == b"\x00"


def test_set_result_shows_in_lferec(scanner):
    s = logged_in(scanner)
    ask(scanner, s, Telegram("sWN", "field000", encode_field(FIELD)))
    scanner.set_result("field000", 2)
    body = ask(scanner, s, Telegram("sRN", "LFErec")).body
    r = BinaryReader(body)
    assert r.int("u16") == 1 and len(body) == 2 + 58  # as a recorded infringed LMS511 entry
    r.int("u16"), r.int("u8"), r.int("u32"), r.f32(), r.f32(), r.int("u32"), r.int("i32")
    assert r.int("u8") == 2  # infringed
    assert r.int("u16") == 1  # one 15-byte infringement block follows


def test_field_set_selection_on_tim781(tmp_path):
    tim = EmulatedScanner(MODELS["TiM781"])
    anon = Session()
    u16 = (3).to_bytes(2, "big")
    assert sfa(ask(tim, anon, Telegram("sWN", "ActiveFieldSet", u16))) == 0x04  # method inputs
    assert sfa(ask(tim, anon, Telegram("sWN", "FieldSetSelectionMethod", b"\x01"))) == 0x0A
    s = logged_in(tim)
    assert ask(tim, s, Telegram("sWN", "FieldSetSelectionMethod", b"\x01")).command == "sWA"
    assert ask(tim, anon, Telegram("sWN", "ActiveFieldSet", u16)).command == "sWA"
    assert ask(tim, anon, Telegram("sRN", "ActiveFieldSet")).body == u16
    assert sfa(ask(tim, anon, Telegram("sWN", "ActiveFieldSet", (17).to_bytes(2, "big")))) == 4
    assert sfa(ask(tim, anon, Telegram("sWN", "ActiveFieldSet", b"\x01"))) == 0x08
    lms = EmulatedScanner(MODELS["LMS111"])
    assert sfa(ask(lms, anon, Telegram("sWN", "ActiveFieldSet", u16))) == 0x03


@pytest.mark.parametrize(
    "point, fits",
    [
        (SegmentPoint(250, 0xFFFF, 56000), False),  # 56 m on a 20 m LMS111 (issue 16)
        (SegmentPoint(250, 0xFFFF, 20001), False),
        (SegmentPoint(250, 0xFFFF, 20000), True),  # the range itself
        (SegmentPoint(250, 30000, 0xFFFF), False),  # a start beyond the range, stop too
    ],
)
def test_a_distance_beyond_the_models_range_gets_sfa_4(scanner, point, fits):
    s = logged_in(scanner)
    var = FieldVariable(HEADER, 2, 1, (SegmentPoint(240, 0xFFFF, 1200), point))
    answer = ask(scanner, s, Telegram("sWN", "field000", encode_field(var)))
    if fits:
        assert answer.command == "sWA"
    else:
        assert sfa(answer) == 0x04
        assert decode_field(scanner.snapshot()["field000"]) != var  # not taken


def test_a_rectangle_beyond_the_models_range_gets_sfa_4(scanner):
    s = logged_in(scanner)
    far = FieldVariable(HEADER, 1, 1, rectangle=Rectangle(0, 25000, 0, 500, 500))
    assert sfa(ask(scanner, s, Telegram("sWN", "field000", encode_field(far)))) == 0x04
    near = FieldVariable(HEADER, 1, 1, rectangle=Rectangle(0, 2500, 0, 500, 500))
    assert ask(scanner, s, Telegram("sWN", "field000", encode_field(near))).command == "sWA"


def test_a_connection_reset_at_once_prints_no_traceback(capfd):
    """An RST right after connect: the emulator used to print getpeername's OSError
    traceback (issue 16); it must close that connection quietly and serve the next."""
    logged: list[str] = []
    with Emulator(EmulatedScanner(MODELS["LMS111"]), log=logged.append) as emu:
        host, port = emu.start_tcp()
        for _ in range(20):
            c = socket.create_connection((host, port))
            c.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            c.close()  # linger 0: the close sends RST
        t = Transport(PortSettings(url=f"socket://{host}:{port}", timeout_s=5))
        try:
            assert t.request(Telegram("sRN", "field010"), "sRA").body == b"\x00"
        finally:
            t.close()
    err = capfd.readouterr().err
    assert "Traceback" not in err and "OSError" not in err, err
    assert logged.count("connection from 127.0.0.1") == 21
