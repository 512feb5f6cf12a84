"""The monitor against fieldc.sick's emulator (TCP and pty), with an injected
infringement (EmulatedScanner.set_result); the LFErec decoder against a record captured
from a real TiM781S."""

from __future__ import annotations

import json
import socket

import pytest
from click.testing import CliRunner
from runtimehelpers import write_folder

from fieldc.catalog import MODELS
from fieldc.cli import main
from fieldc.runtime import load
from fieldc.runtime.monitor import decode_lferec
from fieldc.sick.device import EmulatedScanner
from fieldc.sick.emulator import Emulator
from fieldc.sick.fieldvar import encode_field
from fieldc.sick.telegrams import plan_upload
from fieldc.sick.values import reader, writer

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


class TimScanner(EmulatedScanner):
    """fieldc.sick's emulated TiM781 (it takes FieldSetSelectionMethod and ActiveFieldSet
    and reports every variable k as LFErec field k + 1), reporting only the active set's
    three fields as 1..3 as a real TiM does (set s = variables 3(s-1) .. 3(s-1)+2)."""

    def _record(self, name: str, dialect: str) -> bytes:
        record = super()._record(name, dialect)
        if name != "LFErec":
            return record
        by_variable = {n - 1: r for n, r in decode_lferec(record, dialect).items()}
        first = 3 * (self.active_field_set - 1)
        return encode_lferec({i + 1: by_variable[first + i] for i in range(3)}, dialect)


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
    with Emulator(scanner, dialect=dialect) as emu:
        _, port = emu.start_tcp()
        lines = ["# field per pose", *(" ".join(map(str, p)) for p in poses.values())]
        lines += ["0, -60, 99", "", "1 2 x"]
        result = monitor(folder, port, lines, "--dialect", dialect)
    out = records(result)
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
    folder = write_folder(tmp_path / "lms", model="LMS151", n_fields=3)
    rt = load(folder)
    pose = next(iter(poses_by_field(rt, 1).values()))
    scanner = EmulatedScanner(MODELS["LMS151"])  # nothing uploaded
    with Emulator(scanner) as emu:
        _, port = emu.start_tcp()
        result = monitor(folder, port, [" ".join(map(str, pose))])
    assert result.exit_code == 0
    (r,) = records(result)
    assert r["state"] == "invalid" and r["free"] is False


def test_monitor_telegram_mode_switches_field_sets(tmp_path):
    folder = write_folder(
        tmp_path / "tim", model="TiM781", selection="telegram", n_fields=9, beams=811
    )
    rt = load(folder)
    poses = poses_by_field(rt, 9)
    infringed_field = 7  # variable field007: set 3, LFErec field 2
    scanner = TimScanner(MODELS["TiM781"])
    configure(scanner, folder)
    scanner.set_result("field007", 2)
    lines = [" ".join(map(str, p)) for p in poses.values()]
    with Emulator(scanner) as emu:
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
    with Emulator(scanner) as emu:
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
