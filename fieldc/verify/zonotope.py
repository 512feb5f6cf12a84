"""A second, much tighter enclosure of what a piece sweeps over a cell: first order plus
a remainder.

In complex notation a point at link-frame position v on link m is
p(q) = base + sum_{k<m} l_k e^{i phi_k} + v e^{i phi_m}, phi_k = q_0 + ... + q_k. With
q = c + Delta, |Delta_j| <= h_j and Phi_k = Delta_0 + ... + Delta_k:

    p(q) - p(c) = sum_j Delta_j i (p(c) - J_j(c))
                  + sum_{k<m} l_k e^{i phi_k(c)} (e^{i Phi_k} - 1 - i Phi_k)
                  + v e^{i phi_m(c)} (e^{i Phi_m} - 1 - i Phi_m).

The first sum ranges over the zonotope Z(p) = p(c) + sum_j [-h_j, h_j] g_j with
generators g_j = i (p(c) - J_j(c)); the rest is at most
e(v) = sum_{k<m} l_k f(H_k) + |v| f(H_m), H_k = h_0 + ... + h_k, with
f(H) = |e^{iH} - 1 - iH| (it grows with |Phi|). Along a piece from a to b the generators
are affine, so the piece's points sweep no more than conv(Z(a) u Z(b)) dilated by
r + max(e(a), e(b)).

That set is a convex polygon (the hull) dilated by a radius rho: exactly the union of
the disks of radius rho at the hull's corners and the polygon through the tangent points
(the offset edges), which is how its radial slack is taken; shapely gets the rounded
polygon with its arcs circumscribed.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.verify.swept import (
    DISK_REACH_GUARD,
    FLOAT_GUARD,
    disk_beams,
    disk_slack_one,
    disk_terms,
    disk_view,
    poly_slack_one,
)


def remainder_m(
    lengths_m: np.ndarray, link: int, norm_v_m: float, halves_rad: np.ndarray
) -> np.ndarray:
    """e(v) for a point |v| from its joint on link `link`: (n,) metres."""
    big_h = np.cumsum(halves_rad, axis=1)[:, : link + 1]
    f = np.hypot(1.0 - np.cos(big_h), big_h - np.sin(big_h))
    return f[:, :link] @ lengths_m[:link] + norm_v_m * f[:, link]


@nb.njit(cache=True, inline="always")
def _zonotope_into(cx, cy, joints, q, ng, h, pts, start, gx, gy, ga, order) -> int:
    """The 2 ng corners of zonotope p + sum_j [-h_j, h_j] g_j, g_j = i (p - J_j), into
    pts[start:] (gx, gy, ga, order: scratch (ng,)); returns how many were written."""
    sx, sy = cx, cy
    for j in range(ng):
        x = -(cy - joints[q, j, 1]) * h[q, j]
        y = (cx - joints[q, j, 0]) * h[q, j]
        if y < 0.0 or (y == 0.0 and x < 0.0):
            x, y = -x, -y
        gx[j], gy[j], ga[j] = x, y, math.atan2(y, x)
        sx -= x
        sy -= y
    _argsort_into(ga, ng, order)
    k = start
    x, y = sx, sy
    for t in range(ng):
        pts[k, 0], pts[k, 1] = x, y
        k += 1
        x += 2.0 * gx[order[t]]
        y += 2.0 * gy[order[t]]
    for t in range(ng):
        pts[k, 0], pts[k, 1] = x, y
        k += 1
        x -= 2.0 * gx[order[t]]
        y -= 2.0 * gy[order[t]]
    return k - start


@nb.njit(cache=True, inline="always")
def _argsort_into(keys, n, order) -> None:
    """order[:n] = np.argsort(keys[:n]) without allocating: a stable insertion sort,
    which is what numba's argsort does below 16 keys (no NaN here: atan2 of numbers)."""
    if n > 15:
        order[:n] = np.argsort(keys[:n])
        return
    for i in range(n):
        v = keys[i]
        j = i
        while j > 0 and v < keys[order[j - 1]]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i


