"""The LFErec codec (fieldc/sick/lferec.py) against frames recorded from real LMS511 and
TiM781S scanners (vectors/lferec-real.txt, with SICK's driver's decoding), against a
reader written here after the driver's rule, and the emulator's records in each model's
layout: the same structure as the recordings byte for byte apart from values, round trips
in both dialects, infringed fields, unknown results, empty records and refusals."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from sickhelpers import load_lferec_vectors

from fieldc.catalog import MODELS
from fieldc.errors import DeviceError
from fieldc.sick.cola import FrameSplitter, Telegram, parse_payload
from fieldc.sick.device import EmulatedScanner, Session
from fieldc.sick.fieldvar import FieldHeader, FieldVariable, SegmentPoint, encode_field
from fieldc.sick.lferec import (
    FieldResult,
    Record,
    TimeStamp,
    decode_record,
    encode_record,
    read_record,
)
from fieldc.sick.values import DecodeError

VECTORS = load_lferec_vectors()
IDS = [f"{device}-{recording}" for device, recording, _, _ in VECTORS]


def body_of(frame: bytes) -> bytes:
    splitter = FrameSplitter("b")
    splitter.feed(frame)
    payload = splitter.take()
    assert payload is not None and splitter.take() is None
    t = parse_payload(payload, "b")
    assert (t.command, t.name) == ("sSN", "LFErec")
    return t.body


def driver_rule(body: bytes, lms: bool) -> tuple[dict[int, int], list[tuple[int, int]]]:
    """The results as SICK's driver's rule reads them, written here from its description:
    per field 24 bytes of header and result, three u16 words, on LMS1xx/5xx 15 more bytes
    when any word is non-zero, a u16 time state and, when it is not 0, 11 bytes of time.
    Also the spans (start, end) of the bytes that hold values rather than structure:
    field number, system counter, result, the block's four u16, hour..microseconds."""
    pos, results, values = 2, {}, []
    for _ in range(int.from_bytes(body[:2], "big")):
        number, result = body[pos + 2], body[pos + 23]
        values += [(pos + 2, pos + 7), (pos + 23, pos + 24)]
        words = [int.from_bytes(body[pos + 24 + 2 * i : pos + 26 + 2 * i], "big") for i in range(3)]
        pos += 30
        if lms and any(words):
            values.append((pos - 1, pos + 7))  # the four u16 of the block
            pos += 15
        time_state = int.from_bytes(body[pos : pos + 2], "big")
        pos += 2
        if time_state:
            values.append((pos + 4, pos + 11))  # hour .. microseconds
            pos += 11
        results[number] = result
    assert pos == len(body), "the driver's rule leaves bytes over"
    return results, values


@pytest.mark.parametrize("device, recording, frame, want", VECTORS, ids=IDS)
def test_every_recorded_frame_reads_as_sicks_driver_reads_it(device, recording, frame, want):
    body = body_of(frame)
    record = decode_record(body)
    assert record.results() == want
    assert read_record(body).results() == want
    assert driver_rule(body, lms=device == "LMS511")[0] == want
    assert all(f.time is not None and f.time.year == 1970 for f in record.fields)
    for f in record.fields:  # LMS511: an infringed field has its block, a free one none
        assert (f.infringement is not None) == (device == "LMS511" and f.result == 2)


@pytest.mark.parametrize("device, recording, frame, want", VECTORS, ids=IDS)
def test_every_recorded_frame_reencodes_byte_for_byte(device, recording, frame, want):
    record = decode_record(body_of(frame))
    assert Telegram("sSN", "LFErec", encode_record(record)).frame() == frame
    ascii_body = encode_record(record, "a")  # derived CoLa-A form: the same record back
    assert decode_record(ascii_body, "a") == record


def test_the_recorded_infringement_blocks_have_one_shape():
    blocks = [
        f.infringement
        for _, _, frame, _ in VECTORS
        for f in decode_record(body_of(frame)).fields
        if f.infringement is not None
    ]
    assert len(blocks) == 4  # 2 frames of the LMS511, 2 infringed fields each
    for b in blocks:
        assert b[:3] == b"\x00\x00\x03" and b[-4:] == b"\x00\x00\xff\xff"


# --- the emulator's records --------------------------------------------------------------


def lms511_field(k: int) -> FieldVariable:
    """An LMS511 field at 1/6 degree, as the recorded device was set up."""
    header = FieldHeader(2.0, 0.0, 1667, -50000)
    points = tuple(SegmentPoint(i, 0xFFFF, 900 + i) for i in range(400, 700, 50))
    return FieldVariable(header, 2, k + 1, points)


def tim_field(k: int) -> FieldVariable:
    header = FieldHeader(1.0, 0.0, 3333, -450000)
    return FieldVariable(header, 2, k + 1, (SegmentPoint(300, 0xFFFF, 2000),))


