"""`fieldc mounts` on a slewing machine (docs/mounts.md, slewing): the searched scanner,
the offset axis and its errors, infeasible planes, and the slowest permitted slew speed
beside the area (each a few seconds on tiny_slewing.yaml)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from mountshelpers import TINY

from fieldc.build.cells import make_grid
from fieldc.cli import main
from fieldc.errors import InputError
from fieldc.kernel.slew import slew_geometry
from fieldc.kernel.slewspeed import permitted_speeds
from fieldc.machine import check_machine_text, load_machine
from fieldc.mounts.candidates import (
    candidates,
    current_mount,
    machine_text,
    scanner_view,
)
from fieldc.mounts.estimate import estimate
from fieldc.mounts.evaluate import evaluate_candidate
from fieldc.mounts.feasibility import FEASIBLE, PLANE, SIDE
from fieldc.mounts.space import check_search_text

SLEWING = Path(__file__).parent / "tiny_slewing.yaml"


@pytest.fixture(scope="module")
def machine():
    return load_machine(SLEWING)


def search(text: str, machine, path: str = "search.yaml"):
    return check_search_text(text, path, machine=machine)


def refused(text: str, machine) -> str:
    with pytest.raises(InputError) as err:
        search(text, machine)
    return str(err.value)


def test_offset_axis_parses_as_a_list_or_a_range(machine):
    space = search("mounts:\n  points: [[-0.6, 0.9]]\n  offset: [-0.9, -1.5]\n", machine)
    assert space.offsets_m == (-0.9, -1.5) and space.scanner is None and space.size == 2
    space = search(
        "mounts:\n  points: [[-0.6, 0.9]]\n  scanner: right\n"
        "  offset: {from: -1.5, to: -0.9, step: 0.2}\n",
        machine,
    )
    assert space.offsets_m == (-1.5, -1.3, -1.1, -0.9) and space.scanner == "right"
    assert space.size == 4
    items = candidates(space, machine)
    assert [c.offset_m for c in items] == [-1.5, -1.3, -1.1, -0.9]
    assert {c.scanner for c in items} == {"right"}
    assert items[0].label == "x-0.6_y0.9_w-1.5_r-90_LMS111_0.5"
    # a single value is a list of one; no offset: the scanner's own (the first: left)
    assert search("mounts:\n  points: [[0, 1]]\n  offset: 1.3\n", machine).offsets_m == (1.3,)
    own = candidates(search("mounts:\n  points: [[0, 1]]\n", machine), machine)
    assert [(c.scanner, c.offset_m) for c in own] == [("left", 0.9)]


def test_offset_errors_are_located(machine):
    assert refused("mounts:\n  points: [[0, 1]]\n  offset: {from: 1, to: 2, step: 0}\n",
                   machine) == (
        "search.yaml:3:34: mounts.offset.step: expected a number > 0, got 0"
    )  # fmt: skip
    assert refused("mounts:\n  points: [[0, 1]]\n  offset: [1, x]\n", machine) == (
        "search.yaml:3:15: mounts.offset[1]: expected a number, got 'x'"
    )
    assert refused("mounts:\n  points: [[0, 1]]\n  scanner: rihgt\n", machine) == (
        "search.yaml:3:12: mounts.scanner: expected 'left' or 'right' (a name of the "
        "machine's scanners), got 'rihgt'; did you mean 'right'?"
    )


def test_offset_without_slew_is_a_located_error(tmp_path: Path):
    text = TINY.read_text() + "  offset: [0.5, 1.0]\n"
    path = tmp_path / "m.yaml"
    path.write_text(text)
    line = text.splitlines().index("  offset: [0.5, 1.0]") + 1
    result = CliRunner().invoke(main, ["mounts", str(path), "-o", str(tmp_path / "out")])
    assert result.exit_code == 1, result.output
    assert result.output.strip() == (
        f"fieldc: error: {path}:{line}:11: mounts.offset: only used with a slew section (the "
        "lateral position w of the scan plane of the slewing model); add slew to the machine "
        "or remove mounts.offset"
    )
    assert "Traceback" not in result.output
    one = load_machine(TINY)
    assert refused("mounts:\n  points: [[0, 1]]\n  scanner: left\n", one).startswith(
        "search.yaml:3:12: mounts.scanner: only used with a scanners: list"
    )


@pytest.mark.parametrize(
    ("offset", "reason", "says"),
    [
        (-0.3, PLANE, "scanners[1].offset: the dilated boom reaches the scan plane"),
        (0.0, SIDE, "scanners[1].offset: the scan plane holds the slew axis"),
        (0.9, SIDE, "scanners[1].offset: the scan plane at offset 0.9 m is on the left"),
        (-0.9, FEASIBLE, ""),
    ],
)
def test_an_infeasible_offset_is_reported(machine, offset, reason, says):
    cand = dataclasses.replace(current_mount(machine, "right"), index=0, offset_m=offset)
    outcome = evaluate_candidate(machine.source_text, str(SLEWING), cand, 2.0)
    f = outcome.feasibility
    assert f.reason == reason, f
    assert (outcome.quality is None) == (reason != FEASIBLE)
    if says:  # located in the candidate's machine text (as best.yaml would be)
        edited = machine_text(machine.source_text, cand).splitlines()
        right = next(k for k, t in enumerate(edited) if t.endswith("name: right"))
        line = edited.index(f"    offset: {offset:g}", right) + 1
        assert f.message.startswith(f"{SLEWING}:{line}:13: {says}"), f.message


def test_the_searched_scanner_alone_is_edited(machine):
    cand = dataclasses.replace(current_mount(machine, "right"), x_m=-0.8, offset_m=-1.5)
    edited = check_machine_text(machine_text(machine.source_text, cand), "e.yaml")
    left, right = edited.scanners
    assert left == dataclasses.replace(machine.scanners[0], name="left")
    assert (right.position_m, right.offset_m) == ((-0.8, 0.9), -1.5)
    assert scanner_view(edited, "right").scanner == right
    assert scanner_view(edited, "right").scanners == ()


def independent_slowest(view, factor: float) -> float:
    """The slowest permitted speed over the coarse grid, recomputed: the joints' steps
    times factor (at most the range), the grid of those cells, permitted_speeds on them,
    capped at slew.max_speed and rounded down to 0.01 deg/s as the build stores it."""
    joints = tuple(
        dataclasses.replace(j, step_deg=min(j.step_deg * factor, j.max_deg - j.min_deg))
        for j in view.arm.joints
    )
    coarse = dataclasses.replace(view, arm=dataclasses.replace(view.arm, joints=joints))
    grid = make_grid(coarse.arm)
    geo = slew_geometry(coarse, coarse.scanner)
    raw = permitted_speeds(coarse, geo, grid.centres_deg, grid.halves_deg)
    slowest = min(float(np.min(raw)), coarse.slew.max_speed_deg_s)
    return math.floor(max(slowest, 0.0) * 100.0) / 100.0


def test_slowest_speed_is_permitted_speeds_on_the_coarse_cells(machine):
    found = {}
    for offset in (-0.9, -1.5):
        cand = dataclasses.replace(current_mount(machine, "right"), offset_m=offset)
        edited = machine_text(machine.source_text, cand)
        view = scanner_view(check_machine_text(edited, str(SLEWING)), "right")
        q = estimate(view, edited, 2.0)
        assert q.slowest_speed_dps is not None and q.slowest_speed_dps > 0
        assert q.slowest_speed_dps == independent_slowest(view, 2.0), offset
        found[offset] = q
    # a farther plane: an obstacle is seen earlier, the superstructure may slew faster
    assert found[-1.5].slowest_speed_dps > found[-0.9].slowest_speed_dps + 1.0
    # the slewing kernel's area (the side view's would not change with the plane)
    assert found[-1.5].mean_area_m2 != found[-0.9].mean_area_m2


def test_search_ranks_by_area_with_the_speed_beside_it(tmp_path: Path, machine):
    out = tmp_path / "out"
    result = CliRunner().invoke(
        main, ["mounts", str(SLEWING), "--workers", "1", "--top", "0", "--json", "-o", str(out)]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    doc = json.loads((out / "ranking.json").read_text())
    assert doc["scanner"] == "right" and summary["scanner"] == "right"
    rows = doc["ranking"]
    with open(out / "ranking.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert [r["slowest_speed_dps"] for r in table] == [
        "" if r["slowest_speed_dps"] is None else str(r["slowest_speed_dps"]) for r in rows
    ]
    ranked = [r for r in rows if r["rank"] is not None]
    assert [r["mean_area_m2"] for r in ranked] == sorted(r["mean_area_m2"] for r in ranked)
    assert len(ranked) == 5 and all(r["slowest_speed_dps"] > 0 for r in ranked)
    assert {r["reason"] for r in rows if r["rank"] is None} == {PLANE, SIDE}
    assert {r["offset_m"] for r in rows} == {-0.3, -0.9, -1.5, 0.9, -1.2}  # and the current
    assert summary["best"] is None and summary["best_speed_dps"] is None  # --top 0
    page = (out / "report.html").read_text()
    # per offset (4) a map of the area and one of the slowest speed; the current mount's
    # own offset (-1.2) is a fifth view
    assert page.count("<svg") == 2 * 5 and page.count(": slowest slew speed</text>") == 5
    assert "the dilated arm reaches the scan plane" in page
    assert f"slowest slew speed {ranked[0]['slowest_speed_dps']:g} deg/s" in page
