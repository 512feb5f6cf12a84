"""Build folders made by hand, without fieldc build: the fields come from dense sampling
of poses with an arm dilated by an extra allowance larger than anything the arm can move
between samples, so they are sound by construction (and loose). verify must accept them,
with the fallback policy and the ray footprint too, and reject them when they are cut.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from machinetext import capsule, machine_yaml, outlined, section
from verifyhelpers import run_verify

from fieldc.machine import check_machine_text

MACHINE = machine_yaml(
    "handmade",
    [
        capsule("boom", [10, 50], 10, 1.5, 0.3),
        outlined("tool", [-60, 0], 15, 0.8, [[0, -0.2], [0.8, 0], [0.3, 0.3]]),
    ],
    section("scanner", model="LMS111", position=[-0.5, 0.8], rotation=-90, resolution=0.5),
    section("fields", count=3, margin=0.1),
)
SAMPLES = 11  # per joint per cell: 1.5 deg apart at most in the tool, 1 deg in the boom
ALLOWANCE_M = 0.06  # > (0.5 deg + 0.75 deg) * (1.5 + 0.8 m) * pi / 180 = 0.05 m


def handmade(folder: Path, *, footprint: str = "wedge", outside: str = "stop") -> dict:
    text = MACHINE.replace("margin: 0.1", f"margin: 0.1\n  footprint: {footprint}")
    text += f"outside: {outside}\n"
    m = check_machine_text(text, "handmade.yaml")
    edges = [
        np.append(np.arange(j.min_deg, j.max_deg, j.step_deg), j.max_deg) for j in m.arm.joints
    ]
    counts = [len(e) - 1 for e in edges]
    n_fields = 2
    field_of_cell = [
        min(k * n_fields // counts[0], n_fields - 1)
        for k in range(counts[0])
        for _ in range(counts[1])
    ]
    sc = m.scanner
    p = np.array(sc.position_m)
    res = float(sc.resolution_deg)
    reach = np.zeros((n_fields, sc.beams))
    for cell, f in enumerate(field_of_cell):
        i0, i1 = divmod(cell, counts[1])
        for a0 in np.linspace(edges[0][i0], edges[0][i0 + 1], SAMPLES):
            for a1 in np.linspace(edges[1][i1], edges[1][i1 + 1], SAMPLES):
                phi0, phi1 = math.radians(a0), math.radians(a0 + a1)
                j1 = np.array([1.5 * math.cos(phi0), 1.5 * math.sin(phi0)])
                rot = np.array(
                    [[math.cos(phi1), -math.sin(phi1)], [math.sin(phi1), math.cos(phi1)]]
                )
                outline = j1 + np.array(m.arm.joints[1].link.outline_m) @ rot.T
                grow = m.fields.margin_m + ALLOWANCE_M
                arm = shapely.union(
                    shapely.LineString([(0, 0), j1]).buffer(0.15 + grow),
                    shapely.Polygon(outline).buffer(grow),
                )
                xy = shapely.get_coordinates(shapely.segmentize(arm.exterior, 0.002))
                d = xy - p
                device = np.degrees(np.arctan2(d[:, 1], d[:, 0])) - sc.rotation_deg
                beam = np.rint((device - sc.fov_deg[0]) / res).astype(int)
                assert ((beam >= 0) & (beam < sc.beams)).all()
                np.maximum.at(reach[f], beam, np.hypot(d[:, 0], d[:, 1]))
    err = m.fields.measurement_error_m
    mm = np.where(reach > 0, np.ceil((reach + err) * 1000), 0).astype(int)
    fallback = None
    if outside == "fallback":
        mm = np.vstack([mm, mm.max(axis=0)])
        fallback = len(mm) - 1
    files = {
        "machine.yaml": text.encode(),
        "fields.json": _json(
            {
                "format": "fieldc.fields/1",
                "machine": m.name,
                "scanner": {
                    "model": sc.model.name,
                    "position": list(sc.position_m),
                    "rotation_deg": sc.rotation_deg,
                    "mirrored": False,
                    "start_deg": sc.fov_deg[0],
                    "resolution_deg": res,
                    "beams": sc.beams,
                    "footprint_deg": res if footprint == "wedge" else 0.0,
                    "measurement_error_m": err,
                },
                "margin_m": m.fields.margin_m,
                "fields": [{"index": k, "distances_mm": row.tolist()} for k, row in enumerate(mm)],
            }
        ),
        "lookup.json": _json(
            {
                "format": "fieldc.lookup/1",
                "joints": [
                    {
                        "name": j.name,
                        "min_deg": j.min_deg,
                        "max_deg": j.max_deg,
                        "step_deg": j.step_deg,
                        "cells": n,
                    }
                    for j, n in zip(m.arm.joints, counts, strict=True)
                ],
                "field_of_cell": field_of_cell,
                "outside": {"policy": outside, "field": fallback},
                "selection": "host",
            }
        ),
    }
    files["certificate.json"] = _json(
        {
            "format": "fieldc.certificate/1",
            "tool": "hand",
            "method": "fieldc",
            "proved": True,
            "claim": "by hand",
            "hashes": {k: "sha256:" + hashlib.sha256(v).hexdigest() for k, v in files.items()},
            "inputs": {
                "footprint": footprint,
                "margin_m": m.fields.margin_m,
                "measurement_error_m": err,
                "tolerance_m": m.fields.tolerance_m,
                "latency_s": 0.0,
                "max_speed_deg_s": [None, None],
                "outside": outside,
                "clustering": "refine",
                "seed": 0,
            },
            "fields": [{"index": k} for k in range(len(mm))],
        }
    )
    folder.mkdir()
    for name, data in files.items():
        (folder / name).write_bytes(data)
    return {"distances_mm": mm, "field_of_cell": field_of_cell}


def _json(doc) -> bytes:
    return (json.dumps(doc, indent=2) + "\n").encode()


@pytest.mark.parametrize(
    "footprint,outside", [("wedge", "stop"), ("wedge", "fallback"), ("ray", "stop")]
)
def test_handmade_fields_verify(tmp_path, footprint, outside):
    handmade(tmp_path / "b", footprint=footprint, outside=outside)
    code, out, err = run_verify(tmp_path / "b", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert min(s for s in doc["min_slack_mm"] if s is not None) >= 0
    # the corners are sampled poses: the exact arm stays about the allowance inside
    closest = doc["details"]["falsification"]["max_excess_mm"]
    assert closest["corners"] <= -(1000 * ALLOWANCE_M - 10)
    assert closest["random"] < 0


def test_handmade_fields_cut_fail(tmp_path):
    """Every distance cut by the allowance and 50 mm more: the sampled envelope itself
    no longer fits."""
    made = handmade(tmp_path / "b")
    fields = json.loads((tmp_path / "b" / "fields.json").read_text())
    cut = int(1000 * ALLOWANCE_M) + 50
    for f in fields["fields"]:
        f["distances_mm"] = [max(0, d - cut) if d else 0 for d in f["distances_mm"]]
    data = _json(fields)
    (tmp_path / "b" / "fields.json").write_bytes(data)
    cert = json.loads((tmp_path / "b" / "certificate.json").read_text())
    cert["hashes"]["fields.json"] = "sha256:" + hashlib.sha256(data).hexdigest()
    (tmp_path / "b" / "certificate.json").write_text(json.dumps(cert))
    code, out, err = run_verify(tmp_path / "b", "--json")
    assert code == 3
    doc = json.loads(out)
    assert doc["checks"]["proof"] == "failed" and doc["checks"]["falsification"] == "failed"
    assert doc["details"]["falsification"]["uncovered"]["random"] > 0
    assert len(made["field_of_cell"]) == 16


def test_fallback_field_must_cover_the_whole_box(tmp_path):
    """A fallback field that is not at least every field on every beam is proved on its
    own over every cell: cut on its largest beam, it fails there."""
    made = handmade(tmp_path / "b", outside="fallback")
    folder = tmp_path / "b"
    fields = json.loads((folder / "fields.json").read_text())
    fb = len(fields["fields"]) - 1
    row = fields["fields"][fb]["distances_mm"]
    i = int(np.argmax(row))
    row[i] -= 100
    data = _json(fields)
    (folder / "fields.json").write_bytes(data)
    cert = json.loads((folder / "certificate.json").read_text())
    cert["hashes"]["fields.json"] = "sha256:" + hashlib.sha256(data).hexdigest()
    (folder / "certificate.json").write_text(json.dumps(cert))
    code, _, err = run_verify(folder)
    assert code == 3
    assert f"(field {fb}): beam {i}: the arm reaches" in err
    assert made["distances_mm"].shape[0] == 3


def test_falsification_beside_the_proof_gives_the_sequential_numbers(tmp_path, monkeypatch):
    """verify runs the falsification beside the proof's top level and hands its refuted
    fields over before any cell is split: the proof's numbers are those of the two in
    turn, the refuted fields do change them (they are not split), and the proof asks for
    them only after the top level."""
    from fieldc.verify import proof, run
    from fieldc.verify.falsify import falsify
    from fieldc.verify.folder import read_folder
    from fieldc.verify.integrity import check_integrity
    from fieldc.verify.setup import make_setup

    handmade(tmp_path / "b")
    fields = json.loads((tmp_path / "b" / "fields.json").read_text())
    # field 0 cut by 30 mm (inside the allowance: cells to split) and its largest beam
    # by 100 mm more (the falsification finds it)
    row = [max(0, d - 30) if d else 0 for d in fields["fields"][0]["distances_mm"]]
    row[int(np.argmax(row))] -= 100
    fields["fields"][0]["distances_mm"] = row
    data = _json(fields)
    (tmp_path / "b" / "fields.json").write_bytes(data)
    cert = json.loads((tmp_path / "b" / "certificate.json").read_text())
    cert["hashes"]["fields.json"] = "sha256:" + hashlib.sha256(data).hexdigest()
    (tmp_path / "b" / "certificate.json").write_text(json.dumps(cert))

    _, build = check_integrity(read_folder(tmp_path / "b"))
    assert build is not None
    setup = make_setup(build)
    fal = falsify(setup, 10000, np.random.default_rng(0))
    assert fal.uncovered_fields == (0,)
    turn = proof.prove(setup, refuted=set(fal.uncovered_fields))
    blind = proof.prove(setup)
    assert (blind.sub_cells, blind.n_not_proved) != (turn.sub_cells, turn.n_not_proved)

    order: list[str] = []
    top_level = proof._top_level

    def noted_top_level(*args):
        out = top_level(*args)
        order.append("top level")
        return out

    monkeypatch.setattr(proof, "_top_level", noted_top_level)
    falsify_timed = run._falsify_timed

    def noted_falsify(*args):
        out = falsify_timed(*args)
        order.append("falsified")
        return out

    monkeypatch.setattr(run, "_falsify_timed", noted_falsify)
    prove = proof.prove

    def noted_prove(setup, refuted, **kw):
        def asked():
            order.append("asked")
            return refuted()

        return prove(setup, refuted=asked, **kw)

    monkeypatch.setattr(run, "prove", noted_prove)
    result = run.verify_build(tmp_path / "b")
    assert order.index("top level") < order.index("asked")
    assert order.index("falsified") < len(order)
    got = result.details["proof"]
    assert (got["sub_cells"], got["not_proved"], got["counterexamples"]) == (
        turn.sub_cells,
        turn.n_not_proved,
        turn.n_counterexamples,
    )
    assert result.min_slack_mm == list(turn.min_slack_mm)
    assert result.details["falsification"]["uncovered"] == fal.uncovered


@pytest.mark.parametrize("name", ["small", "outline_mirrored"])
def test_sub_cells_check_again_only_the_links_their_cell_did_not_prove(builds, name, monkeypatch):
    """A link whose enclosure fits over a whole cell fits over every part of it: its
    halves keep that verdict, and only the links still failing (from the split joint on)
    are checked again. Spied: every link a sub-cell is checked for failed at the top
    level for the cell it lies in (the old route re-checked every link from the split
    joint on, proved or not, which this test sees)."""
    from fieldc.verify import proof
    from fieldc.verify.enclose import Evaluator
    from fieldc.verify.folder import read_folder
    from fieldc.verify.integrity import check_integrity
    from fieldc.verify.setup import make_setup

    setup = make_setup(check_integrity(read_folder(builds[name]))[1])
    top: dict[str, np.ndarray] = {}
    asked: list[tuple[np.ndarray, list[int]]] = []
    real_top, real_run = proof._top_level, Evaluator.run_many

    def top_level(ev, s, cell_id, field):
        ok, slack = real_top(ev, s, cell_id, field)
        top["ok"] = ok
        return ok, slack

    def run_many(self, jobs):
        if "ok" in top:  # the sub-cells
            asked.extend((boxes[0], links) for boxes, _, links in jobs)
        return real_run(self, jobs)

    monkeypatch.setattr(proof, "_top_level", top_level)
    monkeypatch.setattr(Evaluator, "run_many", run_many)
    result = proof.prove(setup)
    assert result.status == "ok" and result.sub_cells > 0 and asked
    edges = setup.edges_deg
    for centres, links in asked:
        idx = [np.searchsorted(e, centres[:, j]) - 1 for j, e in enumerate(edges)]
        cell = np.ravel_multi_index(idx, setup.build.counts)
        assert not top["ok"][cell][:, links].any()
