"""The monitor against fieldc.sick's emulator (TCP and pty), subscribed to its LFErec
events, with an injected infringement (EmulatedScanner.set_result), before and while it
runs; field-set switches, a dropped connection and Ctrl-C; the LFErec decoder against a
record captured from a real TiM781S."""

from __future__ import annotations

import io
import json
import os
import selectors
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from runtimehelpers import write_folder

from fieldc.catalog import MODELS
from fieldc.cli import main
from fieldc.runtime import load
from fieldc.runtime.monitor import ScannerLink, decode_lferec, run_monitor
from fieldc.sick.device import EmulatedScanner
from fieldc.sick.emulator import Emulator
from fieldc.sick.fieldvar import encode_field
from fieldc.sick.telegrams import plan_upload
from fieldc.sick.transport import PortSettings, Transport
from fieldc.sick.values import reader, writer

REPO = Path(__file__).resolve().parents[2]
EVENT_INTERVAL_S = 0.02  # the emulators' periodic records: each pose waits for the next one
ONLY_ON_CHANGE = 3600.0  # no periodic records: a record comes only when a result may change

# The 131-byte body of `sSN LFErec` from 20210111_sick_tim781s_lferec_elephant.pcapng,
# as quoted in SICKAG/sick_scan_xd (sick_scan_messages.cpp, parseLFErecMsg; data only):
# 3 fields, numbers 1..3, results 0 (invalid), 1 (free), 1 (free), with time stamps.
TIM781S_LFEREC = bytes.fromhex(
    (
        "00:03:00:01:01:00:00:00:00:3f:80:00:00:00:00:00:00:00:00:0d:05:ff:f9:22:30:00:00:00:"
        "00:00:00:00:00:01:07:b2:01:01:08:33:2e:00:09:ac:90:00:01:02:00:00:00:00:3f:80:00:00:"
        "00:00:00:00:00:00:0d:05:ff:f9:22:30:01:00:00:00:00:00:00:00:01:07:b2:01:01:08:34:02:"
        "00:06:9f:50:00:01:03:00:00:00:00:3f:80:00:00:00:00:00:00:00:00:0d:05:ff:f9:22:30:01:"
        "00:00:00:00:00:00:00:01:07:b2:01:01:08:33:35:00:09:ac:90"
    ).replace(":", "")
)


def test_decode_recorded_tim781s_record():
    assert len(TIM781S_LFEREC) == 131
    assert decode_lferec(TIM781S_LFEREC) == {1: 0, 2: 1, 3: 1}


def test_decode_refuses_garbage():
    from fieldc.errors import DeviceError

    with pytest.raises(DeviceError, match="LFErec record cannot be read"):
        decode_lferec(TIM781S_LFEREC[:-3])


def encode_lferec(results: dict[int, int], dialect: str) -> bytes:
    """An LFErec body in the layout the decoder reads (no time stamps)."""
    w = writer(dialect)
    w.int("u16", len(results))
    for number, result in sorted(results.items()):
        w.int("u16", 1)
        w.int("u8", number)
        w.int("u32", 0)
        w.f32(1.0)
        w.f32(0.0)
        w.int("u32", 5000)
        w.int("i32", -450000)
        w.int("u8", result)
        for _ in range(4):
            w.int("u16", 0)
    return w.getvalue()


def test_decode_both_dialects_roundtrip():
    results = {1: 1, 2: 2, 3: 0, 10: 1}
    for dialect in ("b", "a"):
        assert decode_lferec(encode_lferec(results, dialect), dialect) == results


def emulator(scanner: EmulatedScanner, dialect: str = "b", **kw) -> Emulator:
    return Emulator(scanner, dialect=dialect, event_interval_s=EVENT_INTERVAL_S, **kw)