@nb.njit(cache=True, inline="always")
def _hull_into(pts, n, out, xs, ys) -> int:
    """Convex hull (monotone chain, counter-clockwise, no repeated or collinear corners)
    of pts[:n] into out (room for n + 1; xs, ys: scratch (n,)); returns the corner count
    (1 if all coincide)."""
    for i in range(n):  # insertion sort by (x, y), the points themselves
        x, y = pts[i, 0], pts[i, 1]
        j = i
        while j > 0 and (xs[j - 1] > x or (xs[j - 1] == x and ys[j - 1] > y)):
            xs[j], ys[j] = xs[j - 1], ys[j - 1]
            j -= 1
        xs[j], ys[j] = x, y
    k = 0
    for t in range(n):
        while k >= 2 and _cross(out, k, xs[t], ys[t]) <= 0.0:
            k -= 1
        out[k, 0], out[k, 1] = xs[t], ys[t]
        k += 1
    lower = k + 1
    for t in range(n - 2, -1, -1):
        while k >= lower and _cross(out, k, xs[t], ys[t]) <= 0.0:
            k -= 1
        out[k, 0], out[k, 1] = xs[t], ys[t]
        k += 1
    k -= 1  # the last point repeats the first
    if k == 2 and out[0, 0] == out[1, 0] and out[0, 1] == out[1, 1]:
        k = 1
    return max(k, 1)


@nb.njit(cache=True, inline="always")
def _cross(out, k, x, y) -> float:
    ox, oy = out[k - 2, 0], out[k - 2, 1]
    ax, ay = out[k - 1, 0], out[k - 1, 1]
    return (ax - ox) * (y - oy) - (ay - oy) * (x - ox)


def first_order_hulls(points, joints, ng, h):
    """conv(Z(p_0) u ... u Z(p_{K-1})) per cell: points (n, K, 2) body points at the
    centre (a piece's two ends, or an outline's corners); joints (n, n_joints + 1, 2);
    ng = link + 1 generators; h (n, n_joints) radians. Returns corners
    (n, 2 ng K + 1, 2) counter-clockwise (padded by repeating the last) and counts (n,)."""
    n, n_pts = points.shape[0], points.shape[1]
    hull = np.empty((n, 2 * ng * n_pts + 1, 2))
    count = np.empty(n, dtype=np.int64)
    first_order_hulls_into(points, joints, ng, h, hull, count)
    return hull, count


@nb.njit(cache=True, nogil=True)
def first_order_hulls_into(points, joints, ng, h, hull, count) -> None:
    """first_order_hulls into hull (n, 2 ng K + 1, 2) and count (n,) (reused buffers)."""
    n, n_pts = points.shape[0], points.shape[1]
    cap = 2 * ng * n_pts + 1
    pts = np.empty((cap, 2))
    xs, ys = np.empty(cap), np.empty(cap)
    gx, gy, ga = np.empty(ng), np.empty(ng), np.empty(ng)
    order = np.empty(ng, dtype=np.int64)
    for q in range(n):
        k = 0
        for v in range(n_pts):
            k += _zonotope_into(
                points[q, v, 0], points[q, v, 1], joints, q, ng, h, pts, k, gx, gy, ga, order
            )
        c = _hull_into(pts, k, hull[q], xs, ys)
        for t in range(c, cap):
            hull[q, t, 0], hull[q, t, 1] = hull[q, c - 1, 0], hull[q, c - 1, 1]
        count[q] = c


def rounded_polygons(hull, count, rho, segments):
    """The hull dilated by rho (n,), arcs circumscribed: every arc of angle theta gets
    ceil(segments * theta / 2 pi) tangent segments with corners at rho / cos(step / 2).
    Returns (n, segments + cap, 2) corners, padded by repeating the last."""
    return rounded_rings(hull, count, rho, segments)[:, :-1]


def rounded_rings(hull, count, rho, segments):
    """rounded_polygons' corners as closed rings: (n, segments + cap + 1, 2), the last
    corner repeating the first (fieldc.verify.polygons.from_closed_rings)."""
    n, cap = hull.shape[0], hull.shape[1]
    out = np.empty((n, segments + cap + 1, 2))
    rounded_rings_into(hull, count, rho, np.arange(n), segments, out)
    return out


@nb.njit(cache=True, nogil=True)
def rounded_rings_into(hull, count, rho, rows, segments, out) -> None:
    """rounded_rings of the hulls rows (k,) into out[:k] ((>= k, segments + cap + 1, 2),
    a reused buffer): out[i] is hull rows[i] dilated by rho[rows[i]]."""
    slots = segments + hull.shape[1]
    for i in range(rows.shape[0]):
        w = _rounded_ring(hull, count, rho, rows[i], segments, slots, out[i], 0)
        for t in range(w, slots):
            out[i, t, 0], out[i, t, 1] = out[i, w - 1, 0], out[i, w - 1, 1]
        out[i, slots, 0], out[i, slots, 1] = out[i, 0, 0], out[i, 0, 1]


