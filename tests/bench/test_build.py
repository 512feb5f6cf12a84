"""3. `fieldc build machines/thor.yaml` and `fieldc verify` on its folder, as subprocesses:
wall time and peak memory from the operating system."""

from __future__ import annotations

import json
import subprocess

import pytest
from bench_setup import REPO, load_1min, machine_path
from bench_table import TABLE
from child_usage import fieldc_command, run_measured

TIMEOUT_S = 1200.0


@pytest.fixture(scope="module")
def thor_build(tmp_path_factory):
    work = tmp_path_factory.mktemp("thor")
    out = work / "out"
    usage = run_measured(
        [*fieldc_command(), "build", str(machine_path("thor")), "-o", str(out), "--json"],
        work / "build",
        TIMEOUT_S,
        cwd=REPO,
    )
    return usage, out


def note_of(usage) -> str:
    if usage.timed_out:
        return f"killed at the {TIMEOUT_S:.0f} s timeout"
    return f"exit {usage.rc}; cpu {usage.cpu_s:.1f} s; {load_1min()} after"


def test_build_thor(thor_build):
    usage, out = thor_build
    note = note_of(usage)
    if usage.rc == 0:
        summary = json.loads(usage.stdout)
        note += (
            f"; {summary['cells']:,} cells, {summary['leaves']:,} proved sub-cells, "
            f"tolerance reached {1000 * summary['tolerance_reached_m']:.1f} mm"
        )
    TABLE.add(
        "build",
        "build.thor.seconds",
        "fieldc build thor (tol 0.02 m): wall",
        None if usage.timed_out else usage.wall_s,
        "s",
        note,
    )
    TABLE.add("build", "build.thor.peak_mb", "fieldc build thor: peak RSS", usage.peak_mb, "MB")
    assert not usage.timed_out, usage.stderr[-2000:]
    assert usage.rc == 0, usage.stderr[-2000:]
    assert (out / "fields.json").exists()


def verify_exists() -> bool:
    res = subprocess.run(
        [*fieldc_command(), "verify", "--help"], capture_output=True, text=True, timeout=120
    )
    return res.returncode == 0


def test_verify_thor(thor_build, tmp_path):
    usage, out = thor_build
    if not verify_exists():
        TABLE.add(
            "build",
            "verify.thor.seconds",
            "fieldc verify thor: wall",
            None,
            "s",
            "skipped: `fieldc verify` does not exist yet",
        )
        pytest.skip("`fieldc verify` does not exist yet")
    if usage.rc != 0:
        TABLE.add(
            "build",
            "verify.thor.seconds",
            "fieldc verify thor: wall",
            None,
            "s",
            "skipped: the build failed",
        )
        pytest.skip("the thor build failed")
    v = run_measured([*fieldc_command(), "verify", str(out)], tmp_path, TIMEOUT_S, cwd=REPO)
    TABLE.add(
        "build",
        "verify.thor.seconds",
        "fieldc verify thor: wall",
        None if v.timed_out else v.wall_s,
        "s",
        note_of(v),
    )
    TABLE.add("build", "verify.thor.peak_mb", "fieldc verify thor: peak RSS", v.peak_mb, "MB")
    assert not v.timed_out
    assert v.rc == 0, v.stderr[-2000:]
