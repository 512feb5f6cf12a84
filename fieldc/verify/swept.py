"""Polygons that contain everything a body sweeps over a cell, and their radial slack.

Over a cell every point p of a piece stays within delta(p) of its place at the cell's
centre (fieldc.verify.arm.motion_bound_m), and delta is at most linear along the piece,
so a piece sweeps no more than the convex hull of two disks (a tapered capsule): radius
r + delta at each end. Its boundary is an arc of each disk and the two common tangents;
the polygon here follows the tangents exactly and replaces each arc by tangent segments
whose corners lie at r / cos(half step) (circumscribed), so it contains the capsule.
Steps are at most pi / SEGMENTS.

For the decision the same capsule is taken exactly: the hull of two disks is the two disks
and the quadrilateral of the four tangent points (tangent_quads_m). The radial slack of a
polygon (polygon_slack_m) and of a disk (disk_slack_m) in a field are computed exactly;
the circumscribed polygon is what shapely checks, as a second, coarser route.

An outline link also sweeps its inside: at any pose of the cell the body lies within its
outline at the centre or within its edges' swept capsules (a point can only leave or
enter the body by crossing its boundary, which stays inside the capsules), so the outline
polygon at the centre is checked as one more shape.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.verify.arm import device_units

SEGMENTS = 64  # arc segments of a tapered capsule (its polygon has SEGMENTS + 2 corners)
FLOAT_GUARD = 1e-12  # relative and absolute (metres) outward nudge of circumscribed corners
# disk_terms' farthest points t lie within dist + rr + DISK_REACH_GUARD * (1 + dist) even as
# rounded: t = b + sqrt(disc) errs by a few ulps of dist in b and by at most the root of
# disc's rounding error (about 3e-8 dist) in the root; the guard is 30 times that
DISK_REACH_GUARD = 1e-6


def tapered_capsules_m(
    a_m: np.ndarray, ra_m: np.ndarray, b_m: np.ndarray, rb_m: np.ndarray, segments: int = SEGMENTS
) -> np.ndarray:
    """Convex polygons containing the hull of disks (a, ra) and (b, rb).

    a_m, b_m: (n, 2) metres; ra_m, rb_m: (n,) metres > 0 -> (n, segments + 2, 2)
    counter-clockwise corners (trailing repeats of the last corner pad unused slots).
    """
    n = a_m.shape[0]
    d = b_m - a_m
    length = np.hypot(d[:, 0], d[:, 1])
    beta = np.arctan2(d[:, 1], d[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        psi = np.arccos(np.clip((ra_m - rb_m) / length, -1.0, 1.0))
    nested = ~(length > np.abs(ra_m - rb_m))  # one disk inside the other (or equal centres)
    psi = np.where(nested, 0.5 * math.pi, psi)
    m_b = np.clip(np.ceil(segments * psi / math.pi), 1, segments).astype(np.int64)
    m_a = np.clip(np.ceil(segments * (math.pi - psi) / math.pi), 1, segments).astype(np.int64)
    slots = segments + 2
    k = np.arange(slots)[None, :]
    on_b = k < m_b[:, None]
    j_b = np.minimum(k, m_b[:, None] - 1) + 0.5
    j_a = np.clip(k - m_b[:, None], 0, m_a[:, None] - 1) + 0.5
    step_b = (2.0 * psi / m_b)[:, None]
    step_a = ((2.0 * math.pi - 2.0 * psi) / m_a)[:, None]
    ang = np.where(on_b, (beta - psi)[:, None] + j_b * step_b, (beta + psi)[:, None] + j_a * step_a)
    rad = np.where(
        on_b, (rb_m[:, None] / np.cos(0.5 * step_b)), ra_m[:, None] / np.cos(0.5 * step_a)
    )
    rad = rad * (1.0 + FLOAT_GUARD) + FLOAT_GUARD  # rounding never moves a corner inwards
    cx = np.where(on_b, b_m[:, None, 0], a_m[:, None, 0])
    cy = np.where(on_b, b_m[:, None, 1], a_m[:, None, 1])
    out = np.stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)], axis=-1)
    if nested.any():
        big = ra_m >= rb_m
        centre = np.where(big[:, None], a_m, b_m)[nested]
        r = np.maximum(ra_m, rb_m)[nested] / math.cos(math.pi / slots) * (1.0 + FLOAT_GUARD)
        t = 2.0 * math.pi * (np.arange(slots) + 0.5) / slots
        out[nested] = (
            centre[:, None, :] + r[:, None, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)[None]
        )
    assert out.shape == (n, slots, 2)
    return out


@nb.njit(cache=True, nogil=True)
def poly_slack_one(coords, nv, rho, px, py, geo, wedge, units, arcs) -> float:
    """Radial slack of one polygon (its first nv corners, coords (>= nv, 2)) in the
    field rho (n_beams,): min over its points x in a beam's footprint of rho_i - |x - P|
    (metres); -inf if it leaves the field of view or holds the scanner, +inf if no
    footprint meets it. units: scratch (>= nv + 1,).

    On a polygon's part in a footprint, |x - P| (convex) peaks at a corner of that part:
    a polygon corner inside, or where a bounding ray crosses an edge; so those points
    are all that is looked at.

    arcs: the polygon is the inner polygon of a rounded hull (fieldc.verify.zonotope:
    its corners in pairs on the circles of radius rho around the hull's corners, edge 2v
    the offset of hull edge v, edge 2v + 1 the chord across the next corner's arc), whose
    disks the caller takes besides. Then only the offset edges' crossings count: every
    corner lies on a disk and every chord inside one, and a disk's own terms are its
    largest distances in each footprint (its far point, or where a bounding ray leaves
    it), at least those of any of its points there. The field-of-view and winding checks
    stay as they are.
    """
    rot, mirror, start, res, centre, fov_lo, fov_hi = (
        geo[0],
        geo[1],
        geo[2],
        geo[3],
        geo[4],
        geo[5],
        geo[6],
    )
    n = rho.shape[0]
    units[0] = device_units(px, py, coords[0, 0], coords[0, 1], rot, mirror, start, res, centre)
    for k in range(nv):
        x0, y0 = coords[k, 0] - px, coords[k, 1] - py
        k1 = (k + 1) % nv
        x1, y1 = coords[k1, 0] - px, coords[k1, 1] - py
        if x0 == 0.0 and y0 == 0.0:
            return -np.inf
        turn = math.degrees(math.atan2(x0 * y1 - y0 * x1, x0 * x1 + y0 * y1))
        units[k + 1] = units[k] + mirror * turn / res
    if abs(units[nv] - units[0]) > 90.0 / res:
        return -np.inf  # the polygon winds around the scanner (or runs through it)
    slack = np.inf
    for k in range(nv):
        u = units[k]
        if u < fov_lo or u > fov_hi:
            return -np.inf
        if wedge and not arcs:
            d = math.hypot(coords[k, 0] - px, coords[k, 1] - py)
            for i in range(max(0, math.ceil(u - 0.5)), min(n - 1, math.floor(u + 0.5)) + 1):
                slack = min(slack, rho[i] - d)
    for k in range(0, nv, 2 if arcs else 1):
        k1 = (k + 1) % nv
        ax, ay = coords[k, 0] - px, coords[k, 1] - py
        ex, ey = coords[k1, 0] - coords[k, 0], coords[k1, 1] - coords[k, 1]
        lo, hi = min(units[k], units[k + 1]), max(units[k], units[k + 1])
        if wedge:
            m0, m1 = max(0, math.ceil(lo + 0.5)), min(n, math.floor(hi + 0.5))
        else:
            m0, m1 = max(0, math.ceil(lo)), min(n - 1, math.floor(hi))
        for m in range(m0, m1 + 1):
            r = 8 + 4 * m if wedge else 10 + 4 * m
            dx, dy = geo[r], geo[r + 1]
            den = dx * ey - dy * ex
            if den == 0.0:
                continue
            t = (ax * ey - ay * ex) / den
            if wedge:
                if m - 1 >= 0:
                    slack = min(slack, rho[m - 1] - t)
                if m < n:
                    slack = min(slack, rho[m] - t)
            elif 0 <= m < n:
                slack = min(slack, rho[m] - t)
    return slack


@nb.njit(cache=True, nogil=True)
def disk_slack_one(cx, cy, rr, rho, px, py, geo, wedge) -> float:
    """Radial slack of the disk (cx, cy, rr) in the field rho, exactly: on a disk the
    distance from P peaks in the centre's direction, elsewhere in a footprint only where
    its bounding rays leave the disk. -inf outside the field of view or around P."""
    dist, u, lo, hi = disk_view(cx, cy, rr, px, py, geo)
    if not dist > -np.inf:
        return -np.inf
    return disk_terms(cx, cy, rr, dist, u, lo, hi, rho, px, py, geo, wedge)


@nb.njit(cache=True, inline="always")
def disk_view(cx, cy, rr, px, py, geo):
    """How the scanner sees the disk (cx, cy, rr): its centre's distance, the centre's
    beam units u and the disk's span lo..hi in beam units; dist -inf when the disk holds
    the scanner or leaves the field of view (its slack is -inf then)."""
    rot, mirror, start, res, centre, fov_lo, fov_hi = (
        geo[0],
        geo[1],
        geo[2],
        geo[3],
        geo[4],
        geo[5],
        geo[6],
    )
    dist = math.hypot(cx - px, cy - py)
    if dist <= rr:
        return -np.inf, 0.0, 0.0, 0.0
    u = device_units(px, py, cx, cy, rot, mirror, start, res, centre)
    half = math.degrees(math.asin(rr / dist)) / res
    lo, hi = u - half, u + half
    if lo < fov_lo or hi > fov_hi:
        return -np.inf, 0.0, 0.0, 0.0
    return dist, u, lo, hi


@nb.njit(cache=True, inline="always")
def disk_beams(u, lo, hi, n_beams, wedge):
    """The beams a0..a1 (inclusive; none when a0 > a1) whose radii disk_terms reads."""
    if wedge:
        a0 = min(math.ceil(u - 0.5), math.ceil(lo + 0.5) - 1)
        a1 = max(math.floor(u + 0.5), math.floor(hi + 0.5))
    else:
        a0, a1 = math.ceil(lo), math.floor(hi)
    return max(0, a0), min(n_beams - 1, a1)


@nb.njit(cache=True, inline="always")
def disk_terms(cx, cy, rr, dist, u, lo, hi, rho, px, py, geo, wedge) -> float:
    """disk_slack_one of a disk in view (disk_view): the minimum of rho_i - t over its
    farthest points t in each footprint, every t at most dist + rr (up to rounding:
    DISK_REACH_GUARD) and every i within disk_beams."""
    n_beams = rho.shape[0]
    slack = np.inf
    if wedge:
        for i in range(max(0, math.ceil(u - 0.5)), min(n_beams - 1, math.floor(u + 0.5)) + 1):
            slack = min(slack, rho[i] - (dist + rr))
        m0, m1 = max(0, math.ceil(lo + 0.5)), min(n_beams, math.floor(hi + 0.5))
    else:
        m0, m1 = max(0, math.ceil(lo)), min(n_beams - 1, math.floor(hi))
    wx, wy = cx - px, cy - py
    for m in range(m0, m1 + 1):
        r = 8 + 4 * m if wedge else 10 + 4 * m
        dx, dy = geo[r], geo[r + 1]
        b = dx * wx + dy * wy
        disc = b * b - (wx * wx + wy * wy - rr * rr)
        if disc < 0.0:
            continue
        t = b + math.sqrt(disc)
        if wedge:
            if m - 1 >= 0:
                slack = min(slack, rho[m - 1] - t)
            if m < n_beams:
                slack = min(slack, rho[m] - t)
        elif 0 <= m < n_beams:
            slack = min(slack, rho[m] - t)
    return slack


@nb.njit(cache=True, nogil=True)
def polygon_slack_m(coords, field, radius_m, px, py, geo, wedge):
    """poly_slack_one for each polygon: coords (n, V, 2), field (n,) int, radius_m
    (n_fields, n_beams) rho; geo: fieldc.verify.arm.beam_geometry -> (n,) metres."""
    n_v = coords.shape[1]
    out = np.empty(coords.shape[0])
    units = np.empty(n_v + 1)
    for q in range(coords.shape[0]):
        out[q] = poly_slack_one(
            coords[q], n_v, radius_m[field[q]], px, py, geo, wedge, units, False
        )
    return out


@nb.njit(cache=True, nogil=True)
def disk_slack_m(centres, r, field, radius_m, px, py, geo, wedge):
    """disk_slack_one for disks centres (n, 2), radii r (n,) -> (n,) metres."""
    out = np.empty(centres.shape[0])
    for q in range(centres.shape[0]):
        out[q] = disk_slack_one(
            centres[q, 0], centres[q, 1], r[q], radius_m[field[q]], px, py, geo, wedge
        )
    return out


def tangent_quads_m(a_m, ra_m, b_m, rb_m) -> tuple[np.ndarray, np.ndarray]:
    """The quadrilateral between the outer common tangents' touching points of disks
    (a, ra) and (b, rb): (n, 4, 2); and nested (n,) bool where one disk holds the other
    (then the hull is the larger disk and the quadrilateral is meaningless)."""
    d = b_m - a_m
    length = np.hypot(d[:, 0], d[:, 1])
    nested = ~(length > np.abs(ra_m - rb_m))
    beta = np.arctan2(d[:, 1], d[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        psi = np.arccos(np.clip((ra_m - rb_m) / np.where(nested, 1.0, length), -1.0, 1.0))
    up = np.stack([np.cos(beta + psi), np.sin(beta + psi)], axis=-1)
    dn = np.stack([np.cos(beta - psi), np.sin(beta - psi)], axis=-1)
    quad = np.stack(
        [
            a_m + ra_m[:, None] * up,
            b_m + rb_m[:, None] * up,
            b_m + rb_m[:, None] * dn,
            a_m + ra_m[:, None] * dn,
        ],
        axis=1,
    )
    return quad, nested
