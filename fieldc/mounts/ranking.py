"""The ranking of a search: feasible candidates by estimated mean field area (then
largest distance, beams in use, the mount itself), infeasible ones after them in the
search's order; and its documents ranking.csv and ranking.json (same input, same bytes:
no timings). With slew, every row has the scan plane's offset and the estimate's slowest
permitted slew speed (offset_m, slowest_speed_dps: empty, or null, without slew); the
ranking stays by area."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

from fieldc.build.emit import dumps
from fieldc.mounts.evaluate import Built, Outcome

FORMAT = "fieldc.mounts/1"
COLUMNS = (
    "rank", "label", "x_m", "y_m", "offset_m", "rotation_deg", "mirrored", "model",
    "resolution_deg", "feasible", "reason", "mean_area_m2", "slowest_speed_dps", "largest_mm",
    "beams_in_use", "near_m", "flagged", "current", "pose", "message",
)  # fmt: skip


@dataclass(frozen=True)
class Row:
    rank: int | None  # 1 = smallest estimated mean field area; None = infeasible
    outcome: Outcome
    current: bool  # the machine file's own mount


def rank(outcomes: list[Outcome], current_key: tuple) -> list[Row]:
    feasible = [o for o in outcomes if o.feasibility.feasible and o.quality is not None]
    feasible.sort(
        key=lambda o: (
            o.quality.mean_area_m2,  # type: ignore[union-attr]
            o.quality.largest_mm,  # type: ignore[union-attr]
            o.quality.beams_in_use,  # type: ignore[union-attr]
            o.candidate.key,
        )
    )
    rest = [o for o in outcomes if not (o.feasibility.feasible and o.quality is not None)]
    rest.sort(key=lambda o: (o.candidate.index < 0, o.candidate.index))
    rows = [Row(k + 1, o, o.candidate.key == current_key) for k, o in enumerate(feasible)]
    rows += [Row(None, o, o.candidate.key == current_key) for o in rest]
    return rows


def row_dict(row: Row) -> dict:
    o = row.outcome
    c = o.candidate
    q = o.quality
    f = o.feasibility
    return {
        "rank": row.rank,
        "label": c.label,
        "x_m": c.x_m,
        "y_m": c.y_m,
        "offset_m": c.offset_m,
        "rotation_deg": c.rotation_deg,
        "mirrored": c.mirrored,
        "model": c.model,
        "resolution_deg": c.resolution_deg,
        "feasible": f.feasible,
        "reason": f.reason,
        "mean_area_m2": None if q is None else round(q.mean_area_m2, 6),
        "slowest_speed_dps": None if q is None else q.slowest_speed_dps,
        "largest_mm": None if q is None else q.largest_mm,
        "beams_in_use": None if q is None else q.beams_in_use,
        "near_m": round(f.near_m, 6) if f.near_m != float("inf") else None,
        "flagged": f.flagged,
        "current": row.current,
        "pose": f.pose,
        "message": f.message,
    }


def ranking_csv(rows: list[Row]) -> bytes:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(COLUMNS)
    for row in rows:
        d = row_dict(row)
        w.writerow(["" if d[k] is None else d[k] for k in COLUMNS])
    return out.getvalue().encode()


def build_dict(
    rank_of: int | None, folder: str, b: Built, estimate: float | None, speed=None
) -> dict:
    """speed: with slew, the estimate's slowest permitted slew speed (deg/s); the full
    build's is added beside it. Without slew the dict has neither."""
    full = b.quality.mean_area_m2
    out = {
        "rank": rank_of,
        "label": b.candidate.label,
        "folder": folder,
        "mean_area_m2": round(full, 6),
        "largest_mm": b.quality.largest_mm,
        "beams_in_use": b.quality.beams_in_use,
        "estimate_m2": None if estimate is None else round(estimate, 6),
        "estimate_error": None if estimate is None else round(estimate / full - 1.0, 6),
        "verified": b.verified,
        # a /2 build (several scanners, or slew) has no tightness measure: NaN, null here
        "tightness": None if math.isnan(b.tightness) else round(b.tightness, 6),
    }
    if b.quality.slowest_speed_dps is not None:
        out["slowest_speed_dps"] = b.quality.slowest_speed_dps
        out["estimate_speed_dps"] = speed
    return out


SPEED_WHAT = (
    "the slowest of the coarse cells' permitted slew speeds, as the build computes each "
    "cell's (certified, at most slew.max_speed, rounded down to 0.01 deg/s)"
)


def ranking_json(
    machine: str,
    search: str,
    coarsen: float,
    rows: list[Row],
    builds: list[dict],
    scanner: str | None = None,
) -> bytes:
    """scanner: with slew, the searched scanner's name ("" for `scanner:`); None
    without slew (the document has no scanner or speed entries then)."""
    errors = [abs(b["estimate_error"]) for b in builds if b["estimate_error"] is not None]
    current = next((row_dict(r) for r in rows if r.current), None)
    doc = {
        "format": FORMAT,
        "machine": machine,
        "search": search,
        "estimate": {
            "coarsen": coarsen,
            "what": "exact requirements of the centres and corners of a grid with every "
            "step times coarsen, grouped by the machine's clustering, at its field count",
            "largest_abs_error_of_builds": round(max(errors), 6) if errors else None,
        },
        "candidates": sum(1 for r in rows if r.outcome.candidate.index >= 0),
        "feasible": sum(1 for r in rows if r.rank is not None and r.outcome.candidate.index >= 0),
        "current": current,
        "builds": builds,
        "ranking": [row_dict(r) for r in rows],
    }
    if scanner is not None:
        doc["estimate"]["slowest_speed"] = SPEED_WHAT  # type: ignore[index]
        doc = {"format": FORMAT, "machine": machine, "scanner": scanner, **doc}
    return dumps(doc)