def emulated(model: str, fields: dict[int, FieldVariable], results: dict[int, int]) -> bytes:
    scanner = EmulatedScanner(MODELS[model])
    for k, var in fields.items():
        scanner.variables[f"field{k:03d}"] = encode_field(var)
    for k, result in results.items():
        scanner.set_result(f"field{k:03d}", result)
    answers = scanner.handle(Telegram("sEN", "LFErec", b"\x01"), Session(), "b")
    assert answers[1].command == "sSN"
    return answers[1].body


def masked(body: bytes, lms: bool) -> bytes:
    _, spans = driver_rule(body, lms)
    out = bytearray(body)
    for start, end in spans:
        out[start:end] = bytes(end - start)
    return bytes(out)


@pytest.mark.parametrize(
    "recording", ["20210301_lms511#165", "20210302_lms511#124", "fieldset_trial_0001#155"]
)
def test_emulator_records_have_the_recorded_structure(recording):
    """The same bytes as the recorded frame everywhere but in the values (field number,
    system counter, result, the block's four numbers, time of day): header, version,
    infringement count and block shape, name, comment, time state, date."""
    device, _, frame, want = next(v for v in VECTORS if v[1] == recording)
    body = body_of(frame)
    if device == "LMS511":
        fields = {k: lms511_field(k) for k in range(len(want))}
        results = {n - 1: r for n, r in want.items()}
    else:  # TiM781 set 1: an unconfigured field reports 0, the others theirs
        fields = {n - 1: tim_field(n - 1) for n, r in want.items() if r != 0}
        results = {n - 1: r for n, r in want.items() if r != 0}
    mine = emulated(device, fields, results)
    lms = device == "LMS511"
    assert decode_record(mine).results() == want
    assert len(mine) == len(body)
    assert masked(mine, lms) == masked(body, lms)


@pytest.mark.parametrize("model", sorted(MODELS))
@pytest.mark.parametrize("dialect", ["b", "a"])
def test_emulator_records_round_trip_in_each_models_layout(model, dialect):
    scanner = EmulatedScanner(MODELS[model])
    tim = model == "TiM781"
    m = MODELS[model]
    header = FieldHeader(
        m.distance_scale, 0.0, 3333 if tim else 5000, round(m.angle_offset_deg * 1e4)
    )
    configured = [3, 4, 5] if tim else [0, 2, 3, 7]  # TiM781: set 2
    for k in configured:
        scanner.variables[f"field{k:03d}"] = encode_field(
            FieldVariable(header, 2, k + 1, (SegmentPoint(200, 0xFFFF, 3000 + k),))
        )
    scanner.set_result("field003", 2)
    scanner.set_result("field004" if tim else "field007", 3)  # an unknown result
    scanner.selection_method, scanner.active_field_set = 1, 2
    session = Session()
    answers = scanner.handle(
        Telegram("sEN", "LFErec", b"1" if dialect == "a" else b"\x01", dialect), session, dialect
    )
    body = answers[1].body
    record = decode_record(body, dialect)
    assert encode_record(record, dialect) == body
    if tim:  # the active set's 3 fields as 1..3; no block, system counter 0
        assert record.results() == {1: 2, 2: 3, 3: 1}
        assert all(f.infringement is None and f.system_counter == 0 for f in record.fields)
    else:  # every configured field k as k + 1; the infringed one with its block
        assert record.results() == {1: 1, 3: 1, 4: 2, 8: 3}
        blocks = {f.number: f.infringement for f in record.fields}
        assert [n for n, b in blocks.items() if b is not None] == [4]
        stop_mm = round(3003 * m.distance_scale).to_bytes(2, "big")  # field003's middle point
        point = (200).to_bytes(2, "big") + stop_mm
        assert blocks[4] == b"\x00\x00\x03" + point + point + b"\x00\x00\xff\xff"
    assert [f.state for f in record.fields].count("unknown") == 1
    assert all(f.time is not None and f.time.year == 1970 for f in record.fields)


def test_emulator_stamps_an_entry_when_it_changes():
    scanner = EmulatedScanner(MODELS["LMS111"])
    for k in (0, 1):
        scanner.variables[f"field{k:03d}"] = encode_field(lms111_field(k))
    first = decode_record(scanner._record("LFErec", "b")).fields
    scanner.evaluation.started -= 5.0  # five seconds later
    scanner.set_result("field001", 2)
    second = {f.number: f for f in decode_record(scanner._record("LFErec", "b")).fields}
    assert second[1].time == first[0].time  # unchanged: the same stamp
    t = second[2].time
    assert t is not None and (t.minute, t.second) >= (0, 5)


