"""The first run (issue 27): a fresh, non-editable install (`pip install .` into a new
venv, nothing compiled yet), then `fieldc build machines/thor.yaml` and `fieldc verify`
twice each, as subprocesses in the same run. Targets: the first build and the first
verify each at most 1.5 times the second. The install's own time is recorded beside
them (it compiles the kernels into the wheel: backend/fieldc_backend.py)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from bench_setup import REPO, load_1min, machine_path
from bench_table import TABLE
from child_usage import run_measured

INSTALL_TIMEOUT_S = 3600.0
RUN_TIMEOUT_S = 1200.0


@pytest.fixture(scope="module")
def fresh_venv(tmp_path_factory):
    """A new venv with fieldc installed from this checkout, not editable: (its fieldc
    script, the install's usage, the work folder)."""
    work = tmp_path_factory.mktemp("first-run")
    venv = work / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin" / "python"), "-m", "pip"]
    subprocess.run([*pip, "install", "--quiet", "--upgrade", "pip"], check=True)
    usage = run_measured(
        [*pip, "install", "--quiet", str(REPO)], work / "install", INSTALL_TIMEOUT_S, cwd=work
    )
    assert usage.rc == 0, usage.stderr[-3000:]
    return venv / "bin" / "fieldc", usage, work


def _note(u) -> str:
    return f"exit {u.rc}; cpu {u.cpu_s:.1f} s; {u.peak_mb:.0f} MB; {load_1min()} after"


def test_first_build_and_verify_against_the_second(fresh_venv):
    fieldc, install, work = fresh_venv
    TABLE.add("first run", "first.install.seconds", "pip install . (fresh venv, compiles the "
              "kernels into the wheel)", install.wall_s, "s", _note(install))  # fmt: skip
    thor = str(machine_path("thor"))
    runs = {}
    for k in (1, 2):  # the same command twice, in a fresh process each
        out = work / f"out{k}"
        runs["build", k] = run_measured([str(fieldc), "build", thor, "-o", str(out), "-q"],
                                        work / f"build{k}", RUN_TIMEOUT_S, cwd=work)  # fmt: skip
        assert runs["build", k].rc == 0, runs["build", k].stderr[-2000:]
    for k in (1, 2):
        runs["verify", k] = run_measured([str(fieldc), "verify", str(work / "out1"), "-q"],
                                         work / f"verify{k}", RUN_TIMEOUT_S, cwd=work)  # fmt: skip
        assert runs["verify", k].rc == 0, runs["verify", k].stderr[-2000:]
    for what in ("build", "verify"):
        first, second = runs[what, 1], runs[what, 2]
        TABLE.add("first run", f"first.{what}.first_s", f"fieldc {what} thor, first run",
                  first.wall_s, "s", _note(first))  # fmt: skip
        TABLE.add("first run", f"first.{what}.second_s", f"fieldc {what} thor, second run",
                  second.wall_s, "s", _note(second))  # fmt: skip
        TABLE.add("first run", f"first.{what}.ratio", f"fieldc {what}: first / second",
                  first.wall_s / second.wall_s, "x", "target <= 1.5")  # fmt: skip
    same = subprocess.run(["diff", "-r", str(work / "out1"), str(work / "out2"), "-x",
                           "verify.json"], capture_output=True, text=True)  # fmt: skip
    assert same.returncode == 0, same.stdout[-2000:]