def spy_requests(scanner: EmulatedScanner) -> list[tuple[str, str, bytes]]:
    """Every request the scanner handles from now on, as (command, name, body)."""
    seen: list[tuple[str, str, bytes]] = []
    original = scanner.handle

    def spy(request, session, dialect):
        seen.append((request.command, request.name, request.body))
        return original(request, session, dialect)

    scanner.handle = spy
    return seen


def configure(scanner: EmulatedScanner, folder) -> None:
    """Put the build's fields into the emulator as an upload would (fieldc.sick's plan)."""
    plan = plan_upload(json.loads((folder / "fields.json").read_text()))
    for name, var in plan.writes:
        scanner.variables[name] = encode_field(var)


def monitor(folder, port: int, lines: list[str], *extra: str):
    return CliRunner().invoke(
        main,
        ["monitor", str(folder), "--port", f"socket://127.0.0.1:{port}", "--timeout", "5", *extra],
        input="\n".join(lines) + "\n",
        catch_exceptions=False,
    )


def records(result) -> list[dict]:
    return [json.loads(line) for line in result.stdout.splitlines()]


def poses_by_field(rt, n: int) -> dict[int, list[float]]:
    """One pose inside the box for each of the first fields the lookup uses."""
    found: dict[int, list[float]] = {}
    for boom in range(-9, 80, 3):
        for arm in range(-129, -20, 7):
            pose = [float(boom), float(arm), 0.0]
            found.setdefault(rt.select(pose).field, pose)
            if len(found) >= n:
                return found
    return found


@pytest.mark.parametrize("dialect", ["b", "a"])
def test_monitor_host_mode_reports_the_injected_infringement(tmp_path, dialect):
    folder = write_folder(tmp_path / "lms", model="LMS151", n_fields=6)
    rt = load(folder)
    poses = poses_by_field(rt, 6)
    assert len(poses) == 6
    infringed_field = 4
    scanner = EmulatedScanner(MODELS["LMS151"])
    configure(scanner, folder)
    scanner.set_result("field004", 2)  # the injected infringement
    requests = spy_requests(scanner)
    with emulator(scanner, dialect) as emu:
        _, port = emu.start_tcp()
        lines = ["# field per pose", *(" ".join(map(str, p)) for p in poses.values())]
        lines += ["0, -60, 99", "", "1 2 x"]
        result = monitor(folder, port, lines, "--dialect", dialect)
    out = records(result)
    on, off = (b"\x01", b"\x00") if dialect == "b" else (b"1", b"0")
    # subscribed at the start, unsubscribed at the end of the input; no sRN LFErec polls
    assert requests == [("sEN", "LFErec", on), ("sEN", "LFErec", off)]
    assert result.exit_code == 1 and "1 input line held no pose" in result.stderr
    by_field = {r["field"]: r for r in out if r["state"] in ("free", "infringed")}
    assert set(by_field) == set(poses)
    for field, r in by_field.items():
        assert r["lferec_field"] == field + 1
        assert r["state"] == ("infringed" if field == infringed_field else "free")
        assert r["free"] is (field != infringed_field)
    assert out[-2]["state"] == "stop" and out[-2]["free"] is False and out[-2]["field"] is None
    assert out[-1]["state"] == "error" and out[-1]["line"] == 10
    assert "angle 3 (tool)" in out[-1]["error"]


def test_monitor_unconfigured_field_is_invalid_not_free(tmp_path):
    """A TiM781 reports its active set's 3 fields also when they are not configured, with
    result 0: invalid."""
    folder = write_folder(
        tmp_path / "tim", model="TiM781", selection="telegram", n_fields=3, beams=811
    )
    rt = load(folder)
    pose = next(iter(poses_by_field(rt, 1).values()))
    scanner = EmulatedScanner(MODELS["TiM781"])  # nothing uploaded
    scanner.selection_method = 1  # set once in SOPAS ET
    with emulator(scanner) as emu:
        _, port = emu.start_tcp()
        result = monitor(folder, port, [" ".join(map(str, pose))])
    assert result.exit_code == 0, result.stderr
    (r,) = records(result)
    assert r["state"] == "invalid" and r["free"] is False and r["lferec_result"] == 0


