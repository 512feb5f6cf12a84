"""Run a command as the only child of a fresh Python process and report its wall time and
peak resident memory from the operating system (getrusage RUSAGE_CHILDREN: the largest
maxrss of the wrapper's waited-for children, here just the command)."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

WRAPPER = """
import json, resource, subprocess, sys, time
out, err, timeout, cmd = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4:]
t = time.perf_counter()
with open(out, "wb") as o, open(err, "wb") as e:
    try:
        rc = subprocess.run(cmd, stdout=o, stderr=e, timeout=timeout).returncode
        timed_out = False
    except subprocess.TimeoutExpired:
        rc, timed_out = None, True
wall = time.perf_counter() - t
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": rc, "timed_out": timed_out, "wall_s": wall,
                  "maxrss_kb": ru.ru_maxrss, "user_s": ru.ru_utime, "sys_s": ru.ru_stime}))
"""


@dataclass(frozen=True)
class Usage:
    """wall_s: the command's wall time; peak_mb: its peak RSS (MiB); cpu_s: user + system;
    rc: exit code (None when killed at the timeout); stdout, stderr: its output."""

    rc: int | None
    timed_out: bool
    wall_s: float
    peak_mb: float
    cpu_s: float
    stdout: str
    stderr: str


def fieldc_command() -> list[str]:
    script = Path(sys.executable).parent / "fieldc"
    return [str(script)] if script.exists() else [sys.executable, "-m", "fieldc.cli"]


def run_measured(cmd: list[str], work: Path, timeout_s: float = 1200.0, cwd=None) -> Usage:
    work.mkdir(parents=True, exist_ok=True)
    out, err = work / "stdout", work / "stderr"
    res = subprocess.run(
        [sys.executable, "-c", WRAPPER, str(out), str(err), str(timeout_s), *cmd],
        capture_output=True,
        text=True,
        check=True,
        cwd=cwd,
        timeout=timeout_s + 120,
    )
    d = json.loads(res.stdout)
    return Usage(
        rc=d["rc"],
        timed_out=d["timed_out"],
        wall_s=d["wall_s"],
        peak_mb=d["maxrss_kb"] / 1024.0,
        cpu_s=d["user_s"] + d["sys_s"],
        stdout=out.read_text(errors="replace"),
        stderr=err.read_text(errors="replace"),
    )
