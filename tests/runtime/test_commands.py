"""select and export-c end to end through the real CLI: output, messages, exit codes."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner
from runtimehelpers import write_folder

from fieldc.cli import main
from fieldc.runtime import load


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_select_text_and_json(small_folder):
    rt = load(small_folder)
    want = rt.select([10.0, -60.0, 0.0])
    r = run("select", str(small_folder), "10", "-60", "0")
    assert r.exit_code == 0, r.output
    assert r.stdout == f"field {want.field}: act on LFErec field {want.field + 1}\n"
    r = run("select", str(small_folder), "10", "-60", "0", "--json")
    doc = json.loads(r.stdout)
    assert doc["field"] == want.field and doc["stop"] is False and doc["outside"] is False
    assert doc["cell"] == [10, 17, 11] and doc["joints"] == ["boom", "arm", "tool"]
    k = want.field + 1
    assert doc["activation"] == {"mode": "host", "value": k, "lferec_field": k}


def test_select_outside_stop_is_an_answer_not_an_error(small_folder):
    r = run("select", str(small_folder), "-10.5", "-60", "31")
    assert r.exit_code == 0
    assert r.stdout == (
        "stop: boom -10.5 deg is below -10, tool 31 deg is above 30 "
        "(outside the joint box, policy stop)\n"
    )
    doc = json.loads(run("select", str(small_folder), "--json", "-10.5", "-60", "31").stdout)
    assert doc["field"] is None and doc["stop"] is True and doc["cell"] is None


def test_select_outside_fallback(tmp_path):
    folder = write_folder(tmp_path / "fb", outside="fallback", n_fields=4, selection="inputs")
    r = run("select", str(folder), "0", "-60", "99")
    assert r.exit_code == 0
    assert r.stdout == (
        "field 3 (fallback: tool 99 deg is above 30): "
        "set inputs IN1=1 IN2=1 (combination 3), act on LFErec field 4\n"
    )


@pytest.mark.parametrize(
    "angles, message",
    [
        (["nan", "-60", "0"], "joint angles must be finite numbers of degrees, got boom = nan"),
        (["0", "inf", "0"], "got arm = inf"),
        (["0", "-60", "-inf"], "got tool = -inf"),
        (["0", "-60"], "expected 3 joint angles (boom, arm, tool), got 2"),
        (["0", "-60", "0", "1"], "expected 3 joint angles (boom, arm, tool), got 4"),
        ([], "expected 3 joint angles (boom, arm, tool), got 0"),
        (["0", "ten", "0"], "angle 2 (arm): expected a plain decimal number of degrees, got 'ten'"),
    ],
)
def test_select_bad_angles_exit_1_never_a_field(small_folder, angles, message):
    r = run("select", str(small_folder), *angles)
    assert r.exit_code == 1
    assert r.stdout == ""
    assert message in r.stderr and r.stderr.startswith("fieldc: error: ")


def test_select_refuses_a_changed_folder_exit_1(small_folder):
    (small_folder / "fields.json").write_text("{}")
    r = run("select", str(small_folder), "0", "-60", "0")
    assert r.exit_code == 1
    assert f"{small_folder / 'fields.json'}: its sha256 does not match" in r.stderr


def test_select_refuses_an_unproved_build_exit_3(tmp_path):
    folder = write_folder(tmp_path / "paper", proved=False)
    r = run("select", str(folder), "0", "-60", "0")
    assert r.exit_code == 3 and "not proved" in r.stderr
    assert run("select", str(folder), "0", "-60", "0", "--allow-unproved").exit_code == 0


def test_export_c_writes_header_and_source(small_folder, tmp_path):
    r = run("export-c", str(small_folder), "-o", str(tmp_path / "ctrl"))
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "ctrl").iterdir()) == [
        "fieldc_select.c",
        "fieldc_select.h",
    ]
    assert "wrote" in r.stderr and r.stdout == ""
    assert run("export-c", str(tmp_path / "none")).exit_code == 1
