"""Bad input through the real CLI: exit 1 and a clear message, for a safety scanner's
limits, an upload to a safety scanner, and exports that cannot be made."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from fieldc.cli import main

TINY = Path(__file__).parent / "export_tiny.yaml"
TEXT = TINY.read_text()


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text)
    return path


def test_a_field_beyond_the_protective_range_names_pose_and_beam(tmp_path):
    far = TEXT.replace("{length: 1.2, width: 0.25}", "{length: 2.2, width: 0.25}")
    path = write(tmp_path, far)
    result = run("build", path, "-o", tmp_path / "out", "-q")
    assert result.exit_code == 1
    msg = result.stderr
    line = next(i for i, t in enumerate(far.splitlines(), 1) if t.strip().startswith("model:"))
    assert msg.startswith(f"fieldc: error: {path}:{line}:10: scanner.model: field ")
    assert " on beam " in msg and "(device angle " in msg
    assert "beyond the OS32C's protective range of 3 m, at the pose lift " in msg
    assert " deg, reach " in msg
    assert not (tmp_path / "out").exists()  # a failed build leaves no folder


def test_more_fields_than_the_cases_can_switch(tmp_path):
    path = write(tmp_path, TEXT.replace("count: 3", "count: 71"))
    result = run("build", path, "-q")
    assert result.exit_code == 1
    assert (
        "fields.count: the OS32C with selection 'inputs' offers at most 70 fields, got 71"
        in result.stderr
    )


def test_upload_to_a_safety_scanner_is_refused(tiny_build):
    result = run("upload", tiny_build, "--dry-run")
    assert result.exit_code == 1
    assert "the OS32C is a certified safety scanner; no public protocol writes its safety " in (
        result.stderr
    )
    assert f"`fieldc export {tiny_build} --format ...`" in result.stderr


def test_export_of_an_unproved_build(tmp_path):
    out = tmp_path / "paper"
    assert run("build", TINY, "-o", out, "--method", "paper", "-q").exit_code == 0
    result = run("export", out, "--format", "dxf")
    assert result.exit_code == 1
    assert "certificate.json: proved: the build is not proved (method 'paper')" in result.stderr
    assert not (out / "export-dxf").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--format", "csv", "--zone", "warning1"],
         "--zone warning1: only --format os32c has zones"),
        (["--format", "os32c", "--max-vertices", "700"],
         "--max-vertices 700: os32c takes at most 677"),
    ],
)  # fmt: skip
def test_export_options_that_do_not_fit(tiny_build, args, message):
    result = run("export", tiny_build, *args)
    assert result.exit_code == 1
    assert message in result.stderr


def test_export_refuses_to_replace_a_folder_it_did_not_write(tiny_build, tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "keep.txt").write_text("x")
    result = run("export", tiny_build, "--format", "svg", "-o", tmp_path / "mine")
    assert result.exit_code == 1 and "is not a fieldc export folder" in result.stderr
    assert (tmp_path / "mine" / "keep.txt").exists()


def test_export_needs_a_format(tiny_build):
    assert run("export", tiny_build).exit_code == 2


def test_a_microscan3_build_exports_for_safety_designer_but_not_as_os32c(tmp_path):
    text = TEXT.replace("model: OS32C", "model: microScan3-4.0m").replace(
        "resolution: 0.4", "resolution: 0.39"
    )
    out = tmp_path / "ms3"
    assert run("build", write(tmp_path, text), "-o", out, "-q").exit_code == 0
    assert not (out / "fields.cola").exists()  # no CoLa telegrams for a safety scanner
    result = run("export", out, "--format", "os32c")
    assert result.exit_code == 1
    assert "--format os32c writes OMRON OS32C zone files, but the build is for the " in (
        result.stderr
    )
    result = run("export", out, "--format", "svg")
    assert result.exit_code == 0, result.stderr
    assert "polygon conversion added" in result.stderr
