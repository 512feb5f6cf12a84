"""Faults during an upload: each ends in a DeviceError (exit 4) with a clear message, the
emulator's persisted state is byte for byte what it was, and where the device could be
reached again its fields in memory are the previous ones too.

Frame numbers of an upload to an LMS111 (30 variables, field030 unknown):
1 login, 2-31 sRN field000-029, 32 sRN field030 (sFA 3), 33-42 sWN field000-009,
43-52 sRN read-back, 53 mEEwriteall, 54 Run.
"""

from __future__ import annotations

import functools

import pytest
from sickhelpers import TINY_FIELDS, make_fields_doc, write_build

from fieldc.errors import DeviceError
from fieldc.sick.emulator import Faults, parse_faults
from fieldc.sick.login import password_hash
from fieldc.sick.upload import upload_build

# five fields, so that every variable the faults hit (field000..field004) differs from the
# new build's (three fields)
PREVIOUS = [[1500 + 100 * k] * 7 for k in range(4)] + [[0, 0, 2200, 2200, 0, 0, 0]]


@pytest.fixture
def device_with_fields(emulators, connect, tmp_path):
    """A state file holding an earlier upload: restoring has something to restore."""
    state = tmp_path / "state.json"
    _, url = emulators.start(state=state)
    old = write_build(tmp_path / "old", make_fields_doc(PREVIOUS, machine="old"))
    upload_build(old, connect(url), "client", verify=False)
    emulators.stop_all()
    return state


@pytest.fixture
def faulty_upload(emulators, connect, tmp_path, device_with_fields):
    """upload_faulty on device_with_fields: faulty_upload(**options) -> the message."""
    return functools.partial(upload_faulty, emulators, connect, tmp_path, device_with_fields)


def upload_faulty(
    emulators,
    connect,
    tmp_path,
    state,
    *,
    password="client",
    level=3,
    timeout_s=2.0,
    dialect="b",
    **start,
) -> str:
    """Upload a new build to an emulator started with start (faults, ...); the upload must
    fail with a DeviceError (exit 4) that leaves the persisted state and the fields in
    memory as they were and names no password. Returns its message."""
    persisted = state.read_bytes()
    emu, url = emulators.start(state=state, **start)
    before = emu.scanner.snapshot()
    build = write_build(tmp_path / "new", make_fields_doc(TINY_FIELDS))
    with pytest.raises(DeviceError) as info:
        upload_build(
            build,
            connect(url, dialect=dialect, timeout_s=timeout_s),
            password,
            level=level,
            verify=False,
        )
    assert info.value.exit_code == 4
    assert state.read_bytes() == persisted, "the persisted state changed"
    message = str(info.value)
    secret = f"{password_hash(password):08x}"
    assert password not in message and secret not in message.lower()
    assert emu.scanner.snapshot() == before, "the fields in memory changed"
    return message


def test_connection_dropped_mid_write(faulty_upload):
    message = faulty_upload(faults=Faults(drop_after=34))
    assert "while waiting for the answer to sWN field002" in message
    assert "wrote the previous field000, field001, field002 back and sent Run" in message
    assert "the scanner is as it was" in message


def test_corrupted_answer(faulty_upload):
    message = faulty_upload(faults=Faults(corrupt_answer=36))
    assert "bad answer from socket://127.0.0.1:" in message
    assert "to sWN field003: bad CoLa-B checksum" in message
    assert "the scanner is as it was" in message


def test_wrong_password(faulty_upload):
    message = faulty_upload(password="not-the-password")
    assert message.startswith("login at level 3 (authorized client) refused by socket://")
    assert "wrong password" in message
    assert message.endswith("\nnothing was written: the scanner is as it was")


def test_access_denied_part_way(faulty_upload):
    message = faulty_upload(deny_write=frozenset({"field001"}))
    assert message.startswith(
        "sWN field001 refused: sFA 0x0A variable write access denied (not logged in, or "
        "level too low)"
    )
    assert "wrote the previous field000 back and sent Run: the scanner is as it was" in message


