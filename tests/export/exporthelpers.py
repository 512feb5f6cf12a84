"""Independent references for the export tests: the field's region sampled on its arcs and
sides, and its exact area."""

from __future__ import annotations

import math

import numpy as np


def region_points(distances_mm, start_deg: float, resolution_deg: float, per_beam: int = 24):
    """Points of the union of wedge sectors on its outer boundary: every beam's arc at
    radius F (per_beam + 1 angles across the wedge, ends included) and both radial sides
    (8 radii each): (n, 2) mm. A polygon containing the region contains all of them."""
    d = np.asarray(distances_mm, dtype=np.float64)
    h = math.radians(resolution_deg) / 2.0
    pts = []
    for i in np.flatnonzero(d > 0):
        theta = math.radians(start_deg + i * resolution_deg)
        ang = np.linspace(theta - h, theta + h, per_beam + 1)
        pts.append(np.stack([d[i] * np.cos(ang), d[i] * np.sin(ang)], axis=1))
        r = np.linspace(0.0, d[i], 8)
        for a in (theta - h, theta + h):
            pts.append(np.stack([r * math.cos(a), r * math.sin(a)], axis=1))
    return np.vstack(pts)


def region_area_mm2(distances_mm, resolution_deg: float) -> float:
    d = np.asarray(distances_mm, dtype=np.float64)
    return float(0.5 * math.radians(resolution_deg) * np.sum(d * d))
