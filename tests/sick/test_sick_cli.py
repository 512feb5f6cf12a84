"""`fieldc upload` and `fieldc emulate` end to end through the real CLI: exit codes, messages
on stderr, the password from FIELDC_PASSWORD or a hidden prompt, the refusal of folders that
do not verify, and the emulator as a foreground process over TCP and a pty."""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import pytest
from click.testing import CliRunner
from sickhelpers import REPO

from fieldc.catalog import MODELS
from fieldc.cli import main
from fieldc.sick.device import EmulatedScanner
from fieldc.sick.fieldvar import decode_field
from fieldc.sick.login import password_hash

HASH = f"{password_hash('client'):08x}"


@pytest.fixture
def skip_verify(monkeypatch):
    """For tests of the device side of the CLI: the verification itself is tested below
    against the real `fieldc verify`."""
    monkeypatch.setattr("fieldc.sick.upload.check_verified", lambda outdir, progress=None: None)


def run(args, env=None, input=None):
    result = CliRunner().invoke(main, args, env=env or {}, input=input, catch_exceptions=False)
    return result.exit_code, result.stdout, result.stderr


def test_dry_run_prints_the_telegrams(tiny_build, skip_verify):
    code, out, err = run(["upload", str(tiny_build), "--dry-run"])
    assert code == 0, err
    lines = out.splitlines()
    assert lines[1] == "sMN SetAccessMode 3 <hash of your password>  # log in (hash not shown)"
    assert lines[-1] == "0202020200000007734d4e2052756e19  # sMN Run"
    assert sum(" # sWN field" in line for line in lines) == 10
    assert HASH not in out
    code, out, _ = run(["upload", str(tiny_build), "--dry-run", "--dialect", "a"])
    assert "<STX>sMN mEEwriteall<ETX>  # sMN mEEwriteall" in out


def test_upload_over_tcp_with_env_password(tiny_build, skip_verify, emulators, tmp_path):
    emu, url = emulators.start(state=tmp_path / "state.json")
    code, out, err = run(
        ["upload", str(tiny_build), "--port", url, "--timeout", "5"],
        env={"FIELDC_PASSWORD": "client"},
    )
    assert code == 0, err
    assert out == ""
    assert f"uploaded tiny to {url}:" in err and "field000  segmented, 5 points, FIELD1" in err
    assert "client" not in err and HASH not in err.lower()
    assert decode_field(emu.scanner.snapshot()["field000"]).name == "FIELD1"


def test_upload_prompts_for_the_password_without_echo(tiny_build, skip_verify, emulators):
    _, url = emulators.start()
    code, out, err = run(["upload", str(tiny_build), "--port", url], input="client\n")
    assert code == 0, err
    assert "Password for level 3:" in err
    assert "client" not in out + err


def test_device_failure_is_exit_4_with_message(tiny_build, skip_verify, emulators):
    _, url = emulators.start(deny_write=frozenset({"field000"}))
    code, _, err = run(
        ["upload", str(tiny_build), "--port", url], env={"FIELDC_PASSWORD": "client"}
    )
    assert code == 4
    assert err.splitlines()[-2:] == [
        "fieldc: error: sWN field000 refused: sFA 0x0A variable write access denied "
        "(not logged in, or level too low)",
        "nothing had been written; sent Run: the scanner is as it was",
    ]
    code, _, err = run(["upload", str(tiny_build), "--port", url], env={"FIELDC_PASSWORD": "wrong"})
    assert code == 4 and "fieldc: error: login at level 3 (authorized client) refused" in err


def test_usage_and_input_errors(tiny_build, skip_verify, tmp_path):
    code, _, err = run(["upload", str(tiny_build)])
    assert code == 2 and "--port URL is required" in err
    (tiny_build / "fields.json").write_text("{\n  oops")
    code, _, err = run(["upload", str(tiny_build), "--dry-run"])
    assert code == 1 and f"fieldc: error: {tiny_build / 'fields.json'}:2:3: " in err
    code, _, err = run(["emulate", "--fault", "explode"])
    assert code == 2 and "bad fault 'explode'" in err


def test_refuses_a_folder_that_does_not_verify(small_build, tmp_path):
    bad = tmp_path / "not_proved"
    shutil.copytree(small_build, bad)
    cert = json.loads((bad / "certificate.json").read_text())
    cert["proved"] = False
    (bad / "certificate.json").write_text(json.dumps(cert, indent=2))
    code, _, err = run(["upload", str(bad), "--port", "socket://127.0.0.1:9"])
    assert code == 3
    assert f"fieldc: error: refusing to upload {bad}: it does not verify:\n  integrity: " in err
    assert "proved" in err
    assert "Password" not in err  # refused before asking for anything
    code, _, err = run(["upload", str(bad), "--dry-run"])
    assert code == 3


def test_refuses_a_tampered_field(small_build, tmp_path):
    bad = tmp_path / "tampered"
    shutil.copytree(small_build, bad)
    doc = json.loads((bad / "fields.json").read_text())
    beam = next(i for i, d in enumerate(doc["fields"][0]["distances_mm"]) if d > 0)
    doc["fields"][0]["distances_mm"][beam] -= 100
    (bad / "fields.json").write_text(json.dumps(doc))
    code, _, err = run(["upload", str(bad), "--dry-run"])
    assert code == 3 and "it does not verify:\n  integrity: " in err and "fields.json" in err