def test_level_too_low(faulty_upload):
    message = faulty_upload(password="main", level=2)
    assert message.startswith("sWN field000 refused: sFA 0x0A")
    assert "nothing had been written; sent Run: the scanner is as it was" in message


def test_timeout(faulty_upload):
    message = faulty_upload(timeout_s=0.5, faults=Faults(delay_answer=(35, 1.5)))
    assert "no answer from socket://127.0.0.1:" in message
    assert "within 0.5 s to sWN field002" in message
    assert "the scanner is as it was" in message


def test_meewriteall_lost_restores_and_saves_the_previous_fields(faulty_upload):
    message = faulty_upload(faults=Faults(drop_after=52))
    assert message.startswith("saving failed: connection to socket://")
    assert "to sMN mEEwriteall" in message
    assert "back and saved them and sent Run: the scanner is as it was" in message


def test_wrong_dialect_answer(faulty_upload):
    message = faulty_upload(faults=Faults(wrong_dialect=True))
    assert "to sMN SetAccessMode: bytes outside a CoLa-B frame" in message
    assert "looks like a CoLa-A answer" in message and "--dialect a" in message


def test_client_in_the_wrong_dialect_hears_nothing(faulty_upload):
    message = faulty_upload(timeout_s=0.3, dialect="a")
    assert "no answer from socket://127.0.0.1:" in message
    assert "within 0.3 s to sMN SetAccessMode" in message and "check --dialect" in message


def test_nothing_listening(tmp_path, connect):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    build = write_build(tmp_path / "b", make_fields_doc(TINY_FIELDS))
    with pytest.raises(DeviceError, match=rf"cannot open socket://127.0.0.1:{port}"):
        upload_build(build, connect(f"socket://127.0.0.1:{port}"), "client", verify=False)


def test_parse_faults():
    faults, deny = parse_faults(["drop-after=5", "delay=4:2.5", "wrong-dialect", "deny-write=f"])
    assert faults == Faults(drop_after=5, delay_answer=(4, 2.5), wrong_dialect=True)
    assert deny == {"f"}
    with pytest.raises(ValueError, match="bad fault 'drop=1'"):
        parse_faults(["drop=1"])


def test_ctrl_c_mid_write_restores(emulators, connect, tmp_path, device_with_fields):
    """A KeyboardInterrupt while the 35th request (sWN field002) is in flight."""
    persisted = device_with_fields.read_bytes()
    emu, url = emulators.start(state=device_with_fields)
    before = emu.scanner.snapshot()
    transport = connect(url)
    calls = {"n": 0}
    real_request = transport.request

    def request(telegram, answer, timeout_s=None):
        calls["n"] += 1
        if calls["n"] == 35:
            transport._ser.write(telegram.frame())  # sent, then the user presses Ctrl-C
            raise KeyboardInterrupt
        return real_request(telegram, answer, timeout_s)

    transport.request = request
    build = write_build(tmp_path / "new", make_fields_doc(TINY_FIELDS))
    with pytest.raises(DeviceError) as info:
        upload_build(build, transport, "client", verify=False)
    assert str(info.value).startswith("interrupted (Ctrl-C)\nwrote the previous field000, field001")
    assert "the scanner is as it was" in str(info.value)
    assert emu.scanner.snapshot() == before
    assert device_with_fields.read_bytes() == persisted


def test_timeout_on_a_pty_with_a_late_answer(faulty_upload):
    """A serial line cannot be cut off: the late answer to sWN field002 arrives while the
    restore logs in again, and must be skipped, not taken for the login's answer."""
    message = faulty_upload(timeout_s=0.5, pty=True, faults=Faults(delay_answer=(35, 0.8)))
    assert "within 0.5 s to sWN field002" in message
    assert "wrote the previous field000, field001, field002 back and sent Run" in message
