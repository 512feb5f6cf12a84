"""Bad machine files through the real CLI: exit code 1, the exact message on stderr, no
traceback, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from fieldc.cli import main

REPO = Path(__file__).resolve().parent.parent
THOR = (REPO / "machines" / "thor.yaml").read_text(encoding="utf-8")


def build_bad(tmp_path: Path, name: str, content: bytes | None):
    """Run `fieldc build <tmp>/<name> -o <tmp>/out`; return (result, the machine path)."""
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    before = sorted(p.name for p in tmp_path.iterdir())
    result = CliRunner().invoke(main, ["build", str(path), "-o", str(tmp_path / "out")])
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    return result, path


@pytest.mark.parametrize(
    "old, new, message",
    [
        ("step: 2.0", "step: 0",
         "14:13: arm.joints[0].step: expected a number from 0.001 to 720 deg, got 0"),
        ("range: [-20, 70]", "range: [70, -20]",
         "13:14: arm.joints[0].range: min 70 is above max -20"),
        ("  margin: 0.25 ", "  margn: 0.25 ", "49:3: fields.margn: unknown key; did you mean "
         "'margin'?"),
        ("count: 10 ", "count: ten ", "48:10: fields.count: expected an integer >= 1, "
                                      "got 'ten'"),
        ("model: LMS151", "model: LMS 151", "37:10: scanner.model: expected a known scanner "
         "model (LMS111, LMS151, LMS511, TiM781), got 'LMS 151'; did you mean 'LMS151'?"),
        ("name: thor", "name: ../thor", "6:7: name: expected a machine name (letters, digits, "
         "'_' and '-', starting with a letter or '_', at most 64 characters), got '../thor'"),
    ],
)  # fmt: skip
def test_one_problem_exit_1(tmp_path, old, new, message):
    assert THOR.count(old) == 1
    result, path = build_bad(tmp_path, "bad.yaml", THOR.replace(old, new).encode())
    assert result.exit_code == 1
    assert result.stderr == f"fieldc: error: {path}:{message}\n"


def test_every_problem_listed(tmp_path):
    text = THOR.replace("step: 2.0", "step: 0").replace("count: 10 ", "count: 11 ")
    result, path = build_bad(tmp_path, "bad.yaml", text.encode())
    assert result.exit_code == 1
    assert result.stderr == (
        f"fieldc: error: {path}:14:13: arm.joints[0].step: expected a number from 0.001 to "
        "720 deg, got 0\n"
        f"{path}:48:10: fields.count: the LMS151 with selection 'host' offers at most 10 "
        "fields, got 11\n"
    )


def test_syntax_error(tmp_path):
    result, path = build_bad(tmp_path, "bad.yaml", b"name: [thor\n")
    assert result.exit_code == 1
    assert result.stderr == (
        f"fieldc: error: {path}:2:1: expected ',' or ']', but got '<stream end>' "
        "(while parsing a flow sequence at 1:7)\n"
    )


def test_missing_file(tmp_path):
    result, path = build_bad(tmp_path, "none.yaml", None)
    assert result.exit_code == 1
    assert result.stderr == f"fieldc: error: {path}: cannot read: No such file or directory\n"


def test_empty_file(tmp_path):
    result, path = build_bad(tmp_path, "empty.yaml", b"# nothing yet\n")
    assert result.exit_code == 1
    assert result.stderr == (
        f"fieldc: error: {path}: the file is only comments; expected a machine description "
        "(a mapping with at least name, arm and scanner)\n"
    )


def test_not_utf8(tmp_path):
    result, path = build_bad(tmp_path, "bad.yaml", b"name: caf\xe9\n")
    assert result.exit_code == 1
    assert result.stderr == f"fieldc: error: {path}:1:10: not UTF-8 text: byte 0xe9\n"


def test_object_tag_runs_nothing(tmp_path):
    marker = tmp_path / "ran"
    text = THOR.replace("name: thor", f"name: !!python/object/apply:os.system ['touch {marker}']")
    result, path = build_bad(tmp_path, "bad.yaml", text.encode())
    assert result.exit_code == 1
    assert not marker.exists()
    assert result.stderr == (
        f"fieldc: error: {path}:6:7: name: the tag !!python/object/apply:os.system is not "
        "allowed: a machine description is plain data (mappings, lists, text, numbers, "
        "true/false, null)\n"
    )


def test_output_folder_untouched_when_it_exists(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "fields.json").write_text("old")
    path = tmp_path / "bad.yaml"
    path.write_text(THOR.replace("step: 2.0", "step: 0"))
    result = CliRunner().invoke(main, ["build", str(path), "-o", str(out)])
    assert result.exit_code == 1
    assert sorted(p.name for p in out.iterdir()) == ["fields.json"]
    assert (out / "fields.json").read_text() == "old"
