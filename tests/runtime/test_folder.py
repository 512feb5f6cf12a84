"""Loading refuses folders it cannot trust: a missing certificate, a changed file, a
malformed or inconsistent lookup, an unproved build; each error names the file."""

from __future__ import annotations

import json

import pytest
from runtimehelpers import rewrite, write_folder

from fieldc.errors import CoverageError, InputError
from fieldc.runtime import load


def test_a_good_folder_loads(small_folder):
    rt = load(small_folder)
    assert rt.joint_names == ("boom", "arm", "tool")
    assert rt.build.n_fields == 10 and rt.build.distances_mm.shape == (10, 541)
    assert rt.build.field_of_cell.shape == (45 * 28 * 14,)
    assert rt.strides == (28 * 14, 14, 1)


def test_missing_folder(tmp_path):
    with pytest.raises(InputError, match="nope: not a build folder"):
        load(tmp_path / "nope")


def test_missing_certificate(small_folder):
    (small_folder / "certificate.json").unlink()
    with pytest.raises(InputError, match=r"certificate\.json: missing"):
        load(small_folder)


@pytest.mark.parametrize("name", ["lookup.json", "fields.json"])
def test_changed_file_is_refused_naming_it(small_folder, name):
    path = small_folder / name
    path.write_bytes(path.read_bytes() + b"\n")  # even whitespace
    with pytest.raises(InputError) as err:
        load(small_folder)
    assert str(err.value).startswith(f"{path}: its sha256 does not match")
    assert "run `fieldc build` again" in str(err.value)


def test_missing_lookup(small_folder):
    (small_folder / "lookup.json").unlink()
    with pytest.raises(InputError, match=r"lookup\.json: missing"):
        load(small_folder)


def test_invalid_json_certificate_has_line_and_column(small_folder):
    (small_folder / "certificate.json").write_text('{\n  "format": oops\n}')
    with pytest.raises(InputError, match=r"certificate\.json:2:13: not valid JSON"):
        load(small_folder)


def test_certificate_without_hashes(small_folder):
    cert = json.loads((small_folder / "certificate.json").read_text())
    del cert["hashes"]["lookup.json"]
    (small_folder / "certificate.json").write_text(json.dumps(cert))
    with pytest.raises(InputError, match=r"hashes\.lookup\.json: expected 'sha256:"):
        load(small_folder)


def test_unproved_build_is_refused_unless_allowed(tmp_path):
    folder = write_folder(tmp_path / "paper", proved=False)
    with pytest.raises(CoverageError, match="not proved"):
        load(folder)
    assert load(folder, require_proved=False).build.proved is False


BAD_LOOKUPS = [
    (lambda d: d.update(format="fieldc.lookup/2"), "format: expected 'fieldc.lookup/1'"),
    (lambda d: d["joints"][1].update(cells=27), r"joints\[1\]\.cells: 27 cells do not fit"),
    (lambda d: d["joints"][1].update(cells=30), r"joints\[1\]\.cells: 30 cells do not fit"),
    (lambda d: d["joints"][0].update(step_deg=0), r"joints\[0\]\.step_deg: expected a positive"),
    (lambda d: d["joints"][2].pop("min_deg"), r"joints\[2\]\.min_deg: missing"),
    (lambda d: d["joints"][2].update(max_deg="30"), r"joints\[2\]\.max_deg: expected a number"),
    (lambda d: d["field_of_cell"].pop(), r"field_of_cell: expected 17640 entries"),
    (lambda d: d["field_of_cell"].__setitem__(5, 10), r"field_of_cell\[5\]: expected a field"),
    (lambda d: d["field_of_cell"].__setitem__(5, 1.0), "field_of_cell: expected a list of int"),
    (lambda d: d.update(selection="radio"), "selection: expected one of host, inputs"),
    (lambda d: d.update(outside={"policy": "fallback", "field": None}), r"outside\.field"),
    (lambda d: d.update(outside={"policy": "fallback", "field": 10}), r"outside\.field"),
    (lambda d: d.update(outside={"policy": "stop", "field": 3}), r"outside\.field"),
]


@pytest.mark.parametrize("edit, message", BAD_LOOKUPS)
def test_malformed_lookup(small_folder, edit, message):
    rewrite(small_folder, "lookup.json", edit)
    with pytest.raises(InputError, match=message) as err:
        load(small_folder)
    assert str(small_folder / "lookup.json") in str(err.value)


BAD_FIELDS = [
    (lambda d: d["scanner"].update(model="LMS999"), "scanner.model: expected one of"),
    (lambda d: d["fields"][3].update(index=4), r"fields\[3\]\.index: expected 3"),
    (lambda d: d["fields"][2]["distances_mm"].pop(), r"fields\[2\]\.distances_mm: expected 541"),
    (lambda d: d["fields"][2]["distances_mm"].__setitem__(0, -1), "whole millimetres"),
    (lambda d: d.update(fields=[]), "fields: expected a non-empty list"),
]


@pytest.mark.parametrize("edit, message", BAD_FIELDS)
def test_malformed_fields(small_folder, edit, message):
    rewrite(small_folder, "fields.json", edit)
    with pytest.raises(InputError, match=message):
        load(small_folder)


def test_problems_are_reported_together(small_folder):
    def edit(d):
        d["joints"][0].pop("name")
        d["joints"][2].update(step_deg=-1)
        d["selection"] = "radio"

    rewrite(small_folder, "lookup.json", edit)
    with pytest.raises(InputError) as err:
        load(small_folder)
    assert len(err.value.problems) == 3


def test_certificate_outside_policy_must_match(small_folder):
    cert = json.loads((small_folder / "certificate.json").read_text())
    cert["inputs"]["outside"] = "fallback"
    (small_folder / "certificate.json").write_text(json.dumps(cert))
    with pytest.raises(InputError, match="inputs.outside: records outside policy 'fallback'"):
        load(small_folder)
