"""Builds in the /2 formats (docs/output-folder.md): a scanners list (the paper's model for
each scanner) and a slew section (the slewing model), end to end through the pipeline.

Each scanner's entries are what a /1 build of that scanner alone writes; the documents'
keys are the ones docs/output-folder.md lists, in its order."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from machinetext import build_text

from fieldc.errors import CoverageError, InputError

JOINTS = """\
arm:
  joints:
    - {name: boom, range: [-10, 80], step: 15, max_speed: 15,
       link: {length: 2.0, width: 0.3, lateral: [-0.3, 0.3]}}
    - {name: arm, range: [-130, -20], step: 22, max_speed: 20,
       link: {length: 1.6, width: 0.25, lateral: [-0.25, 0.25]}}
fields: {count: 4, margin: 0.2, tolerance: 0.05}
"""
FRONT = "{model: LMS111, position: [-0.6, 0.9], rotation: -90, resolution: 0.5"
BACK = "{model: TiM781, position: [-0.5, 1.2], rotation: -90"
TWO = f"""name: two
{JOINTS}scanners:
  - {{name: front, {FRONT[1:]}}}
  - {{name: back, {BACK[1:]}}}
"""
SLEW = "slew: {axis: [-0.4, 0], max_speed: 30, deceleration: 30, reaction: 0.18}\n"
TWOSLEW = f"""name: twoslew
{JOINTS}scanners:
  - {{name: left, {FRONT[1:]}, offset: 1.0}}
  - {{name: right, {BACK[1:]}, offset: -1.0}}
{SLEW}"""
ONESLEW = f"""name: oneslew
{JOINTS}scanner: {FRONT}, offset: 1.0}}
{SLEW}"""


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("v2")
    out = {name: build_text(root, name, text) for name, text in
           (("two", TWO), ("twoslew", TWOSLEW), ("oneslew", ONESLEW))}  # fmt: skip
    front = f"name: front1\n{JOINTS}scanner: {FRONT}}}\n"
    back = f"name: back1\n{JOINTS}scanner: {BACK}}}\n"
    out["front1"] = build_text(root, "front1", front)
    out["back1"] = build_text(root, "back1", back)
    return out


def _doc(folder: Path, name: str) -> dict:
    return json.loads((folder / name).read_text())


def test_two_scanners_without_slew_write_the_2_formats(built):
    folder = built["two"]
    names = sorted(p.name for p in folder.iterdir())
    assert names == [
        "certificate.json", "fields-back.cola", "fields-front.cola", "fields.json",
        "lookup.json", "machine.yaml", "report-back.html", "report-front.html",
    ]  # fmt: skip
    fields = _doc(folder, "fields.json")
    assert list(fields) == ["format", "machine", "margin_m", "slew", "scanners"]
    assert fields["format"] == "fieldc.fields/2" and fields["slew"] is None
    assert [s["name"] for s in fields["scanners"]] == ["front", "back"]
    for s in fields["scanners"]:
        assert list(s) == ["name", "side", "scanner", "fields"] and s["side"] is None
        assert s["scanner"]["offset_m"] is None
    assert fields["scanners"][0]["scanner"]["response_time_s"] == 0.08  # the catalog's LMS111
    assert fields["scanners"][1]["scanner"]["response_time_s"] == 0.134  # TiM781
    lookup = _doc(folder, "lookup.json")
    assert list(lookup) == ["format", "joints", "scanners", "outside"]
    assert lookup["outside"] == {"policy": "stop"}
    for s in lookup["scanners"]:
        assert list(s) == ["name", "selection", "field_of_cell", "slew_speed_of_cell_dps",
                           "outside_field"]  # fmt: skip
        assert len(s["field_of_cell"]) == 30 and s["slew_speed_of_cell_dps"] is None
    cert = _doc(folder, "certificate.json")
    assert cert["format"] == "fieldc.certificate/2" and cert["model"] == "paper"
    assert cert["not_seen"] is None and cert["proved"] is True
    assert cert["inputs"]["slew"] is None and cert["inputs"]["window_s"] == 0.0
    from fieldc.build.emit import sha256

    for name, digest in cert["hashes"].items():
        assert sha256((folder / name).read_bytes()) == digest


@pytest.mark.parametrize("k, alone", [(0, "front1"), (1, "back1")])
def test_each_scanner_says_what_its_one_scanner_build_says(built, k, alone):
    two, one = built["two"], built[alone]
    entry = _doc(two, "fields.json")["scanners"][k]
    single = _doc(one, "fields.json")
    scanner = dict(entry["scanner"])
    del scanner["offset_m"], scanner["response_time_s"]
    assert scanner == single["scanner"]
    assert entry["fields"] == single["fields"]
    assert (
        _doc(two, "lookup.json")["scanners"][k]["field_of_cell"]
        == (_doc(one, "lookup.json")["field_of_cell"])
    )
    cert = _doc(two, "certificate.json")["scanners"][k]
    assert cert["fields"] == _doc(one, "certificate.json")["fields"]
    name = entry["name"]
    assert (two / f"fields-{name}.cola").read_text().splitlines()[1:] == (
        (one / "fields.cola").read_text().splitlines()[1:]  # the first names the machine
    )


def test_a_slewing_build(built):
    folder = built["twoslew"]
    fields = _doc(folder, "fields.json")
    assert fields["slew"] == {"axis_m": [-0.4, 0.0], "max_speed_dps": 30.0,
                              "deceleration_dps2": 30.0, "reaction_s": 0.18,
                              "body_radius_m": None, "window_s": 0.0}  # fmt: skip
    assert [(s["name"], s["side"]) for s in fields["scanners"]] == [
        ("left", "left"), ("right", "right")]  # fmt: skip
    assert [s["scanner"]["offset_m"] for s in fields["scanners"]] == [1.0, -1.0]
    lookup = _doc(folder, "lookup.json")
    for s in lookup["scanners"]:
        speeds = s["slew_speed_of_cell_dps"]
        assert len(speeds) == 30
        assert all(0.0 <= v <= 30.0 and round(v * 100) == pytest.approx(v * 100) for v in speeds)
    cert = _doc(folder, "certificate.json")
    assert cert["model"] == "slewing" and cert["inputs"]["window_s"] == 0.0
    assert cert["not_seen"].startswith("An obstacle already between the scan plane and the arm")
    for s, table in zip(cert["scanners"], lookup["scanners"], strict=True):
        speed = s["slew_speed"]
        assert speed["slowest_dps"] == min(table["slew_speed_of_cell_dps"])
        assert speed["protected_radius_m"] == 1.0  # e, as no body_radius is given
        assert speed["share_at_max"] == pytest.approx(
            sum(v == 30.0 for v in table["slew_speed_of_cell_dps"]) / 30, abs=1e-6
        )
        # the boom's foot stands within 1 m of the axis: in the blind zone at every pose
        assert s["blind_zone"]["links"][0] == "boom"
        assert s["blind_zone"]["protected_radius_m"] == 1.0


def test_one_scanner_with_slew_keeps_the_file_names(built):
    folder = built["oneslew"]
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["certificate.json", "fields.cola", "fields.json", "lookup.json",
                     "machine.yaml", "report.html"]  # fmt: skip
    fields = _doc(folder, "fields.json")
    assert fields["format"] == "fieldc.fields/2"
    assert [(s["name"], s["side"]) for s in fields["scanners"]] == [("", "left")]


def test_paper_method_refuses_the_2_formats(tmp_path):
    with pytest.raises(InputError, match="--method paper compares one scanner"):
        build_text(tmp_path, "two", TWO, method="paper")


def test_a_scanner_problem_is_located_at_its_key(tmp_path):
    text = TWO.replace("position: [-0.5, 1.2], rotation: -90", "position: [-0.5, 1.2], "
                       "rotation: -90, fov: [80, 100]")  # fmt: skip
    with pytest.raises(InputError) as info:
        build_text(tmp_path, "two", text)
    message = str(info.value)
    assert message.startswith(f"{tmp_path / 'two.yaml'}:11:76: ") and (
        ": scanners[1].fov: the arm leaves the scanner's field of view at" in message
    )


def test_a_failed_scanner_names_itself(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise CoverageError(f"{tmp_path / 'two.yaml'}: not certified: a test")

    monkeypatch.setattr("fieldc.build.selfcheck.self_check", refuse)
    with pytest.raises(CoverageError) as info:
        build_text(tmp_path, "two", TWO)
    assert str(info.value) == f"{tmp_path / 'two.yaml'}: scanner 'front': not certified: a test"


def test_the_slewing_self_check_refuses_the_builds_fields_shortened(built):
    """The self-check passed the build's fields; 5 % shorter, it finds crossing points
    beyond them (so it can fail on a build's real output)."""
    import dataclasses

    import numpy as np

    from fieldc.build.cells import make_grid
    from fieldc.build.crossing import check_crossings, sides_of
    from fieldc.machine import load_machine

    folder = built["twoslew"]
    machine = load_machine(folder / "machine.yaml")
    grid = make_grid(machine.arm)
    fields, lookup = _doc(folder, "fields.json"), _doc(folder, "lookup.json")
    for k, scanner in enumerate(machine.scanners):
        view = dataclasses.replace(machine, scanner=scanner, scanners=())
        mm = np.array([f["distances_mm"] for f in fields["scanners"][k]["fields"]])
        group = np.array(lookup["scanners"][k]["field_of_cell"])
        args = (view, sides_of(view, scanner), grid.centres_deg, grid.halves_deg, group)
        assert check_crossings(*args, mm, str) > 0
        with pytest.raises(CoverageError, match=f"scanner '{scanner.name}'"):
            check_crossings(*args, (mm * 0.95).astype(np.int64), str, scanner.name)


MIRRORED = f"""name: mirrored
{JOINTS}scanners:
  - {{name: left, {FRONT[1:]}, offset: 1.0}}
  - {{name: right, {FRONT[1:]}, offset: -1.0}}
{SLEW}"""


def test_a_mirrored_scanner_reuses_its_twin_and_writes_the_same_bytes(tmp_path, monkeypatch):
    """The right scanner of a symmetric arm is the left one's mirror: its stages are not
    run again, and the folder is byte for byte the one built with every scanner's stages
    run (the reuse switched off)."""
    from fieldc.build import pipeline

    calls = []
    real = pipeline.SCANNER_STAGES[0]

    def counted(state, progress):
        calls.append(state.machine.scanner.name)
        return real(state, progress)

    monkeypatch.setattr(pipeline, "SCANNER_STAGES", (counted, *pipeline.SCANNER_STAGES[1:]))
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    reused = build_text(tmp_path / "a", "mirrored", MIRRORED)
    assert calls == ["left"]
    monkeypatch.setattr(pipeline, "_mirror_twin", lambda view, done: None)
    full = build_text(tmp_path / "b", "mirrored", MIRRORED)
    assert calls == ["left", "left", "right"]
    names = sorted(p.name for p in reused.iterdir())
    assert names == sorted(p.name for p in full.iterdir())
    for name in names:
        assert (reused / name).read_bytes() == (full / name).read_bytes(), name


@pytest.mark.parametrize(
    "change",
    [
        ("offset: -1.0}", "offset: -1.1}"),  # the plane farther from the axis
        ("lateral: [-0.25, 0.25]", "lateral: [-0.25, 0.3]"),  # a link not symmetric
        (  # the scanner mounted elsewhere
            "name: right, model: LMS111, position: [-0.6, 0.9]",
            "name: right, model: LMS111, position: [-0.6, 1.0]",
        ),
    ],
)
def test_a_scanner_that_is_not_a_mirror_is_built_on_its_own(tmp_path, change):
    text = MIRRORED.replace(*change)
    assert text != MIRRORED
    assert _twin_found(tmp_path / "changed.yaml", text) is False
    assert _twin_found(tmp_path / "mirrored.yaml", MIRRORED) is True


def _twin_found(path: Path, text: str) -> bool:
    """Does the machine's second scanner find the first as its mirror twin?"""
    from fieldc.build import pipeline
    from fieldc.machine.check import load_machine

    path.write_text(text)
    m = load_machine(path)
    left, right = (
        pipeline.dataclasses.replace(m, scanner=s, scanners=()) for s in m.all_scanners()
    )
    done = [pipeline.State(machine_path="", method="fieldc", out_dir=None, machine=left,
                           slew_geometry=pipeline._slew_geometry(left))]  # fmt: skip
    twin = pipeline._mirror_twin(right, done)
    assert twin is None or twin is done[0]
    return twin is not None
