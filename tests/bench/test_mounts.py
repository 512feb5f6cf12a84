"""6. `fieldc mounts` on machines/thor-mounts.yaml: candidates per second on 1 and 2
local workers (a 24-candidate part of the shipped search, no full builds), and the
estimate's error against full proved builds of 10 feasible candidates.

The rows are printed and join the session's table (bench_table.SECTIONS["mounts"])."""

from __future__ import annotations

import json

import numpy as np
from bench_setup import REPO, load_1min
from bench_table import SECTIONS, TABLE

from fieldc.mounts import engine
from fieldc.mounts.candidates import Candidate
from fieldc.mounts.evaluate import full_quality
from fieldc.mounts.run import search_mounts

MACHINE = REPO / "machines" / "thor-mounts.yaml"
PART = """mounts:
  position:
    x: [-1.3, -1.1, -0.9, -0.7]
    y: [1.4, 1.6, 1.8]
  rotation: [-100, -90]
  coarsen: 2
"""
N_FULL = 10
ROWS: list[tuple] = []


def row(key: str, label: str, value: float | None, unit: str, note: str = "") -> None:
    ROWS.append((label, value, unit, note))
    print(f"mounts  {label:<48} {value if value is not None else '-':>10} {unit:<14} {note}")
    if "mounts" in SECTIONS:
        TABLE.add("mounts", key, label, value, unit, note)


def test_mounts_candidates_per_second_and_estimate_error(tmp_path):
    search = tmp_path / "part.yaml"
    search.write_text(PART)
    results = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        r = search_mounts(str(MACHINE), str(search), str(out), top=0, workers=workers)
        results[workers] = (r, json.loads((out / "ranking.json").read_text()))
        row(
            f"mounts.rate_{workers}",
            f"candidates/s, {workers} worker{'s' if workers > 1 else ''} ({r.candidates} cand.)",
            r.candidates / r.seconds_search,
            "candidates/s",
            f"search {r.seconds_search:.1f} s, cluster start {r.seconds_start:.1f} s; "
            f"{load_1min()}",
        )
    assert results[1][1]["ranking"] == results[2][1]["ranking"]
    ratio = results[1][0].seconds_search / results[2][0].seconds_search
    row("mounts.speedup", "speed-up 2 workers / 1 worker", ratio, "x", load_1min())

    ranking = results[2][1]["ranking"]
    feasible = [r for r in ranking if r["rank"] is not None]
    assert len(feasible) >= N_FULL, len(feasible)
    # spread over the ranking: best, worst and between
    picks = [feasible[round(k * (len(feasible) - 1) / (N_FULL - 1))] for k in range(N_FULL)]
    items = [
        Candidate(i, r["x_m"], r["y_m"], r["rotation_deg"], r["mirrored"], r["model"],
                  r["resolution_deg"])
        for i, r in enumerate(picks)
    ]  # fmt: skip
    text = MACHINE.read_text()
    with engine.client(2) as c:
        futures = [c.submit(full_quality, text, str(MACHINE), it, pure=False) for it in items]
        full = np.array([f.result().mean_area_m2 for f in futures])
    est = np.array([r["mean_area_m2"] for r in picks])
    rel = est / full - 1.0
    spread = f"estimate / full - 1; range {100 * rel.min():+.1f} .. {100 * rel.max():+.1f} %"
    label = f"estimate error, mean over {N_FULL} full builds"
    row("mounts.error_mean", label, 100 * rel.mean(), "%", spread)
    row("mounts.error_max", "estimate error, largest |.|", 100 * np.abs(rel).max(), "%")
    same_order = float(np.mean(np.sign(np.diff(est)) == np.sign(np.diff(full))))
    row("mounts.order", "consecutive picks in the same order (est. vs full)", same_order, "share")
    for p, f in zip(picks, full, strict=True):
        print(f"mounts    {p['label']:<34} rank {p['rank']:>3}  est {p['mean_area_m2']:.3f}  "
              f"full {f:.3f} m2")  # fmt: skip
    assert np.all(np.isfinite(rel))
