"""CSV export: every field's polygon vertices (vertices.csv: field, vertex, x_mm, y_mm, in
the scanner frame) and the per-beam table (beams.csv: beam, device_angle_deg, then one
column of millimetres per field, 0 = no field on that beam), for tools that take points."""

from __future__ import annotations

import csv
import io

import numpy as np

VERTICES = "vertices.csv"
BEAMS = "beams.csv"


def _csv(rows: list[list]) -> bytes:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    return out.getvalue().encode()


def render_vertices(polygons: list[tuple[int, np.ndarray]]) -> bytes:
    rows: list[list] = [["field", "vertex", "x_mm", "y_mm"]]
    for k, v in polygons:
        rows += [[k, j, int(x), int(y)] for j, (x, y) in enumerate(v)]
    return _csv(rows)


def render_beams(distances_mm: np.ndarray, start_deg: float, resolution_deg: float) -> bytes:
    """distances_mm: (n_fields, n_beams) int."""
    n_fields, n_beams = distances_mm.shape
    rows: list[list] = [["beam", "device_angle_deg"] + [f"field_{k}_mm" for k in range(n_fields)]]
    for i in range(n_beams):
        angle = round(start_deg + i * resolution_deg, 6)
        rows.append([i, f"{angle:g}"] + [int(x) for x in distances_mm[:, i]])
    return _csv(rows)


def read_vertices(data: bytes) -> dict[int, np.ndarray]:
    """vertices.csv back: field index -> (n, 2) mm. Raises ValueError naming the line."""
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    if not rows or rows[0] != ["field", "vertex", "x_mm", "y_mm"]:
        raise ValueError("line 1: expected the header field,vertex,x_mm,y_mm")
    out: dict[int, list[tuple[float, float]]] = {}
    for n, row in enumerate(rows[1:], start=2):
        try:
            k, _, x, y = int(row[0]), int(row[1]), float(row[2]), float(row[3])
        except (ValueError, IndexError):
            raise ValueError(f"line {n}: expected field,vertex,x_mm,y_mm, got {row}") from None
        out.setdefault(k, []).append((x, y))
    return {k: np.array(v, dtype=np.float64) for k, v in out.items()}
