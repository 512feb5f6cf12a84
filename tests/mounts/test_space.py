"""The search file: checked like the machine file (file:line:col, key, expected vs got,
exit 1), and what a good one means."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner
from mountshelpers import TINY

from fieldc.cli import main
from fieldc.errors import InputError
from fieldc.machine import load_machine
from fieldc.mounts.candidates import candidates
from fieldc.mounts.space import check_search_text, load_search

BAD = [
    (
        "mounts:\n  positon: {x: [1], y: [2]}\n",
        "search.yaml:2:3: mounts.positon: unknown key; did you mean 'position'?",
    ),
    (
        "mounts:\n  position:\n    x: {from: 0, to: -1, step: 0.5}\n    y: [1]\n",
        "search.yaml:3:22: mounts.position.x.to: expected a number >= from (0), got -1",
    ),
    (
        "mounts:\n  position:\n    x: {from: 0, to: 1, step: -0.5}\n    y: [1]\n",
        "search.yaml:3:31: mounts.position.x.step: expected a number > 0, got -0.5",
    ),
    (
        "mounts:\n  position: {x: [0, 1], y: ['2']}\n",
        "search.yaml:2:29: mounts.position.y[0]: expected a number, got '2' (text, not a "
        "number: remove the quotes)",
    ),
    (
        "mounts:\n  points: [[0, 1], [0, 1, 2]]\n",
        "search.yaml:2:20: mounts.points[1]: expected [x, y] in metres (2 numbers), "
        "got a list of 3",
    ),
    (
        "mounts:\n  points: [[0, 1]]\n  model: [LMS151, LMS155]\n",
        "search.yaml:3:19: mounts.model[1]: expected 'LMS111', 'LMS151', 'LMS511' or 'TiM781' "
        "(a known scanner model), got 'LMS155'; did you mean 'LMS151'?",
    ),
    (
        "mounts:\n  points: [[0, 1]]\n  mirrored: [yes please]\n",
        "search.yaml:3:14: mounts.mirrored[0]: expected true or false, got 'yes please'",
    ),
    (
        "mounts:\n  points: [[0, 1]]\n  rotation: [-90, -90]\n",
        "search.yaml:3:19: mounts.rotation[1]: duplicate value -90 (also mounts.rotation[0])",
    ),
    (
        "mounts:\n  points: [[0, 1]]\n  position: {x: [0], y: [1]}\n",
        "search.yaml:2:3: mounts: give the positions either as position: {x: ..., y: ...} (a "
        "grid) or as points: [[x, y], ...] (a list), exactly one of them",
    ),
    (
        "mounts:\n  points: [[0, 1]]\n  coarsen: 0.5\n",
        "search.yaml:3:12: mounts.coarsen: expected a number from 1 to 1000, got 0.5",
    ),
    (
        "mounts:\n  position: {x: {from: 0, to: 100, step: 0.1}, "
        "y: {from: 0, to: 100, step: 0.1}}\n",
        "search.yaml:2:3: mounts: the search has 1,002,001 candidates, more than the limit of "
        "100,000; use larger steps or fewer values",
    ),
    (
        "name: x\n",
        "search.yaml:1:1: mounts: expected a search file: a mapping with a mounts: section",
    ),
    ("mounts: [1, 2]\n", "search.yaml:1:9: mounts: expected a mapping of position, points,"),
    (
        "mounts:\n  points: [[0, 1]]\nmount: 1\n",
        "search.yaml:3:1: mount: unknown key; did you mean",
    ),
    ("mounts:\n  points: [[0, 1]\n", "search.yaml:3:1: "),  # YAML syntax
]


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_search_files_exit_1_with_their_location(tmp_path: Path, monkeypatch, text, message):
    monkeypatch.chdir(tmp_path)
    Path("search.yaml").write_text(text)
    Path("tiny.yaml").write_text(TINY.read_text())
    result = CliRunner().invoke(main, ["mounts", "tiny.yaml", "--search", "search.yaml"])
    assert result.exit_code == 1, result.output
    assert f"fieldc: error: {message}" in result.output, result.output
    assert "Traceback" not in result.output
    assert not Path("out").exists()


def test_machine_without_mounts_section(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = TINY.read_text()
    Path("tiny.yaml").write_text(text[: text.index("mounts:")])
    result = CliRunner().invoke(main, ["mounts", "tiny.yaml"])
    assert result.exit_code == 1
    assert "tiny.yaml:3:1: mounts: the machine file has no mounts: section" in result.output


def test_bad_mounts_section_in_the_machine_file(tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("tiny.yaml").write_text(TINY.read_text().replace("[-90, -60]", "[-90, west]"))
    result = CliRunner().invoke(main, ["mounts", "tiny.yaml"])
    assert result.exit_code == 1
    assert "tiny.yaml:27:19: mounts.rotation[1]: expected a number, got 'west'" in result.output


def test_usage_errors_exit_2(tmp_path: Path):
    result = CliRunner().invoke(
        main, ["mounts", str(TINY), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]
    )
    assert result.exit_code == 2
    assert "give --workers or --scheduler, not both" in result.output


def test_ranges_and_the_product():
    space = check_search_text(
        "mounts:\n  position:\n    x: {from: -1.0, to: -0.4, step: 0.2}\n    y: [1.6, 1.4]\n"
        "  rotation: -90\n  mirrored: [false, true]\n  coarsen: 3\n",
        "s.yaml",
    )
    # 0.2 steps give -0.6 and -0.4, not -0.6000000000000001; `to` is reached
    assert space.points_m == tuple((x, y) for x in (-1.0, -0.8, -0.6, -0.4) for y in (1.6, 1.4))
    assert space.grid_shape == (4, 2)
    assert space.rotations_deg == (-90.0,) and space.mirrored == (False, True)
    assert space.size == 16 and space.coarsen == 3.0
    machine = load_machine(TINY)
    items = candidates(space, machine)
    assert len(items) == 16 and [c.index for c in items] == list(range(16))
    assert {c.model for c in items} == {"LMS111"} and {c.resolution_deg for c in items} == {0.5}
    assert len({c.key for c in items}) == 16


def test_the_shipped_thor_search():
    path = Path(__file__).parents[2] / "machines" / "thor-mounts.yaml"
    space, _ = load_search(str(path), None)
    machine = load_machine(path)
    items = candidates(space, machine)
    assert len(items) >= 200
    now = machine.scanner
    assert any(
        (c.x_m, c.y_m, c.rotation_deg) == (*now.position_m, now.rotation_deg) for c in items
    ), "the search contains thor's own mount"


def test_search_file_must_exist(tmp_path: Path):
    with pytest.raises(InputError, match="cannot read"):
        load_search(str(TINY), str(tmp_path / "missing.yaml"))
