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

SEGMENTS = 64  # arc segments of a tapered capsule (its polygon has SEGMENTS + 2 corners)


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
    cx = np.where(on_b, b_m[:, None, 0], a_m[:, None, 0])
    cy = np.where(on_b, b_m[:, None, 1], a_m[:, None, 1])
    out = np.stack([cx + rad * np.cos(ang), cy + rad * np.sin(ang)], axis=-1)
    if nested.any():
        big = ra_m >= rb_m
        centre = np.where(big[:, None], a_m, b_m)[nested]
        r = np.maximum(ra_m, rb_m)[nested] / math.cos(math.pi / slots)
        t = 2.0 * math.pi * (np.arange(slots) + 0.5) / slots
        out[nested] = (
            centre[:, None, :] + r[:, None, None] * np.stack([np.cos(t), np.sin(t)], axis=-1)[None]
        )
    assert out.shape == (n, slots, 2)
    return out


@nb.njit(cache=True, inline="always")
def _units(px, py, x, y, rot, mirror, start, res, centre) -> float:
    plane = math.degrees(math.atan2(y - py, x - px))
    device = mirror * (plane - rot)
    device = (device - centre + 180.0) % 360.0 - 180.0 + centre
    return (device - start) / res


@nb.njit(cache=True, nogil=True)
def polygon_slack_m(coords, field, radius_m, px, py, geo, wedge):
    """Radial slack of each polygon in its field: min over the polygon's points x in a
    beam's footprint of rho_i - |x - P| (metres; -inf if it leaves the field of view or
    holds the scanner, +inf if no footprint meets it).

    coords: (n, V, 2) corners; field: (n,) int; radius_m: (n_fields, n_beams) rho;
    geo: rot, mirror, start, res, centre (degrees), fov_lo, fov_hi (beam units).

    On a convex polygon's part in a footprint, |x - P| peaks at a corner of that part: a
    polygon corner inside, or where a bounding ray crosses an edge; so those points are
    all that is looked at.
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
    n_poly, n_v = coords.shape[0], coords.shape[1]
    n = radius_m.shape[1]
    out = np.empty(n_poly)
    units = np.empty(n_v + 1)
    for q in range(n_poly):
        rho = radius_m[field[q]]
        slack = np.inf
        units[0] = _units(px, py, coords[q, 0, 0], coords[q, 0, 1], rot, mirror, start, res, centre)
        inside = False
        for k in range(n_v):
            x0, y0 = coords[q, k, 0] - px, coords[q, k, 1] - py
            k1 = (k + 1) % n_v
            x1, y1 = coords[q, k1, 0] - px, coords[q, k1, 1] - py
            if x0 == 0.0 and y0 == 0.0:
                inside = True
            turn = math.degrees(math.atan2(x0 * y1 - y0 * x1, x0 * x1 + y0 * y1))
            units[k + 1] = units[k] + mirror * turn / res
        if inside or abs(units[n_v] - units[0]) > 180.0 / res:
            out[q] = -np.inf
            continue
        for k in range(n_v):
            u = units[k]
            if u < fov_lo or u > fov_hi:
                slack = -np.inf
                break
            if wedge:
                d = math.hypot(coords[q, k, 0] - px, coords[q, k, 1] - py)
                for i in range(max(0, math.ceil(u - 0.5)), min(n - 1, math.floor(u + 0.5)) + 1):
                    slack = min(slack, rho[i] - d)
        if slack == -np.inf:
            out[q] = slack
            continue
        for k in range(n_v):
            k1 = (k + 1) % n_v
            ax, ay = coords[q, k, 0] - px, coords[q, k, 1] - py
            ex, ey = coords[q, k1, 0] - coords[q, k, 0], coords[q, k1, 1] - coords[q, k, 1]
            lo, hi = min(units[k], units[k + 1]), max(units[k], units[k + 1])
            if wedge:
                m0, m1 = math.ceil(lo + 0.5), math.floor(hi + 0.5)
            else:
                m0, m1 = math.ceil(lo), math.floor(hi)
            for m in range(m0, m1 + 1):
                u = m - 0.5 if wedge else float(m)
                ang = math.radians(rot + mirror * (start + u * res))
                dx, dy = math.cos(ang), math.sin(ang)
                den = dx * ey - dy * ex
                if den == 0.0:
                    continue
                t = (ax * ey - ay * ex) / den
                if wedge:
                    for i in (m - 1, m):
                        if 0 <= i < n:
                            slack = min(slack, rho[i] - t)
                elif 0 <= m < n:
                    slack = min(slack, rho[m] - t)
        out[q] = slack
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


@nb.njit(cache=True, nogil=True)
def disk_slack_m(centres, r, field, radius_m, px, py, geo, wedge):
    """Radial slack of disks (centres (n, 2), radii r (n,)) in their fields, exactly:
    on a disk the distance from P peaks in the centre's direction, elsewhere in a
    footprint only where its bounding rays leave the disk. -inf outside the field of
    view or around the scanner."""
    rot, mirror, start, res, centre, fov_lo, fov_hi = (
        geo[0],
        geo[1],
        geo[2],
        geo[3],
        geo[4],
        geo[5],
        geo[6],
    )
    n_beams = radius_m.shape[1]
    out = np.empty(centres.shape[0])
    for q in range(centres.shape[0]):
        rho = radius_m[field[q]]
        cx, cy, rr = centres[q, 0], centres[q, 1], r[q]
        dist = math.hypot(cx - px, cy - py)
        if dist <= rr:
            out[q] = -np.inf
            continue
        u = _units(px, py, cx, cy, rot, mirror, start, res, centre)
        half = math.degrees(math.asin(rr / dist)) / res
        lo, hi = u - half, u + half
        if lo < fov_lo or hi > fov_hi:
            out[q] = -np.inf
            continue
        slack = np.inf
        if wedge:
            for i in range(max(0, math.ceil(u - 0.5)), min(n_beams - 1, math.floor(u + 0.5)) + 1):
                slack = min(slack, rho[i] - (dist + rr))
            m0, m1 = math.ceil(lo + 0.5), math.floor(hi + 0.5)
        else:
            m0, m1 = math.ceil(lo), math.floor(hi)
        for m in range(m0, m1 + 1):
            uu = m - 0.5 if wedge else float(m)
            ang = math.radians(rot + mirror * (start + uu * res))
            dx, dy = math.cos(ang), math.sin(ang)
            wx, wy = cx - px, cy - py
            b = dx * wx + dy * wy
            disc = b * b - (wx * wx + wy * wy - rr * rr)
            if disc < 0.0:
                continue
            t = b + math.sqrt(disc)
            if wedge:
                for i in (m - 1, m):
                    if 0 <= i < n_beams:
                        slack = min(slack, rho[i] - t)
            elif 0 <= m < n_beams:
                slack = min(slack, rho[m] - t)
        out[q] = slack
    return out