@nb.njit(cache=True, nogil=True)
def rounded_rings_flat(hull, count, rho, rows, segments, flat, offsets) -> None:
    """The same rings without the padding: ring i (hull rows[i]) is
    flat[offsets[i]:offsets[i + 1]], its corners and the first again; flat: a buffer of
    (>= k (segments + cap + 1), 2), offsets (k + 1,) out (shapely's ragged layout)."""
    slots = segments + hull.shape[1]
    at = 0
    for i in range(rows.shape[0]):
        offsets[i] = at
        w = _rounded_ring(hull, count, rho, rows[i], segments, slots, flat, at)
        flat[at + w, 0], flat[at + w, 1] = flat[at, 0], flat[at, 1]
        at += w + 1
    offsets[rows.shape[0]] = at


@nb.njit(cache=True, inline="always")
def _rounded_ring(hull, count, rho, q, segments, slots, out, start) -> int:
    """The corners of hull q dilated by rho[q] into out[start:]; returns how many.

    Along each corner's arc the directions turn by one step each: (cos, sin) of the
    first is taken once and rotated by the step (cos, sin of the step, once per arc)
    instead of a sine and cosine per corner. Over at most `segments` steps that drifts
    by about 1e-14 (radians, and relatively in length), far inside FLOAT_GUARD's 1e-12
    outward nudge, so every corner still lies outside the arc it circumscribes (tested
    against the directions taken one by one). Each edge's outward normal angle is taken
    once (it ends one corner's arc and starts the next one's)."""
    two_pi = 2.0 * math.pi
    k = count[q]
    if k == 1:
        r = rho[q] / math.cos(math.pi / slots) * (1.0 + FLOAT_GUARD) + FLOAT_GUARD
        for t in range(slots):
            a = two_pi * (t + 0.5) / slots
            out[start + t, 0] = hull[q, 0, 0] + r * math.cos(a)
            out[start + t, 1] = hull[q, 0, 1] + r * math.sin(a)
        return slots
    w = start
    # outward normals of the edges into and out of corner v (counter-clockwise)
    a1 = math.atan2(-(hull[q, 0, 0] - hull[q, k - 1, 0]), hull[q, 0, 1] - hull[q, k - 1, 1])
    for v in range(k):
        nxt = (v + 1) % k
        a0 = a1
        a1 = math.atan2(-(hull[q, nxt, 0] - hull[q, v, 0]), hull[q, nxt, 1] - hull[q, v, 1])
        theta = (a1 - a0) % two_pi
        m = max(1, math.ceil(segments * theta / two_pi))
        step = theta / m
        r = rho[q] / math.cos(0.5 * step) * (1.0 + FLOAT_GUARD) + FLOAT_GUARD
        a = a0 + 0.5 * step
        c, s = math.cos(a), math.sin(a)
        dc, ds = math.cos(step), math.sin(step)
        for _ in range(m):
            out[w, 0] = hull[q, v, 0] + r * c
            out[w, 1] = hull[q, v, 1] + r * s
            c, s = c * dc - s * ds, s * dc + c * ds
            w += 1
    return w - start


@nb.njit(cache=True, nogil=True)
def rounded_slack_m(hull, count, rho, field, radius_m, px, py, geo, wedge):
    """Exact radial slack of each hull dilated by rho: (n,) metres. The dilated hull is
    its corners' disks and the inner polygon through the tangent points; of that polygon
    only the offset edges are looked at (poly_slack_one with arcs: its corners and
    chords lie in the disks)."""
    n, cap = hull.shape[0], hull.shape[1]
    out = np.empty(n)
    ring = np.empty((2 * cap, 2))
    units = np.empty(2 * cap + 1)
    for q in range(n):
        k = count[q]
        f = radius_m[field[q]]
        s = np.inf
        for v in range(k):
            s = min(s, disk_slack_one(hull[q, v, 0], hull[q, v, 1], rho[q], f, px, py, geo, wedge))
        if k >= 2 and s > -np.inf:
            w = 0
            for v in range(k):
                nxt = (v + 1) % k
                ex, ey = hull[q, nxt, 0] - hull[q, v, 0], hull[q, nxt, 1] - hull[q, v, 1]
                ln = math.hypot(ex, ey)
                nx, ny = ey / ln * rho[q], -ex / ln * rho[q]
                ring[w, 0], ring[w, 1] = hull[q, v, 0] + nx, hull[q, v, 1] + ny
                ring[w + 1, 0], ring[w + 1, 1] = hull[q, nxt, 0] + nx, hull[q, nxt, 1] + ny
                w += 2
            s = min(s, poly_slack_one(ring, w, f, px, py, geo, wedge, units, True))
        out[q] = s
    return out


