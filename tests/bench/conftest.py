"""`make bench`: the tests record rows into one table, printed and written to
out/bench.json at the end of the session."""

from __future__ import annotations

import os
import platform
import subprocess

import numba
import numpy as np
import shapely
from bench_setup import REPO, load_average, max_threads
from bench_table import TABLE


def commit() -> str:
    """The commit measured, and whether fieldc/ differs from it."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "fieldc"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        return "unknown"
    return f"{head} (fieldc/ modified)" if dirty else head


def pytest_sessionstart(session) -> None:
    TABLE.context.update(
        {
            "commit": commit(),
            "cpus": os.cpu_count(),
            "numba threads": max_threads(),
            "load average at start (1, 5, 15 min)": load_average(),
            "python": platform.python_version(),
            "numpy / numba / shapely": f"{np.__version__} / {numba.__version__} / "
            f"{shapely.__version__}",
        }
    )


def pytest_terminal_summary(terminalreporter) -> None:
    if not TABLE.rows:
        return
    TABLE.context["load average at end (1, 5, 15 min)"] = load_average()
    path = REPO / "out" / "bench.json"
    TABLE.write_json(path)
    terminalreporter.write(TABLE.text())
    terminalreporter.write(f"(also written to {path})\n")
