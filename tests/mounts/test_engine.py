"""The Dask engine: the same ranking on 1 and 2 local worker processes, on an external
cluster of `dask scheduler` + `dask worker` subprocesses, and after a worker is killed
mid-search; a cluster that loses every worker fails clearly and writes nothing."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from clusterhelpers import SubprocessCluster, wait_until
from mountshelpers import TINY

from fieldc.errors import DeviceError
from fieldc.machine import load_machine
from fieldc.mounts import engine
from fieldc.mounts.candidates import candidates, current_mount
from fieldc.mounts.evaluate import evaluate_candidate
from fieldc.mounts.ranking import rank, row_dict
from fieldc.mounts.run import search_mounts

FIELDC = str(Path(sys.executable).parent / "fieldc")


def ranking(folder: Path) -> list:
    return json.loads((folder / "ranking.json").read_text())["ranking"]


def leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The search of the tiny machine on one local worker process."""
    folder = tmp_path_factory.mktemp("reference")
    machine = folder / "tiny_mounts.yaml"
    shutil.copy(TINY, machine)
    out = folder / "one"
    assert search_mounts(str(machine), None, str(out), top=0, workers=1).workers == 1
    return out


def same_file(reference: Path) -> Path:
    """The reference's machine file: messages name it, so same file, same bytes."""
    return reference.parent / "tiny_mounts.yaml"


def test_two_local_workers_rank_as_one(tmp_path: Path, reference: Path):
    out = tmp_path / "two"
    result = search_mounts(str(same_file(reference)), None, str(out), top=0, workers=2)
    assert result.workers == 2
    rows = ranking(out)
    assert rows == ranking(reference)
    assert (out / "ranking.json").read_bytes() == (reference / "ranking.json").read_bytes()
    assert (out / "ranking.csv").read_bytes() == (reference / "ranking.csv").read_bytes()
    # a ranking with something to rank: feasible and infeasible mounts, distinct areas
    feasible = [r for r in rows if r["feasible"]]
    assert 0 < len(feasible) < len(rows)
    assert len({r["mean_area_m2"] for r in feasible}) > 1


@pytest.fixture
def cluster(tmp_path: Path):
    logs = tmp_path / "logs"
    logs.mkdir()
    c = SubprocessCluster(logs)
    yield c
    codes = c.close()
    # shut down cleanly: every process ends on SIGTERM by itself
    assert all(code in (0, -15, 143) for code in codes.values()), codes


def test_external_scheduler_ranks_as_local(tmp_path: Path, reference: Path, cluster):
    cluster.add_worker("w1")
    cluster.wait_for_workers(1)
    out = tmp_path / "remote"
    # workers get the machine as text: they run in another folder, without the file
    proc = subprocess.run(
        [FIELDC, "mounts", str(same_file(reference)), "--scheduler", cluster.address,
         "--top", "0", "-o", str(out), "--json"],
        capture_output=True, text=True, timeout=300, cwd="/",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["workers"] == 1
    assert ranking(out) == ranking(reference)


def slow_machine(tiny: Path) -> Path:
    """The tiny machine with finer steps: a candidate takes long enough to be killed."""
    text = tiny.read_text().replace("step: 20.0", "step: 4.0").replace("step: 30.0", "step: 6.0")
    path = tiny.parent / "slow.yaml"
    path.write_text(text.replace("name: tiny_mounts", "name: slow"))
    return path


def test_killed_worker_search_still_finishes(tiny: Path, cluster):
    from distributed import Client

    machine = slow_machine(tiny)
    cluster.add_worker("w1")
    cluster.add_worker("w2")
    cluster.wait_for_workers(2)
    out = tiny.parent / "killed"
    done: dict = {}

    def run():
        try:
            done["result"] = search_mounts(str(machine), None, str(out), top=0,
                                           scheduler=cluster.address)  # fmt: skip
        except BaseException as exc:
            done["error"] = exc

    with Client(cluster.address) as c:
        thread = threading.Thread(target=run)
        thread.start()

        def w1_busy() -> bool:
            info = c.scheduler_info(n_workers=-1)["workers"]
            w1 = [a for a, w in info.items() if w.get("name") == "w1"]
            return bool(w1) and any(str(k).startswith("mount-") for k in c.processing()[w1[0]])

        wait_until(w1_busy, timeout_s=120)
        cluster.kill("w1")
        thread.join(timeout=600)
    assert "error" not in done, done.get("error")
    rows = ranking(out)
    assert all(r["reason"] != "error" for r in rows), [r for r in rows if r["reason"] == "error"]
    # the same ranking as the candidates evaluated here, one by one
    assert rows == in_process_ranking(machine)


def in_process_ranking(path: Path) -> list[dict]:
    from fieldc.mounts.space import load_search

    m = load_machine(path)
    space, _ = load_search(str(path), None)
    items = candidates(space, m)
    text = path.read_text()
    outcomes = [evaluate_candidate(text, str(path), c, space.coarsen) for c in items]
    return [row_dict(r) for r in rank(outcomes, current_mount(m).key)]


def test_cluster_without_workers_fails_clearly(tiny: Path, cluster, monkeypatch):
    monkeypatch.setattr(engine, "NO_WORKERS_S", 2.0)
    cluster.add_worker("w1")
    cluster.wait_for_workers(1)
    cluster.kill("w1")  # every worker gone
    out = tiny.parent / "none"
    with pytest.raises(DeviceError, match="no worker for 2 s"):
        search_mounts(str(tiny), None, str(out), top=0, scheduler=cluster.address)
    assert not out.exists()
    assert leftovers(tiny.parent) == []


def test_unreachable_scheduler_exits_4(tiny: Path):
    from clusterhelpers import free_port

    proc = subprocess.run(
        [FIELDC, "mounts", str(tiny), "--scheduler", f"tcp://127.0.0.1:{free_port()}"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 4, proc.stderr
    assert "cannot reach the dask scheduler" in proc.stderr
    assert "Traceback" not in proc.stderr