def range_min_table(radius_m: np.ndarray) -> np.ndarray:
    """Per field the smallest radius of every run of beams (a sparse table): radius_m
    (n_fields, n_beams) -> (n_fields, levels, n_beams), [f, l, i] = min of beams
    i .. i + 2**l - 1 (clipped at the last beam)."""
    n_fields, n_beams = radius_m.shape
    levels = max(1, int(n_beams).bit_length())
    out = np.empty((n_fields, levels, n_beams))
    out[:, 0] = radius_m
    for lv in range(1, levels):
        w = 1 << (lv - 1)
        out[:, lv] = out[:, lv - 1]
        out[:, lv, : n_beams - w] = np.minimum(out[:, lv - 1, : n_beams - w], out[:, lv - 1, w:])
    return out


@nb.njit(cache=True, inline="always")
def _range_min(table, f, a, b) -> float:
    """min of field f's radii over beams a..b (a <= b), from range_min_table."""
    lv = 0
    while (2 << lv) <= b - a + 1:
        lv += 1
    return min(table[f, lv, a], table[f, lv, b - (1 << lv) + 1])


@nb.njit(cache=True, nogil=True)
def rounded_slack_bounded_m(hull, count, rho, field, radius_m, px, py, geo, wedge, table, dview):
    """rounded_slack_m, the same numbers with less work: every term a disk contributes
    is rho_i - t with t <= dist + rho + DISK_REACH_GUARD (1 + dist) and i among its beams
    (fieldc.verify.swept.disk_beams), so it is at least that disk's bound, the smallest
    radius there (table: range_min_table(radius_m)) minus that reach. A disk whose bound
    exceeds the slack found so far cannot lower it and its terms are not taken; the
    disks go in corner order, after the offset edges. A disk that holds the
    scanner or leaves the view makes the slack -inf, as there. dview: scratch
    (>= cap, 5)."""
    n = hull.shape[0]
    cap = hull.shape[1]
    out = np.empty(n)
    ring = np.empty((2 * cap, 2))
    units = np.empty(2 * cap + 1)
    n_beams = radius_m.shape[1]
    for q in range(n):
        k = count[q]
        fq = field[q]
        f = radius_m[fq]
        rq = rho[q]
        s = np.inf
        for v in range(k):
            dist, u, lo, hi = disk_view(hull[q, v, 0], hull[q, v, 1], rq, px, py, geo)
            if not dist > -np.inf:
                s = -np.inf
                break
            a0, a1 = disk_beams(u, lo, hi, n_beams, wedge)
            bound = np.inf
            if a0 <= a1:
                reach = dist + rq + DISK_REACH_GUARD * (1.0 + dist)
                bound = _range_min(table, fq, a0, a1) - reach
            dview[v, 0], dview[v, 1], dview[v, 2], dview[v, 3] = dist, u, lo, hi
            dview[v, 4] = bound
        if s > -np.inf:
            if k >= 2:
                w = 0
                for v in range(k):
                    nxt = (v + 1) % k
                    ex, ey = hull[q, nxt, 0] - hull[q, v, 0], hull[q, nxt, 1] - hull[q, v, 1]
                    ln = math.hypot(ex, ey)
                    nx, ny = ey / ln * rq, -ex / ln * rq
                    ring[w, 0], ring[w, 1] = hull[q, v, 0] + nx, hull[q, v, 1] + ny
                    ring[w + 1, 0], ring[w + 1, 1] = hull[q, nxt, 0] + nx, hull[q, nxt, 1] + ny
                    w += 2
                s = min(s, poly_slack_one(ring, w, f, px, py, geo, wedge, units, True))
            for v in range(k):
                if dview[v, 4] <= s:
                    s = min(
                        s,
                        disk_terms(
                            hull[q, v, 0],
                            hull[q, v, 1],
                            rq,
                            dview[v, 0],
                            dview[v, 1],
                            dview[v, 2],
                            dview[v, 3],
                            f,
                            px,
                            py,
                            geo,
                            wedge,
                        ),
                    )
        out[q] = s
    return out
