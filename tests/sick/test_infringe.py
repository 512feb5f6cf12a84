"""Infringing the emulator's fields from outside: `fieldc emulate --infringe FIELD[@FROM[-TO]]`
and `--control` lines on stdin, parsed, scheduled, and seen end to end in the LFErec
records of a running `fieldc emulate` as a client reads them."""

from __future__ import annotations

import re
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner
from sickhelpers import REPO

from fieldc.catalog import MODELS
from fieldc.cli import main
from fieldc.sick.device import EmulatedScanner
from fieldc.sick.fieldvar import FieldHeader, FieldVariable, SegmentPoint, encode_field
from fieldc.sick.infringe import (
    Infringement,
    SpecError,
    parse_control,
    parse_infringement,
    schedule,
)
from fieldc.sick.lferec import decode_record
from fieldc.sick.transport import PortSettings, Transport

LMS = MODELS["LMS111"]


def test_specs():
    assert parse_infringement("3", LMS) == Infringement("field003", 0.0, None)
    assert parse_infringement("field003@2.5", LMS) == Infringement("field003", 2.5, None)
    assert parse_infringement("9@1-4", LMS) == Infringement("field009", 1.0, 4.0)
    assert parse_infringement("47", MODELS["TiM781"]).variable == "field047"


@pytest.mark.parametrize(
    "spec, message",
    [
        ("10", "a LMS111 evaluates fields 0..9"),
        ("x", "expected a field index 0..9 or fieldNNN"),
        ("3@", "expected FIELD[@FROM[-TO]]"),
        ("3@1e3", "expected FIELD[@FROM[-TO]]"),
        ("3@-1", "expected FIELD[@FROM[-TO]]"),
        ("3@4-2", "TO 2 is not after FROM 4"),
        ("3@١", "expected FIELD[@FROM[-TO]]"),  # an Arabic-Indic digit is no number here
    ],
)
def test_bad_specs(spec, message):
    with pytest.raises(SpecError, match=re.escape(message)):
        parse_infringement(spec, LMS)


def test_schedule_merges_overlapping_intervals():
    specs = [parse_infringement(s, LMS) for s in ("1@2-5", "1@4-8", "2@3", "1@10")]
    assert schedule(specs) == [
        (2.0, "field001", 2),
        (3.0, "field002", 2),
        (8.0, "field001", 1),
        (10.0, "field001", 2),
    ]
    assert schedule([]) == []


def test_control_lines():
    assert parse_control("infringe 3", LMS) == ("field003", 2)
    assert parse_control("free field003  # cleared", LMS) == ("field003", 1)
    assert parse_control("result 3 7", LMS) == ("field003", 7)
    assert parse_control("   # nothing", LMS) is None
    for bad in ("infringe", "result 3 256", "explode 3", "result 3 -1"):
        with pytest.raises(SpecError):
            parse_control(bad, LMS)


def test_a_bad_spec_is_a_usage_error():
    result = CliRunner().invoke(main, ["emulate", "--infringe", "3@4-2"])
    assert result.exit_code == 2 and "--infringe" in result.stderr
    assert "TO 2 is not after FROM 4" in result.stderr


def results_until(t: Transport, want: dict[int, int], timeout_s: float = 10.0) -> dict[int, int]:
    """Read records until one shows `want` (a subset of its results); that record's results."""
    deadline = time.monotonic() + timeout_s
    seen: dict[int, int] = {}
    while time.monotonic() < deadline:
        seen = decode_record(t.next_event("LFErec").body).results()
        if all(seen.get(k) == v for k, v in want.items()):
            return seen
    raise AssertionError(f"never saw {want}; last {seen}")


def test_emulate_infringes_on_schedule_and_on_control_lines(tmp_path):
    state = tmp_path / "state.json"
    scanner = EmulatedScanner(LMS, state)
    field = FieldVariable(
        FieldHeader(1.0, 0.0, 5000, -450000), 2, 1, (SegmentPoint(250, 0xFFFF, 900),)
    )
    for k in (0, 1):
        scanner.variables[f"field{k:03d}"] = encode_field(field)
    scanner.persist()
    args = ["--listen", "127.0.0.1:0", "--model", "LMS111", "--state", str(state)]
    args += ["--event-interval", "0.05", "--infringe", "0@1-2.5", "--control"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "fieldc.cli", "emulate", *args],
        cwd=REPO,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdin is not None
        url = proc.stdout.readline().strip()
        started = time.monotonic()  # the schedule's time 0 is just before this
        assert url.startswith("socket://"), url
        t = Transport(PortSettings(url=url, timeout_s=5))
        try:
            t.subscribe("LFErec")
            first = decode_record(t.next_event("LFErec", after=0).body).results()
            if time.monotonic() - started < 0.9:  # surely before FROM: both free
                assert first == {1: 1, 2: 1}
            results_until(t, {1: 2})  # from 1 s on: field 0 is LFErec field 1
            results_until(t, {1: 1})  # after 2.5 s free again
            proc.stdin.write("infringe 1\n")
            proc.stdin.flush()
            results_until(t, {1: 1, 2: 2})
            proc.stdin.write("bogus\nresult 1 3\n")
            proc.stdin.flush()
            results_until(t, {2: 3})
            t.subscribe("LFErec", on=False)
        finally:
            t.close()
    finally:
        proc.terminate()  # SIGTERM: the emulator stops
        _, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    assert "field000: result 2 (infringed)" in err and "field000: result 1 (free)" in err
    assert "control line 2: expected `infringe FIELD`" in err
    assert "field001: result 2 (infringed)" in err and "field001: result 3 (unknown)" in err
    assert "Traceback" not in err
