"""`fieldc monitor` end to end against a small TCP server that replays LFErec frames
recorded from real LMS511 and TiM781S scanners (vectors/lferec-real.txt): each pose's state
is what the device meant, as SICK's driver decodes the frame. Also through the CLI: an
unknown result, a record with no field, and an unreadable record (its hex in the exit-4
message)."""

from __future__ import annotations

import json
import socket
import threading
from pathlib import Path

import pytest
from click.testing import CliRunner
from runtimehelpers import write_folder

from fieldc.cli import main
from fieldc.runtime import load
from fieldc.sick.cola import FrameSplitter, Telegram, parse_payload

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared" / "vectors" / "lferec-real.txt"
VECTOR_FILE = (
    SHARED if SHARED.is_file() else REPO / "tests" / "sick" / "vectors" / "lferec-real.txt"
)
STATE_OF = {0: "invalid", 1: "free", 2: "infringed"}  # the driver's meaning of the results
REPEAT_S = 0.02  # the replayed record is sent again this often while subscribed


def recorded() -> list[tuple[str, str, bytes, dict[int, int]]]:
    rows = []
    for line in VECTOR_FILE.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        frame_part, _, decoded = line.partition("# fields index:result")
        device, recording, hexdata = frame_part.split()
        want = dict(tuple(int(x) for x in item.split(":")) for item in decoded.split())
        rows.append((device, recording, bytes.fromhex(hexdata), want))
    return rows


VECTORS = recorded()


class Replay:
    """A TCP 'scanner' that answers `sEN LFErec 1|0` and, while subscribed, sends `frame`
    (a whole recorded CoLa-B frame, bytes as recorded) at once and every REPEAT_S."""

    def __init__(self, frame: bytes):
        self.frame = frame
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        self.server.settimeout(0.1)
        while not self.stop.is_set():
            try:
                conn, _ = self.server.accept()
            except TimeoutError:
                continue
            with conn:
                self._talk(conn)

    def _talk(self, conn: socket.socket) -> None:
        conn.settimeout(REPEAT_S)
        splitter, subscribed = FrameSplitter("b"), False
        while not self.stop.is_set():
            try:
                data = conn.recv(4096)
                if not data:
                    return
                splitter.feed(data)
            except TimeoutError:
                pass
            while (payload := splitter.take()) is not None:
                t = parse_payload(payload, "b")
                if (t.command, t.name) != ("sEN", "LFErec"):
                    conn.sendall(Telegram("sFA", "", error_code=0x0C).frame())  # not expected
                    continue
                subscribed = t.body == b"\x01"
                conn.sendall(Telegram("sEA", "LFErec", t.body).frame())
                if subscribed:
                    conn.sendall(self.frame)
            if subscribed:
                conn.sendall(self.frame)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)
        self.server.close()


@pytest.fixture
def replay():
    servers: list[Replay] = []

    def start(frame: bytes) -> int:
        servers.append(Replay(frame))
        return servers[-1].port

    yield start
    for s in servers:
        s.close()


def folder_for(tmp_path: Path, device: str) -> Path:
    """LMS511 frames: a host-mode LMS build of 4 fields (field k is LFErec field k + 1);
    TiM781 frames: an inputs-mode TiM781 build of 3 fields (set 1, LFErec fields 1..3)."""
    if device == "LMS511":
        return write_folder(tmp_path / "lms", model="LMS151", n_fields=4)
    return write_folder(tmp_path / "tim", model="TiM781", selection="inputs", n_fields=3, beams=811)


def pose_lines(folder: Path) -> dict[int, str]:
    """One pose line per field of the build."""
    rt = load(folder)
    found: dict[int, str] = {}
    for boom in range(-9, 80, 3):
        for arm in range(-129, -20, 7):
            sel = rt.select([float(boom), float(arm), 0.0])
            found.setdefault(sel.field, f"{boom} {arm} 0")
    assert len(found) == len(json.loads((folder / "fields.json").read_text())["fields"])
    return found


def run_monitor(folder: Path, port: int, lines: list[str]):
    return CliRunner().invoke(
        main,
        ["monitor", str(folder), "--port", f"socket://127.0.0.1:{port}", "--timeout", "5"],
        input="\n".join(lines) + "\n",
        catch_exceptions=False,
    )


@pytest.mark.parametrize(
    "device, frame, want",
    [(device, frame, want) for device, _, frame, want in VECTORS],
    ids=[recording for _, recording, _, _ in VECTORS],
)
def test_monitor_reports_what_the_recorded_device_meant(tmp_path, replay, device, frame, want):
    folder = folder_for(tmp_path, device)
    poses = pose_lines(folder)
    result = run_monitor(folder, replay(frame), list(poses.values()))
    assert result.exit_code == 0, result.stderr
    out = [json.loads(line) for line in result.stdout.splitlines()]
    assert [r["field"] for r in out] == list(poses)
    for r in out:
        assert r["state"] == STATE_OF[want[r["lferec_field"]]]
        assert r["free"] is (r["state"] == "free")
        assert r["lferec_result"] == want[r["lferec_field"]]


def with_body(body: bytes) -> bytes:
    return Telegram("sSN", "LFErec", body).frame()


def lms_body() -> bytes:
    """The body of the first recorded LMS511 frame (fields 1:1 2:2 3:2 4:1)."""
    frame = next(v[2] for v in VECTORS if v[0] == "LMS511")
    return frame[8 + len(b"sSN LFErec ") : -1]


def test_an_unknown_result_is_reported_as_unknown_never_free(tmp_path, replay):
    body = bytearray(lms_body())
    first_result = 2 + 23  # field 1's result byte, free in the recording
    assert body[first_result] == 1
    body[first_result] = 3
    folder = folder_for(tmp_path, "LMS511")
    poses = pose_lines(folder)
    result = run_monitor(folder, replay(with_body(bytes(body))), [poses[0], poses[1]])
    assert result.exit_code == 0, result.stderr
    first, second = (json.loads(line) for line in result.stdout.splitlines())
    assert (first["lferec_field"], first["state"], first["free"]) == (1, "unknown", False)
    assert first["lferec_result"] == 3
    assert (second["lferec_field"], second["state"]) == (2, "infringed")


def test_a_record_with_no_field_exits_4_naming_the_cause(tmp_path, replay):
    folder = folder_for(tmp_path, "LMS511")
    result = run_monitor(folder, replay(with_body(b"\x00\x00")), [pose_lines(folder)[0]])
    assert result.exit_code == 4 and result.stdout == ""
    assert "no fields or evaluation cases are configured" in result.stderr


def test_an_unreadable_record_exits_4_with_its_hex(tmp_path, replay):
    frame = with_body(lms_body()[:-3])
    folder = folder_for(tmp_path, "LMS511")
    result = run_monitor(folder, replay(frame), [pose_lines(folder)[0]])
    assert result.exit_code == 4 and result.stdout == ""
    assert "LFErec record cannot be read: truncated" in result.stderr
    assert frame.hex() in result.stderr
