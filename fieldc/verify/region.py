"""The region a field protects, as shapely geometry that is never larger than the truth.

Beam i with distance F_i protects the points x in its footprint with
|x - P| + error <= F_i: with the wedge footprint a sector of radius rho_i = F_i - error
over the plane angles within half a resolution of the beam. The sectors' arcs become
chords between points on the arc (ARC_POINTS per beam), so every polygon lies inside its
sector. A shape is covered when it lies in the *interior* of the union
(contains_properly): a point on the ray between two beams then lies within both radii,
and a point on the edge of the field of view counts as outside.

With the `ray` footprint only the points on the rays are measured, so the check is the
other way round: a shape is covered when it misses the forbidden set, the part of each
ray beyond rho_i plus everything outside the field of view.

`within` asks the same question of a region grown by a resolution d (the wedge union
buffered by d; for rays, the forbidden tails starting d farther out): the shape leaves
the region by at most d. Shapely draws curved enclosures as circumscribed polygons, so a
shape that touches a beam's edge (a beam boundary ray, where the next beam's radius may
be much smaller) can be placed exactly yet poke out of the polygon region by the
polygon's overshoot; the grown region says whether that is all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from fieldc.verify.arm import Beams

ARC_POINTS = 4  # chords per beam's arc: sagitta rho (1 - cos(res / 8)), 1e-5 m at 20 m
FAR_M = 1.0e4  # beyond any arm: the forbidden set of a ray footprint ends here
RESOLUTION_M = 0.005  # what `within` grows the regions by: shapely's resolution here


@dataclass(frozen=True)
class Regions:
    """Per field, what a covered shape must satisfy. geoms: (n_fields,) prepared shapely
    geometries; wedge: contains_properly(geom, shape) is required, else
    not intersects(geom, shape). radius_m: (n_fields, n_beams) rho_i = F_i - error, metres
    (<= 0: the beam protects nothing)."""

    geoms: np.ndarray
    wedge: bool
    radius_m: np.ndarray
    grown: np.ndarray  # (n_fields,) the same, grown by grown_m
    grown_m: float

    def copy(self) -> Regions:
        """An independent prepared copy: GEOS prepared geometries build their indexes
        lazily and must not be shared between threads."""
        geoms, grown = (shapely.from_wkb(shapely.to_wkb(g)) for g in (self.geoms, self.grown))
        shapely.prepare(geoms)
        shapely.prepare(grown)
        return Regions(geoms, self.wedge, self.radius_m, grown, self.grown_m)

    def holds(self, shapes: np.ndarray, field: np.ndarray) -> np.ndarray:
        """shapes: (n,) polygons, field: (n,) int -> (n,) bool: shape covered by its field."""
        return self._test(self.geoms[field], shapes)

    def within(self, shapes: np.ndarray, field: np.ndarray) -> np.ndarray:
        """(n,) bool: the shape leaves its field's region by at most grown_m."""
        return self._test(self.grown[field], shapes)

    def _test(self, g: np.ndarray, shapes: np.ndarray) -> np.ndarray:
        if self.wedge:
            return shapely.contains_properly(g, shapes)
        return ~shapely.intersects(g, shapes)


def make_regions(
    distances_mm: np.ndarray, beams: Beams, error_m: float, grown_m: float = RESOLUTION_M
) -> Regions:
    radius = np.asarray(distances_mm, dtype=np.float64) / 1000.0 - error_m
    if beams.wedge:
        geoms = np.array([_wedge_region(r, beams) for r in radius], dtype=object)
        grown = shapely.buffer(geoms, grown_m)
    else:
        geoms = np.array([_ray_forbidden(r, beams) for r in radius], dtype=object)
        grown = np.array(
            [_ray_forbidden(np.where(r > 0, r + grown_m, r), beams) for r in radius], dtype=object
        )
    shapely.prepare(geoms)
    shapely.prepare(grown)
    return Regions(geoms=geoms, wedge=beams.wedge, radius_m=radius, grown=grown, grown_m=grown_m)


def _wedge_region(radius_m: np.ndarray, beams: Beams):
    p = beams.position_m
    on = radius_m > 0
    polys = []
    i = 0
    n = len(radius_m)
    frac = np.arange(ARC_POINTS + 1) / ARC_POINTS - 0.5
    while i < n:
        if not on[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and on[j + 1]:
            j += 1
        units = (np.arange(i, j + 1)[:, None] + frac[None, :]).ravel()
        rho = np.repeat(radius_m[i : j + 1], ARC_POINTS + 1)
        ang = beams.plane_rad(units)
        ring = np.column_stack([p[0] + rho * np.cos(ang), p[1] + rho * np.sin(ang)])
        polys.append(shapely.Polygon(np.vstack([p[None, :], ring])))
        i = j + 1
    if not polys:
        return shapely.Polygon()
    return shapely.union_all(polys)


def _ray_forbidden(radius_m: np.ndarray, beams: Beams):
    p = beams.position_m
    n = len(radius_m)
    ang = beams.plane_rad(np.arange(n))
    d = np.column_stack([np.cos(ang), np.sin(ang)])
    start = p + np.maximum(radius_m, 0.0)[:, None] * d
    tails = shapely.multilinestrings(shapely.linestrings(np.stack([start, p + FAR_M * d], axis=1)))
    # outside the field of view: from the last ray onwards, round the back, to the first
    blind_deg = 360.0 - (n - 1) * beams.resolution_deg
    k = max(2, math.ceil(blind_deg / 5.0))
    units = (n - 1) + np.linspace(0.0, blind_deg / beams.resolution_deg, k + 1)
    a = beams.plane_rad(units)
    ring = np.column_stack([p[0] + FAR_M * np.cos(a), p[1] + FAR_M * np.sin(a)])
    blind = shapely.Polygon(np.vstack([p[None, :], ring]))
    return shapely.union_all([tails, blind])