def test_monitor_on_an_lms_with_no_field_configured_names_the_cause(tmp_path):
    """Nothing configured, a real LMS511 sends `sSN LFErec 0000`; the monitor exits 4 and
    says why, instead of reporting every pose as missing."""
    folder = write_folder(tmp_path / "lms", model="LMS151", n_fields=3)
    rt = load(folder)
    pose = next(iter(poses_by_field(rt, 1).values()))
    scanner = EmulatedScanner(MODELS["LMS151"])  # nothing uploaded
    with emulator(scanner) as emu:
        _, port = emu.start_tcp()
        result = monitor(folder, port, [" ".join(map(str, pose))])
    assert result.exit_code == 4 and result.stdout == ""
    assert "LFErec record holds no field: no fields or evaluation cases are configured" in (
        result.stderr
    )
    assert "upload the build" in result.stderr


def test_monitor_telegram_mode_switches_field_sets(tmp_path):
    folder = write_folder(
        tmp_path / "tim", model="TiM781", selection="telegram", n_fields=9, beams=811
    )
    rt = load(folder)
    poses = poses_by_field(rt, 9)
    infringed_field = 7  # variable field007: set 3, LFErec field 2
    scanner = EmulatedScanner(MODELS["TiM781"])  # reports the active set
    configure(scanner, folder)
    scanner.set_result("field007", 2)
    lines = [" ".join(map(str, p)) for p in poses.values()]
    with emulator(scanner) as emu:
        _, port = emu.start_tcp()
        refused = monitor(folder, port, lines)
        scanner.selection_method = 1  # the one-time SOPAS ET setting: sets by telegram
        switches = []
        original = scanner.handle

        def spy(request, session, dialect):
            if request.command == "sWN" and request.name == "ActiveFieldSet":
                switches.append(reader(request.dialect, request.body).int("u16"))
            return original(request, session, dialect)

        scanner.handle = spy
        result = monitor(folder, port, lines)
    assert refused.exit_code == 4
    assert "set FieldSetSelectionMethod to telegram once in SOPAS ET" in refused.stderr
    assert result.exit_code == 0, result.output
    out = records(result)
    assert [r["field"] for r in out] == list(poses)
    for r in out:
        k = r["field"]
        assert r["activation"]["value"] == k // 3 + 1 and r["lferec_field"] == k % 3 + 1
        assert r["state"] == ("infringed" if k == infringed_field else "free")
    # switched only when the set changed
    sets = [k // 3 + 1 for k in poses]
    assert switches == [s for i, s in enumerate(sets) if i == 0 or sets[i - 1] != s]


def test_monitor_without_a_scanner_exits_4(small_folder):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens here once closed
    result = monitor(small_folder, port, ["0 -60 0"])
    assert result.exit_code == 4
    assert "fieldc: error:" in result.stderr


def test_monitor_over_a_serial_port(tmp_path):
    """The same, through a pseudo-terminal that pyserial opens like a serial port."""
    folder = write_folder(tmp_path / "lms", model="LMS111", n_fields=4, selection="inputs")
    rt = load(folder)
    poses = poses_by_field(rt, 4)
    scanner = EmulatedScanner(MODELS["LMS111"])
    configure(scanner, folder)
    scanner.set_result("field002", 2)
    with emulator(scanner) as emu:
        path = emu.start_pty()
        result = CliRunner().invoke(
            main,
            ["monitor", str(folder), "--port", path, "--timeout", "5"],
            input="".join(" ".join(map(str, p)) + "\n" for p in poses.values()),
            catch_exceptions=False,
        )
    assert result.exit_code == 0, result.output
    out = records(result)
    assert [(r["field"], r["state"]) for r in out] == [
        (k, "infringed" if k == 2 else "free") for k in poses
    ]
    assert all(r["activation"]["inputs"] == [r["field"] & 1, r["field"] >> 1] for r in out)


def await_result(transport: Transport, lferec_field: int, result: int) -> None:
    """Read the scanner's records until one shows `result` for `lferec_field`: every record
    after it was built after the change (one connection's records go out in order)."""
    for _ in range(50):
        body = transport.next_event("LFErec").body
        if decode_lferec(body, transport.settings.dialect).get(lferec_field) == result:
            return
    raise AssertionError(f"the records never showed {result} for field {lferec_field}")


@pytest.mark.parametrize("over, dialect", [("tcp", "b"), ("pty", "a")])
def test_an_infringement_while_monitoring_shows_for_its_pose_until_cleared(tmp_path, over, dialect):
    folder = write_folder(tmp_path / "lms", model="LMS151", n_fields=6)
    rt = load(folder)
    poses = poses_by_field(rt, 6)
    watched, other = 3, 5  # fields: variable field003 is LFErec field 4
    assert {watched, other} <= set(poses)
    scanner = EmulatedScanner(MODELS["LMS151"])
    configure(scanner, folder)
    pose, other_pose = (" ".join(map(str, poses[k])) for k in (watched, other))
    lines = [pose, pose, other_pose, pose, pose]
    changes = {1: 2, 4: 1}  # after line 1 an infringement, after line 4 it is cleared
    out: list[dict] = []
    with emulator(scanner, dialect) as emu:
        url = emu.start_pty() if over == "pty" else "socket://{}:{}".format(*emu.start_tcp())
        with Transport(PortSettings(url, timeout_s=5.0, dialect=dialect)) as transport:

            def emit(record: dict) -> None:
                out.append(record)
                if record["line"] in changes:
                    scanner.set_result(f"field{watched:03d}", changes[record["line"]])
                    await_result(transport, watched + 1, changes[record["line"]])

            bad = run_monitor(rt, lines, ScannerLink(transport), emit)
    assert bad == 0
    assert [(r["field"], r["state"]) for r in out] == [
        (watched, "free"),
        (watched, "infringed"),
        (other, "free"),
        (watched, "infringed"),
        (watched, "free"),
    ]
    assert [r["free"] for r in out] == [True, False, True, False, True]


def test_monitor_never_reports_a_record_of_the_previous_field_set(tmp_path):
    """Alternating field sets without periodic records: each pose gets the record sent
    after its switch; one of the previous set would show the other set's result."""
    folder = write_folder(
        tmp_path / "tim", model="TiM781", selection="telegram", n_fields=9, beams=811
    )
    rt = load(folder)
    poses = poses_by_field(rt, 9)
    assert {1, 4} <= set(poses)  # set 1 and set 2, both LFErec field 2
    scanner = EmulatedScanner(MODELS["TiM781"])  # reports the active set
    configure(scanner, folder)
    scanner.selection_method = 1
    scanner.set_result("field001", 2)  # set 1's second field is infringed, set 2's is free
    lines = [" ".join(map(str, poses[k])) for k in (1, 4, 1, 4, 4)]
    with Emulator(scanner, event_interval_s=ONLY_ON_CHANGE) as emu:
        _, port = emu.start_tcp()
        result = monitor(folder, port, lines[:4])
        stuck = monitor(folder, port, lines[3:], "--timeout", "0.5")
    assert result.exit_code == 0, result.output
    out = records(result)
    assert [(r["field"], r["lferec_field"]) for r in out] == [(1, 2), (4, 2), (1, 2), (4, 2)]
    assert [r["state"] for r in out] == ["infringed", "free", "infringed", "free"]
    # the same set twice: no switch, no change, so no newer record; the cached one is older
    # than the pose and is not reported
    assert stuck.exit_code == 4
    assert [r["state"] for r in records(stuck)] == ["free"]
    assert "fieldc: error: no LFErec event from socket://" in stuck.stderr
    assert "within 0.5 s" in stuck.stderr


class DropOnFirstRead(io.RawIOBase):
    """stdin that stops the emulator when the monitor first reads it, then gives `text`:
    the monitor reads its input only once subscribed, so the scanner goes away
    mid-monitoring."""

    def __init__(self, emu: Emulator, text: str):
        self.emu, self.data = emu, text.encode()

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        if self.data and len(buffer):  # click probes with read(0)
            self.emu.stop()
        n = min(len(buffer), len(self.data))
        buffer[:n], self.data = self.data[:n], self.data[n:]
        return n


def test_a_dropped_connection_while_monitoring_exits_4(small_folder):
    scanner = EmulatedScanner(MODELS["LMS111"])
    configure(scanner, small_folder)
    with emulator(scanner) as emu:
        _, port = emu.start_tcp()
        result = CliRunner().invoke(
            main,
            ["monitor", str(small_folder), "--port", f"socket://127.0.0.1:{port}"],
            input=DropOnFirstRead(emu, "0 -60 0\n10 -60 0\n"),
            catch_exceptions=False,
        )
    assert result.exit_code == 4
    assert result.stdout == ""
    assert f"fieldc: error: connection to socket://127.0.0.1:{port} lost" in result.stderr
    assert "Traceback" not in result.output


def read_line(fd: int, timeout_s: float) -> bytes:
    """One line from a pipe, waiting at most timeout_s in all."""
    data = b""
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while not data.endswith(b"\n"):
            assert sel.select(timeout_s), f"no line within {timeout_s} s: {data!r}"
            chunk = os.read(fd, 4096)
            assert chunk, f"end of output: {data!r}"
            data += chunk
    return data


def test_ctrl_c_unsubscribes_and_exits_130(small_folder):
    """The real command in a process of its own, interrupted after its first answer."""
    scanner = EmulatedScanner(MODELS["LMS111"])
    configure(scanner, small_folder)
    requests = spy_requests(scanner)
    with emulator(scanner) as emu:
        _, port = emu.start_tcp()
        command = [sys.executable, "-m", "fieldc.cli", "monitor", str(small_folder)]
        command += ["--port", f"socket://127.0.0.1:{port}", "--timeout", "5"]
        pipe = subprocess.PIPE
        with subprocess.Popen(command, stdin=pipe, stdout=pipe, stderr=pipe, cwd=REPO) as proc:
            try:
                proc.stdin.write(b"0 -60 0\n")
                proc.stdin.flush()  # and the input stays open: the monitor waits for more
                first = json.loads(read_line(proc.stdout.fileno(), timeout_s=60))
                proc.send_signal(signal.SIGINT)
                _, err = proc.communicate(timeout=60)
            finally:
                if proc.poll() is None:
                    proc.kill()
    assert first["state"] == "free" and first["line"] == 1
    assert proc.returncode == 130
    assert err.decode().splitlines() == ["fieldc: interrupted"]
    assert requests == [("sEN", "LFErec", b"\x01"), ("sEN", "LFErec", b"\x00")]


def test_ctrl_c_while_subscribing_still_unsubscribes(small_folder):
    """Interrupted in the middle of `sEN LFErec 1` (the scanner may have taken it), the
    monitor still sends `sEN LFErec 0` before it ends."""
    from fieldc.sick.transport import PortSettings

    class Interrupted:
        settings = PortSettings(url="/dev/ttyFAKE", timeout_s=1.0)
        is_open = True

        def __init__(self):
            self.sent: list[bool] = []

        def subscribe(self, name, on=True, timeout_s=None):
            self.sent.append(on)
            if on:
                raise KeyboardInterrupt

    transport = Interrupted()
    with pytest.raises(KeyboardInterrupt):
        run_monitor(load(small_folder), iter(["0 -60 0\n"]), ScannerLink(transport), print)
    assert transport.sent == [True, False]