def lms111_field(k: int) -> FieldVariable:
    header = FieldHeader(1.0, 0.0, 5000, -450000)
    return FieldVariable(header, 2, k + 1, (SegmentPoint(270, 0xFFFF, 1500),))


# --- the codec's own properties ----------------------------------------------------------

TIMES = st.builds(
    TimeStamp,
    st.integers(0, 0xFFFF),
    *(st.integers(0, 0xFF) for _ in range(5)),
    st.integers(0, 0xFFFFFFFF),
)
TEXT = st.text(
    st.characters(min_codepoint=0x20, max_codepoint=0xFF, exclude_characters=" "), max_size=8
)
F32 = st.floats(width=32, allow_nan=False)


@st.composite
def records(draw, names: bool = True) -> Record:
    numbers = draw(st.lists(st.integers(0, 0xFF), unique=True, max_size=6))
    fields = []
    for number in numbers:
        fields.append(
            FieldResult(
                number,
                draw(st.integers(0, 0xFF)),
                FieldHeader(
                    draw(F32),
                    draw(F32),
                    draw(st.integers(0, 2**32 - 1)),
                    draw(st.integers(-(2**31), 2**31 - 1)),
                ),
                draw(st.integers(0, 0xFFFF)),
                draw(st.integers(0, 2**32 - 1)),
                draw(st.none() | st.binary(min_size=15, max_size=15)),
                draw(TEXT) if names else "",
                draw(TEXT) if names else "",
                draw(st.none() | TIMES),
            )
        )
    return Record(tuple(fields))


@given(records(), st.sampled_from(["b", "a"]))
def test_decode_encode_round_trip(record, dialect):
    assert decode_record(encode_record(record, dialect), dialect) == record


@given(records(names=False))
def test_the_drivers_rule_agrees_where_names_are_empty(record):
    """SICK's driver's rule (skip 15 bytes when a word is non-zero) and this decoder read
    the same results from every record without a name or comment, the recorded case."""
    body = encode_record(record)
    assert driver_rule(body, lms=True)[0] == record.results()
    if all(f.infringement is None for f in record.fields):
        assert driver_rule(body, lms=False)[0] == record.results()


def test_a_record_with_no_field_names_the_cause():
    assert decode_record(b"\x00\x00") == Record(())
    with pytest.raises(DeviceError) as info:
        read_record(b"\x00\x00")
    assert "no fields or evaluation cases are configured" in str(info.value)
    assert "upload the build" in str(info.value) and "evaluation cases" in str(info.value)


def free_field(number: int = 1, **kw) -> FieldResult:
    return FieldResult(number, 1, **kw)


@pytest.mark.parametrize(
    "body, why",
    [
        (encode_record(Record((free_field(),)))[:-1], "truncated"),
        (encode_record(Record((free_field(),))) + b"\x00", "left over"),
        (encode_record(Record((free_field(1), free_field(1)))), "field numbers repeat"),
        (encode_record(Record((free_field(),)))[:-2] + b"\x00\x02", "time state 2"),
    ],
)
def test_unreadable_records_exit_4_with_their_hex(body, why):
    with pytest.raises(DecodeError, match=why):
        decode_record(body)
    with pytest.raises(DeviceError) as info:
        read_record(body)
    message = str(info.value)
    assert message.startswith("the scanner's LFErec record cannot be read: ")
    assert Telegram("sSN", "LFErec", body).frame().hex() in message


def test_an_infringement_count_above_1_is_refused():
    body = bytearray(encode_record(Record((free_field(),))))
    body[2 + 24 : 2 + 26] = b"\x00\x02"
    with pytest.raises(DecodeError, match="infringement count 2"):
        decode_record(bytes(body))


def test_a_huge_unreadable_record_is_cut_in_the_message():
    body = b"\x00\x01" + bytes(5000)
    with pytest.raises(DeviceError, match=r"\(first 2048 of 5002 bytes\)"):
        read_record(body)


def test_the_sra_answer_of_sicks_test_emulator():
    """The `sRA LFErec` body that SICK's own test emulator answers (sick_scan_xd,
    testcase_generator.cpp; data only): a TiM781 layout, fields 1:0 2:1 3:1."""
    body = bytes.fromhex(
        "0003000101000000003f8000000000000000000d05fff9223000000000000000000107b201010304"
        "1d00076e58000102000000003f8000000000000000000d05fff9223001000000000000000107b201"
        "0103041d00076e58000103000000003f8000000000000000000d05fff9223001000000000000000107"
        "b2010103041d00076e58"
    )
    assert read_record(body).results() == {1: 0, 2: 1, 3: 1}
    assert driver_rule(body, lms=False)[0] == {1: 0, 2: 1, 3: 1}