class _Emulator(subprocess.Popen):
    """`fieldc emulate` as a child: stdout read by a thread, stderr kept in a file."""

    def __init__(self, args: list[str]) -> None:
        self.err_file = tempfile.TemporaryFile("w+")
        super().__init__(
            [sys.executable, "-m", "fieldc.cli", "emulate", *args],
            cwd=REPO,
            stdout=subprocess.PIPE,
            stderr=self.err_file,
            text=True,
        )
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        assert self.stdout is not None
        for line in self.stdout:
            self.lines.put(line.strip())
        self.lines.put(None)

    def finish(self) -> str:
        """Wait for the exit (the caller has signalled it); close the pipes; stderr."""
        self.wait(15)
        self.reader.join(10)
        assert self.stdout is not None
        self.stdout.close()
        self.err_file.seek(0)
        err = self.err_file.read()
        self.err_file.close()
        return err


def _start_emulate(args: list[str]) -> tuple[_Emulator, list[str]]:
    """Start `fieldc emulate` and wait for the URLs it prints, one per line on stdout.

    A thread reads the lines: select() on a buffered text pipe misses a second line that
    arrived together with the first (it sits in Python's buffer, not in the pipe)."""
    proc = _Emulator(args)
    want = 2 if "--pty" in args and "--listen" in args else 1
    urls: list[str] = []
    deadline = time.monotonic() + 30
    while len(urls) < want:
        try:
            line = proc.lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            line = None
        if line is None:
            proc.kill()
            err = proc.finish()
            pytest.fail(f"emulate did not print its URLs (got {urls}): {err}")
        urls.append(line)
    return proc, urls


def _stop(proc: _Emulator, sig: int = signal.SIGINT) -> tuple[int, str]:
    proc.send_signal(sig)
    try:
        err = proc.finish()
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.finish()
        pytest.fail("emulate did not stop on Ctrl-C")
    return proc.returncode, err


def test_emulate_foreground_over_tcp_and_pty(tiny_build, skip_verify, tmp_path):
    state = tmp_path / "state.json"
    proc, urls = _start_emulate(
        ["--listen", "127.0.0.1:0", "--pty", "--model", "LMS111", "--state", str(state)]
    )
    try:
        tcp, pty = urls
        assert tcp.startswith("socket://127.0.0.1:") and pty.startswith("/dev/")
        for port in (pty, tcp):
            code, _, err = run(
                ["upload", str(tiny_build), "--port", port, "--timeout", "10"],
                env={"FIELDC_PASSWORD": "client"},
            )
            assert code == 0, err
    finally:
        code, err = _stop(proc)
    assert code == 0, err
    assert "emulator stopped" in err and "client" not in err
    stored = EmulatedScanner(MODELS["LMS111"], state).snapshot()
    assert decode_field(stored["field002"]).name == "FIELD3"


def test_real_build_through_the_cli(small_build, tmp_path):
    """The whole path: the real build, the real `fieldc verify`, the emulator process."""
    state = tmp_path / "state.json"
    model = json.loads((small_build / "fields.json").read_text())["scanner"]["model"]
    folder = tmp_path / "build"
    shutil.copytree(small_build, folder)
    proc, (url,) = _start_emulate(
        ["--listen", "127.0.0.1:0", "--model", model, "--state", str(state)]
    )
    try:
        env = dict(os.environ, FIELDC_PASSWORD="client")
        done = subprocess.run(
            [sys.executable, "-m", "fieldc.cli", "upload", str(folder), "--port", url],
            cwd=REPO,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
    finally:
        _stop(proc, signal.SIGTERM)
    assert done.returncode == 0, done.stderr
    assert len(list((folder / "backups").iterdir())) == 1
    stored = EmulatedScanner(MODELS[model], state).snapshot()
    n = len(json.loads((folder / "fields.json").read_text())["fields"])
    assert all(decode_field(stored[f"field{k:03d}"]).configured for k in range(n))


def test_emulate_stops_on_sigterm(tmp_path):
    proc, (url,) = _start_emulate(["--listen", "127.0.0.1:0"])
    code, err = _stop(proc, signal.SIGTERM)
    assert code == 0 and "emulator stopped" in err


def test_emulate_passes_the_event_interval_on(monkeypatch):
    """--event-interval reaches the emulator; out-of-range values are usage errors."""
    import fieldc.sick.emulator as emulator

    seen = {}

    class Probe(emulator.Emulator):
        def __init__(self, *args, **kwargs):
            seen.update(kwargs)
            super().__init__(*args, **kwargs)

        def wait(self):
            raise KeyboardInterrupt

    monkeypatch.setattr(emulator, "Emulator", Probe)
    result = CliRunner().invoke(
        main, ["emulate", "--listen", "127.0.0.1:0", "--event-interval", "0.05"]
    )
    assert result.exit_code == 0, result.output
    assert seen["event_interval_s"] == 0.05
    bad = CliRunner().invoke(main, ["emulate", "--event-interval", "0"])
    assert bad.exit_code == 2 and "--event-interval" in bad.output


ARABIC_INDIC_2112 = "\u0662\u0661\u0661\u0662"


@pytest.mark.parametrize("value", ["127.0.0.1:" + ARABIC_INDIC_2112, "127.0.0.1:2_112", ":2112"])
def test_emulate_listen_takes_ascii_digits_only(value):
    from click.testing import CliRunner

    from fieldc.cli import main

    result = CliRunner().invoke(main, ["emulate", "--listen", value])
    assert result.exit_code == 2
    assert "expected HOST:PORT" in result.output
