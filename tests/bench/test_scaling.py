"""4. Scaling: `fieldc build` of one machine on four grids, each about 4x the cells of the
one before (every joint's cell count times 4^(1/3)); in-process after a warm-up build,
so numba's start-up is not counted. Linear cost: time per cell roughly constant."""

from __future__ import annotations

import math
import time

import numpy as np
import yaml
from bench_setup import machine_path
from bench_table import TABLE

from fieldc.build import build_machine_file

MACHINE = "paper-3link"
SIZES = (-2, -1, 0, 1)  # powers of 4 relative to the machine's own grid


def scaled_machine(tmp_path, power: int) -> tuple:
    """A copy of MACHINE whose joints have round(n * 4^(power/3)) cells each (steps of
    range / cells): (path, cells)."""
    data = yaml.safe_load(machine_path(MACHINE).read_text())
    total = 1
    for j in data["arm"]["joints"]:
        lo, hi = j["range"]
        n = math.ceil((hi - lo) / j["step"] - 1e-9)
        n = max(1, round(n * 4 ** (power / 3)))
        j["step"] = (hi - lo) / n
        total *= n
    path = tmp_path / f"{MACHINE}-{power:+d}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path, total


def test_scaling(tmp_path):
    warm, _ = scaled_machine(tmp_path, SIZES[0])
    build_machine_file(str(warm), str(tmp_path / "warm"))
    cells, seconds = [], []
    for power in SIZES:
        path, n = scaled_machine(tmp_path, power)
        t = time.perf_counter()
        summary = build_machine_file(str(path), str(tmp_path / f"out{power}"))
        dt = time.perf_counter() - t
        assert summary.cells == n
        cells.append(n)
        seconds.append(dt)
        TABLE.add(
            "scaling",
            f"scaling.{power:+d}.seconds",
            f"{MACHINE}: {n:,} cells",
            dt,
            "s",
            f"{1e6 * dt / n:.0f} us/cell; {summary.leaves:,} proved sub-cells",
        )
    exponent = float(np.polyfit(np.log(cells), np.log(seconds), 1)[0])
    TABLE.add(
        "scaling",
        "scaling.exponent",
        "fitted exponent: time ~ cells^k",
        exponent,
        "",
        "1 = linear",
    )
    assert all(b > a for a, b in zip(cells, cells[1:], strict=False))
