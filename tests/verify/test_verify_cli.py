"""fieldc verify end to end through the real CLI: good builds pass, seeded defects are
caught with a message that names them, unreadable folders are bad input."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from verifyhelpers import GENERATED, load, rewrite, run_verify

from fieldc.verify.folder import read_folder
from fieldc.verify.integrity import check_integrity
from fieldc.verify.setup import make_setup


@pytest.mark.parametrize("name", sorted(GENERATED))
def test_good_builds_verify(builds, name):
    code, out, err = run_verify(builds[name], "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["ok"] is True
    assert doc["checks"] == {
        "integrity": "ok",
        "proof": "ok",
        "falsification": "ok",
        "tightness": "ok",
    }
    assert all(s is None or s >= 0 for s in doc["min_slack_mm"])
    assert doc["tightness"] >= 1.0
    # the report is written beside the build, the same document
    assert json.loads((builds[name] / "verify.json").read_text()) == doc
    assert "verified" in err


def test_lowered_distance_is_a_counterexample(small):
    """The largest field's largest distance, lowered by tolerance + 5 mm below what the
    build computed: below the exact envelope there by at least 5 mm. The certificate's
    hash is updated too, so integrity cannot see it; proof and falsification must."""
    fields = load(small, "fields.json")
    cert = load(small, "certificate.json")
    tol_mm = 1000.0 * cert["inputs"]["tolerance_m"]
    dist = np.array([f["distances_mm"] for f in fields["fields"]])
    k, i = np.unravel_index(np.argmax(dist), dist.shape)
    fields["fields"][k]["distances_mm"][i] -= int(np.ceil(tol_mm + 5))
    rewrite(small, "fields.json", fields, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity      ok" in err
    assert f"(field {k}): beam {i}: the arm reaches" in err
    assert "verification failed" in err


def test_lookup_cell_pointed_at_another_field(small):
    """One cell given the field that covers its centre worst (hash updated): the proof
    names that cell's pose and the wrong field."""
    lookup = load(small, "lookup.json")
    s = make_setup(check_integrity(read_folder(small))[1])
    from fieldc.verify.exact import pose_excess_m
    from fieldc.verify.proof import grid_cells

    centres, _, _ = grid_cells(s)
    n_fields = s.build.n_fields
    worst = (-np.inf, 0, 0)
    for g in range(n_fields):
        ex, _, _ = pose_excess_m(
            s.segments_m(centres),
            s.pieces.radius_m,
            s.beams,
            s.error_m,
            s.fields_m,
            np.full(len(centres), g),
        )
        k = int(np.argmax(ex))
        if ex[k] > worst[0]:
            worst = (ex[k], k, g)
    _, cell, g = worst
    assert lookup["field_of_cell"][cell] != g
    lookup["field_of_cell"][cell] = g
    rewrite(small, "lookup.json", lookup, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    pose = s.describe(centres[cell])
    assert f"proof: counterexample at {pose} (field {g})" in err


def test_lookup_edited_without_rehash_names_the_file(small):
    lookup = load(small, "lookup.json")
    lookup["field_of_cell"][0] = (lookup["field_of_cell"][0] + 1) % 4
    rewrite(small, "lookup.json", lookup, rehash=False)
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity: lookup.json: sha256 does not match the certificate" in err


def test_lookup_cell_naming_a_missing_field(small):
    lookup = load(small, "lookup.json")
    lookup["field_of_cell"][7] = 9
    rewrite(small, "lookup.json", lookup, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    assert (
        "integrity: lookup.json: field_of_cell[7] (cell boom 0..6, arm -20..-10) names field 9"
        in err
    )


def test_margin_changed_in_certificate(small):
    cert = load(small, "certificate.json")
    cert["inputs"]["margin_m"] = 0.1
    (small / "certificate.json").write_text(json.dumps(cert, indent=2))
    code, _, err = run_verify(small)
    assert code == 3
    assert (
        "integrity: certificate.json: inputs.margin_m is 0.1, machine.yaml fields.margin is 0.2"
        in err
    )


def test_margin_changed_in_fields(small):
    fields = load(small, "fields.json")
    fields["margin_m"] = 0.15
    rewrite(small, "fields.json", fields, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity: fields.json: margin_m is 0.15, machine.yaml fields.margin is 0.2" in err


def test_margin_raised_in_machine_yaml(small):
    """A bigger margin in machine.yaml: the hash no longer matches, the certificate's
    inputs disagree, and the fields no longer cover the fatter arm."""
    text = (small / "machine.yaml").read_text()
    assert "margin: 0.2" in text
    (small / "machine.yaml").write_text(text.replace("margin: 0.2", "margin: 0.3"))
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity: machine.yaml: sha256 does not match the certificate" in err
    assert "inputs.margin_m is 0.2, machine.yaml fields.margin is 0.3" in err
    assert "proof          failed" in err


def test_machine_yaml_edited(small):
    (small / "machine.yaml").write_text((small / "machine.yaml").read_text() + "# edited\n")
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity: machine.yaml: sha256 does not match the certificate" in err


def test_machine_yaml_broken(small):
    (small / "machine.yaml").write_text("name: [unclosed\n")
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity: machine.yaml no longer checks:" in err
    assert "proof          skipped" in err


def test_fields_truncated(small):
    """A file that does not decode is bad input (exit 1), named with line and column, as
    for every command that reads the folder (fieldc.outdir.files)."""
    data = (small / "fields.json").read_bytes()
    (small / "fields.json").write_bytes(data[: len(data) // 2])
    code, _, err = run_verify(small)
    assert code == 1
    where = re.escape(str(small / "fields.json"))
    assert re.search(rf"{where}:\d+:\d+: not valid JSON \(truncated\?\)", err)


def test_distance_beyond_the_model_range(small):
    fields = load(small, "fields.json")
    fields["fields"][0]["distances_mm"][300] = 25000  # LMS111: 20 m
    rewrite(small, "fields.json", fields, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    assert (
        "fields[0].distances_mm[300] = 25000 mm is outside the LMS111's range 0 .. 20000 mm" in err
    )


def test_too_many_fields(small):
    fields = load(small, "fields.json")
    fields["fields"] += [
        dict(f, index=len(fields["fields"]) + i) for i, f in enumerate(fields["fields"])
    ]
    rewrite(small, "fields.json", fields, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    assert "8 fields, more than machine.yaml's fields.count 4" in err


def test_unproved_certificate_never_passes(small):
    cert = load(small, "certificate.json")
    cert["proved"] = False
    (small / "certificate.json").write_text(json.dumps(cert))
    code, _, err = run_verify(small)
    assert code == 3
    assert "proved is false" in err


@pytest.mark.parametrize("missing", ["certificate.json", "lookup.json"])
def test_incomplete_folder_is_bad_input(small, missing):
    (small / missing).unlink()
    code, _, err = run_verify(small)
    assert code == 1
    assert f"not a complete fieldc build: missing {missing}" in err
    assert "Traceback" not in err


def test_missing_folder_is_bad_input(tmp_path):
    code, _, err = run_verify(tmp_path / "nowhere")
    assert code == 1
    assert "no such folder" in err


def test_latency_changed_in_certificate(builds, tmp_path):
    import shutil

    folder = tmp_path / "latency"
    shutil.copytree(builds["latency"], folder)
    cert = load(folder, "certificate.json")
    cert["inputs"]["latency_s"] = 0.0
    (folder / "certificate.json").write_text(json.dumps(cert))
    code, _, err = run_verify(folder)
    assert code == 3
    assert "inputs.latency_s is 0.0, machine.yaml switching.latency is 0.05" in err


def test_widening_is_applied(small):
    """The same fields with switching latency added to machine.yaml (hashes and inputs
    updated as the build would write them): every cell now has to be covered 5 deg
    wider on each joint, which the fields were not made for."""
    import hashlib

    text = (small / "machine.yaml").read_text()
    text = text.replace("step: 6\n", "step: 6\n      max_speed: 50\n")
    text = text.replace("step: 10\n", "step: 10\n      max_speed: 50\n")
    text += "switching:\n  latency: 0.1\n"
    (small / "machine.yaml").write_text(text)
    cert = load(small, "certificate.json")
    cert["hashes"]["machine.yaml"] = "sha256:" + hashlib.sha256(text.encode()).hexdigest()
    cert["inputs"]["latency_s"] = 0.1
    cert["inputs"]["max_speed_deg_s"] = [50.0, 50.0]
    (small / "certificate.json").write_text(json.dumps(cert))
    code, out, err = run_verify(small, "--json")
    assert code == 3
    doc = json.loads(out)
    assert doc["checks"]["integrity"] == "ok"
    assert doc["checks"]["proof"] in ("failed", "not proved")
    # the plain cells are still covered: only the widening fails
    assert doc["checks"]["falsification"] == "ok"
