"""Shapely polygons from arrays of corners, built the fast way.

shapely.polygons(corners) closes each ring by repeating its first corner, makes a ring,
then copies it into a polygon: about 5 us a polygon of 100 corners. The ragged-array
route (shapely.from_ragged_array) builds the same polygons from closed rings directly,
about 1 us: the same corners in the same order, so the same geometry (tests compare
the two as WKB).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import GeometryType


def closed_rings(corners: np.ndarray) -> np.ndarray:
    """corners: (n, V, 2) -> (n, V + 1, 2), each ring closed by its first corner."""
    n, v = corners.shape[0], corners.shape[1]
    out = np.empty((n, v + 1, 2))
    out[:, :v] = corners
    out[:, v] = corners[:, 0]
    return out


def from_closed_rings(rings: np.ndarray) -> np.ndarray:
    """rings: (n, V + 1, 2) closed rings (the last corner repeats the first) -> (n,)
    shapely polygons without holes, as shapely.polygons(rings[:, :V])."""
    n, v = rings.shape[0], rings.shape[1]
    if n == 0:
        return np.empty(0, dtype=object)
    flat = np.ascontiguousarray(rings, dtype=np.float64).reshape(n * v, 2)
    ring_offsets = np.arange(0, n * v + 1, v, dtype=np.int64)
    polygon_offsets = np.arange(n + 1, dtype=np.int64)
    return shapely.from_ragged_array(GeometryType.POLYGON, flat, (ring_offsets, polygon_offsets))


def from_flat_rings(flat: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Closed rings ring i = flat[offsets[i]:offsets[i + 1]] -> (len(offsets) - 1,)
    polygons without holes."""
    n = len(offsets) - 1
    if n == 0:
        return np.empty(0, dtype=object)
    coords = np.ascontiguousarray(flat[: int(offsets[-1])], dtype=np.float64)
    return shapely.from_ragged_array(
        GeometryType.POLYGON, coords, (offsets, np.arange(n + 1, dtype=np.int64))
    )


def polygons(corners: np.ndarray) -> np.ndarray:
    """(n, V, 2) corners (not closed; trailing repeats allowed) -> (n,) polygons, the
    same as shapely.polygons(corners)."""
    return from_closed_rings(closed_rings(corners))
