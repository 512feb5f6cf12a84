"""`fieldc report OUTDIR` end to end through the real CLI (click's runner, in process,
so that a failing write can be simulated)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from fieldc.cli import main
from fieldc.report import render_report


def _run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_writes_report_html(folder):
    path = folder("onejoint")
    result = _run("report", str(path))
    assert result.exit_code == 0, result.output
    written = (path / "report.html").read_bytes()
    assert written == render_report(path)
    assert f"fieldc: wrote {path / 'report.html'}" in result.stderr
    assert result.stdout == ""
    assert sorted(p.name for p in path.iterdir() if p.name.startswith(".")) == []
    mode = (path / "report.html").stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask


def test_output_option_and_quiet(folder, tmp_path):
    path = folder("onejoint")
    (path / "report.html").write_bytes(b"the build's own report")
    target = tmp_path / "elsewhere.html"
    result = _run("report", str(path), "-o", str(target), "-q")
    assert result.exit_code == 0 and result.stderr == ""
    assert target.read_bytes() == render_report(path)
    assert (path / "report.html").read_bytes() == b"the build's own report"  # untouched


def test_rewrites_after_verify(folder):
    """A report written before verify is replaced by one that includes verify's result."""
    path = folder("onejoint")
    verify_json = (path / "verify.json").read_bytes()
    (path / "verify.json").unlink()
    assert _run("report", str(path), "-q").exit_code == 0
    before = (path / "report.html").read_bytes()
    assert b"not yet verified independently" in before
    (path / "verify.json").write_bytes(verify_json)
    assert _run("report", str(path), "-q").exit_code == 0
    after = (path / "report.html").read_bytes()
    assert b"Proved, and verified independently" in after


def test_failed_write_keeps_the_old_report(folder, monkeypatch):
    path = folder("onejoint")
    (path / "report.html").write_bytes(b"old report")

    def broken_fsync(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", broken_fsync)
    result = CliRunner().invoke(main, ["report", str(path)])
    assert result.exit_code == 1
    assert result.stderr == (
        f"fieldc: error: {path / 'report.html'}: cannot be written: No space left on device\n"
    )
    assert (path / "report.html").read_bytes() == b"old report"
    assert sorted(p.name for p in path.iterdir() if p.name.startswith(".")) == []


def test_bad_folder_exit_1(tmp_path):
    result = _run("report", str(tmp_path / "missing"))
    assert result.exit_code == 1
    assert result.stderr == (
        f"fieldc: error: {tmp_path / 'missing'}: no such folder "
        "(expected the output of fieldc build)\n"
    )


def test_map_option(folder):
    path = folder("tiny3")
    result = _run("report", str(path), "--map", "arm,tool", "-q")
    assert result.exit_code == 0
    assert b"over arm (x) and tool (y)" in (path / "report.html").read_bytes()
    result = _run("report", str(path), "--map", "arm,stick")
    assert result.exit_code == 1
    assert result.stderr == (
        "fieldc: error: --map: no joint named 'stick'; the joints are boom, arm, tool\n"
    )
    result = _run("report", str(path), "--map", "arm")
    assert result.exit_code == 2
    assert "expected two joint names, JOINT,JOINT; got 'arm'" in result.stderr


def test_installed_command_reports_without_traceback(tmp_path):
    """The real entry point in a subprocess: exit code and message as a user sees them."""
    exe = Path(sys.executable).parent / "fieldc"
    done = subprocess.run(
        [str(exe), "report", str(tmp_path / "nope")],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 1
    assert done.stderr == (
        f"fieldc: error: {tmp_path / 'nope'}: no such folder "
        "(expected the output of fieldc build)\n"
    )


def test_same_bytes_in_another_process(folder):
    """Same folder, same bytes, whatever the process's hash seed (set and dict order)."""
    path = folder("tiny3_paper")
    exe = Path(sys.executable).parent / "fieldc"
    env = dict(os.environ, PYTHONHASHSEED="12345")
    done = subprocess.run([str(exe), "report", str(path), "-q"], env=env, timeout=300, check=False)
    assert done.returncode == 0
    assert (path / "report.html").read_bytes() == render_report(path)
