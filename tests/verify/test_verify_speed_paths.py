"""verify's fast paths against the plain routes they replace: the same numbers, bit for
bit (the proof's counts and slacks must not move when only the speed changes)."""

from __future__ import annotations

import numpy as np
import shapely

from fieldc.verify.polygons import from_closed_rings, polygons
from fieldc.verify.swept import tapered_capsules_m
from fieldc.verify.zonotope import first_order_hulls, rounded_polygons, rounded_rings


def _hulls(rng, n: int, n_pts: int, ng: int):
    pts = rng.normal(size=(n, n_pts, 2))
    joints = rng.normal(size=(n, ng + 1, 2))
    h = rng.uniform(0.0, 0.05, size=(n, ng))
    h[: n // 4] = 0.0  # every zonotope a point: hulls of coinciding or collinear corners
    pts[: n // 8, 1:] = pts[: n // 8, :1]
    return first_order_hulls(pts, joints, ng, h)


def test_ragged_polygons_are_shapelys_polygons():
    rng = np.random.default_rng(3)
    hull, count = _hulls(rng, 400, 4, 4)
    rho = rng.uniform(1e-6, 0.3, size=len(count))
    corners = rounded_polygons(hull, count, rho, 64)
    want = shapely.to_wkb(shapely.polygons(corners))
    assert (shapely.to_wkb(polygons(corners)) == want).all()
    assert (shapely.to_wkb(from_closed_rings(rounded_rings(hull, count, rho, 64))) == want).all()
    a, b = rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    ra, rb = rng.uniform(0.01, 1.0, 50), rng.uniform(0.01, 1.0, 50)
    caps = tapered_capsules_m(a, ra, b, rb)
    assert (shapely.to_wkb(polygons(caps)) == shapely.to_wkb(shapely.polygons(caps))).all()
    assert len(polygons(np.empty((0, 5, 2)))) == 0
