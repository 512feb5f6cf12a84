"""`fieldc mounts` end to end: the output folder (ranking, best.yaml, page, full builds),
written atomically; Ctrl-C leaves nothing."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from mountshelpers import TINY

from fieldc.cli import main
from fieldc.machine import load_machine
from fieldc.mounts import engine
from fieldc.mounts.candidates import current_mount
from fieldc.mounts.run import search_mounts

FIELDC = str(Path(sys.executable).parent / "fieldc")


@pytest.fixture(scope="module")
def searched(tmp_path_factory) -> tuple[Path, dict]:
    folder = tmp_path_factory.mktemp("run")
    machine = folder / "tiny_mounts.yaml"
    machine.write_text(TINY.read_text())
    result = CliRunner().invoke(
        main, ["mounts", str(machine), "--workers", "1", "--top", "2", "--json",
               "-o", str(folder / "out")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    return folder / "out", summary


def test_folder_contents(searched):
    out, summary = searched
    names = sorted(p.name for p in out.iterdir())
    rows = json.loads((out / "ranking.json").read_text())
    best = [r for r in rows["ranking"] if r["rank"] in (1, 2)]
    current = rows["current"]
    assert current["current"] and current["label"] == "x-2_y2_r-90_LMS111_0.5"
    expected = ["best.yaml", "ranking.csv", "ranking.json", "report.html"]
    expected += [f"{r['rank']}-{r['label']}" for r in best]
    if current["rank"] not in (1, 2):
        expected.append(f"current-{current['label']}")
    assert names == sorted(expected)
    # every build is a verified fieldc build of its candidate, its area as the summary says
    for b in rows["builds"]:
        fields = json.loads((out / b["folder"] / "fields.json").read_text())
        assert fields["format"] == "fieldc.fields/1"
        label = b["label"]
        row = next(r for r in rows["ranking"] if r["label"] == label)
        assert fields["scanner"]["position"] == [row["x_m"], row["y_m"]]
        assert b["verified"] and b["mean_area_m2"] > 0
        assert b["estimate_m2"] == row["mean_area_m2"]
    assert summary["builds"] == rows["builds"]
    assert rows["candidates"] == 48 and summary["candidates"] == 48
    assert rows["feasible"] == sum(r["feasible"] for r in rows["ranking"])


def test_ranking_csv_is_the_json(searched):
    out, _ = searched
    js = json.loads((out / "ranking.json").read_text())["ranking"]
    with open(out / "ranking.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert [r["label"] for r in table] == [r["label"] for r in js]
    assert [r["rank"] for r in table] == ["" if r["rank"] is None else str(r["rank"]) for r in js]
    ranked = [r for r in js if r["rank"] is not None]
    areas = [r["mean_area_m2"] for r in ranked]
    assert areas == sorted(areas) and [r["rank"] for r in ranked] == list(range(1, len(ranked) + 1))
    assert all(r["reason"] != "ok" for r in js if r["rank"] is None)
    # no slew: the slewing columns are empty (null in the JSON)
    assert all(r["offset_m"] is None and r["slowest_speed_dps"] is None for r in js)
    assert {r["offset_m"] for r in table} == {""} == {r["slowest_speed_dps"] for r in table}


def test_best_yaml_is_the_machine_with_the_best_mount(searched):
    out, _ = searched
    best = json.loads((out / "ranking.json").read_text())["ranking"][0]
    text = (out / "best.yaml").read_text()
    m = load_machine(out / "best.yaml")
    now = current_mount(m)
    assert (now.x_m, now.y_m, now.rotation_deg, now.mirrored) == (
        best["x_m"], best["y_m"], best["rotation_deg"], best["mirrored"],
    )  # fmt: skip
    assert "# behind and above the boom foot" in text  # comments kept
    assert text.splitlines()[:2] == TINY.read_text().splitlines()[:2]


def test_report_page_maps(searched):
    out, _ = searched
    page = (out / "report.html").read_text()
    # one map per rotation x mirroring (model and resolution fixed): 4
    assert page.count("<svg") == 4
    assert "current (rank" in page or "current (" in page
    assert "the dilated arm reaches the scanner" in page
    rows = json.loads((out / "ranking.json").read_text())["ranking"]
    for r in rows:
        assert r["label"] in page  # every candidate on a map (its tooltip)


def test_not_replacing_a_folder_that_is_not_a_search(tmp_path: Path, tiny: Path):
    other = tmp_path / "precious"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    result = CliRunner().invoke(main, ["mounts", str(tiny), "-o", str(other)])
    assert result.exit_code == 1
    assert "exists and is not a fieldc mounts folder" in result.output
    assert (other / "notes.txt").read_text() == "mine"


def test_interrupted_builds_write_nothing(tmp_path: Path, tiny: Path, monkeypatch):
    out = tmp_path / "out"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(engine, "build_all", interrupted)
    with pytest.raises(KeyboardInterrupt):
        search_mounts(str(tiny), None, str(out), top=1, workers=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiny_mounts.yaml"]


def test_ctrl_c_exits_130_and_leaves_the_old_folder(tmp_path: Path, tiny: Path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "ranking.json").write_text('{"format": "fieldc.mounts/1"}')  # an earlier search
    slow = tmp_path / "slow.yaml"
    # both joints finer: about 12 s of search on an idle machine, then full builds, so the
    # SIGINT at 8 s lands in the middle of the search, however fast the machine
    text = tiny.read_text().replace("step: 20.0", "step: 0.5")
    slow.write_text(text.replace("step: 30.0", "step: 0.5"))
    proc = subprocess.Popen(
        [FIELDC, "mounts", str(slow), "--workers", "1", "-o", str(out)],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(8)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "fieldc: interrupted" in err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "slow.yaml", "tiny_mounts.yaml"]
    assert [p.name for p in out.iterdir()] == ["ranking.json"]
