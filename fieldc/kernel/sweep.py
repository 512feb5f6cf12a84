"""The second bound on a piece's swept region over a cell: a first-order (zonotope) hull.

For a point X of link m, over the cell's box |q_j - c_j| <= h_j,

    X(q) = X(c) + sum_j (q_j - c_j) R90 (X(c) - J_j(c)) + e,   |e| <= sum_k |w_k| H_k^2 / 2

where w_k is link k's vector towards X (length_k for k < m, |v| for k = m) and
H_k = h_0 + ... + h_k: each link turns by dphi_k with |dphi_k| <= H_k, and
|R(d) w - w - d R90 w| <= |w| d^2 / 2. So X(q) lies in the zonotope
X(c) + sum_j [-h_j, h_j] g_j dilated by the remainder. A piece A-B of a rigid link is a
segment at every pose, so its swept set dilated by its base radius lies in
conv(Z_A u Z_B) dilated by r = base + max(e_A, e_B): a convex polygon with rounded
corners. Unlike the tapered capsule (an isotropic bound), it is thin across the
directions the arm cannot move in, and its excess over the true sweep is second order.

The envelope kernel takes, per piece and beam, the smaller of the two bounds.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.kernel.capsule import FAR_SLACK, NONE, disk_far, segment_hit
from fieldc.kernel.footprint import beam_of_angle, beam_range, device_span, in_view, wrap

MAX_HULL = 64  # vertices of the hull of two zonotopes with up to 15 generators each


@nb.njit(cache=True, inline="always")
def _cross(ox, oy, ax, ay, bx, by) -> float:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@nb.njit(cache=True)
def zonotope_hull(ax, ay, bx, by, na, nb_, m, jx, jy, h, lengths, sc, hx, hy):
    """Hull vertices (counter-clockwise) of the first-order sweep of the piece A-B of
    link m into hx, hy; returns (count, remainder radius). na, nb_: |v| of A and B in the
    link frame; h: (n_joints,) half-widths, radians; sc: (5, >= 4 (m+1)) scratch."""
    n = m + 1
    px_, py_, gx, gy, ga = sc[0], sc[1], sc[2], sc[3], sc[4]
    # remainder: sum_k |w_k| H_k^2 / 2, for A and B
    hk = 0.0
    rest = 0.0
    for k in range(m):
        hk += h[k]
        rest += lengths[k] * hk * hk * 0.5
    hk += h[m]
    ea = rest + na * hk * hk * 0.5
    eb = rest + nb_ * hk * hk * 0.5
    count = 0
    for e in range(2):
        x = ax if e == 0 else bx
        y = ay if e == 0 else by
        # generators, flipped into the upper half plane, sorted by angle (insertion sort)
        for j in range(n):
            u = -h[j] * (y - jy[j])
            w = h[j] * (x - jx[j])
            if w < 0.0 or (w == 0.0 and u < 0.0):
                u, w = -u, -w
            k = j
            a = math.atan2(w, u)
            while k > 0 and ga[k - 1] > a:
                gx[k], gy[k], ga[k] = gx[k - 1], gy[k - 1], ga[k - 1]
                k -= 1
            gx[k], gy[k], ga[k] = u, w, a
        sx, sy = 0.0, 0.0
        for j in range(n):
            sx += gx[j]
            sy += gy[j]
        vx, vy = x - sx, y - sy
        for j in range(n):
            px_[count], py_[count] = vx, vy
            count += 1
            vx += 2.0 * gx[j]
            vy += 2.0 * gy[j]
        for j in range(n):
            px_[count], py_[count] = vx, vy
            count += 1
            vx -= 2.0 * gx[j]
            vy -= 2.0 * gy[j]
    k = _chain(px_, py_, count, hx, hy)
    return k, max(ea, eb)


@nb.njit(cache=True, inline="always")
def _offset_edge(hx, hy, nh, k, r):
    """Edge k -> k + 1 of a counter-clockwise hull, offset outwards by r: (whether there
    is one (not for a single point or a degenerate edge), start x, start y, ex, ey)."""
    if nh < 2:
        return False, 0.0, 0.0, 0.0, 0.0
    k1 = k + 1 if k + 1 < nh else 0
    ex, ey = hx[k1] - hx[k], hy[k1] - hy[k]
    ln = math.hypot(ex, ey)
    if ln == 0.0:
        return False, 0.0, 0.0, 0.0, 0.0
    nx, ny = ey / ln * r, -ex / ln * r  # outward for a counter-clockwise hull
    return True, hx[k] + nx, hy[k] + ny, ex, ey


@nb.njit(cache=True, inline="always")
def hull_ray_far(px, py, ux, uy, hx, hy, nh, r) -> float:
    """Far intersection distance of the ray P + t u (t >= 0) with the hull dilated by r
    (disks at the vertices, edges offset outwards); -1 if it misses. The definition:
    hull_beams_into takes the same values from _hull_table (tested bit for bit)."""
    best = NONE
    for k in range(nh):
        best = max(best, disk_far(px, py, ux, uy, hx[k], hy[k], r))
        edge, q0x, q0y, ex, ey = _offset_edge(hx, hy, nh, k, r)
        if edge:
            best = max(best, segment_hit(px, py, ux, uy, q0x, q0y, ex, ey))
    return best


@nb.njit(cache=True)
def hull_far_bound(px, py, hx, hy, nh, r) -> float:
    """An upper bound of every per-beam value hull_beams_into computes for the hull (hx,
    hy)[:nh] dilated by r, rounding included; inf where none is proved. Exactly, its
    farthest point from P is a vertex disk's, max |v - P| + r; in floats as
    capsule.far_bound argues for a capsule's disks and tangent segments (FAR_SLACK), the
    offset edges as _hull_table computes them: no bound where P lies near an edge's
    line."""
    top = 0.0
    for k in range(nh):
        top = max(top, math.hypot(hx[k] - px, hy[k] - py))
        edge, q0x, q0y, ex, ey = _offset_edge(hx, hy, nh, k, r)
        if not edge:
            continue
        dx, dy = q0x - px, q0y - py
        cr = dx * ey - dy * ex
        ee = ex * ex + ey * ey
        if not (cr * cr >= 2e-12 * ee * (dx * dx + dy * dy + ee) and ee >= 1e-100):
            return np.inf
    return (top + r) * (1.0 + FAR_SLACK)


@nb.njit(cache=True, inline="always")
def _within(dx, dy, r, rr) -> bool:
    """math.hypot(dx, dy) <= r, the root taken only where the square does not decide:
    rr = r^2 (1 + 1e-9) exceeds the square of every (dx, dy) that passes, by far more
    than rounding (or inf: always the root)."""
    return dx * dx + dy * dy <= rr and math.hypot(dx, dy) <= r


@nb.njit(cache=True)
def hull_contains(px, py, hx, hy, nh, r) -> bool:
    """Is P inside the hull dilated by r?"""
    if nh >= 3:
        inside = True
        for k in range(nh):
            k1 = k + 1 if k + 1 < nh else 0
            if _cross(hx[k], hy[k], hx[k1], hy[k1], px, py) < 0.0:
                inside = False
                break
        if inside:
            return True
    rr = r * r * (1.0 + 1e-9) if 1e-100 <= r <= 1e100 else np.inf
    for k in range(nh):
        if _within(hx[k] - px, hy[k] - py, r, rr):
            return True
        k1 = k + 1 if k + 1 < nh else 0
        sx, sy = hx[k1] - hx[k], hy[k1] - hy[k]
        ll = sx * sx + sy * sy
        if ll > 0.0:
            t = min(1.0, max(0.0, ((px - hx[k]) * sx + (py - hy[k]) * sy) / ll))
            if _within(hx[k] + t * sx - px, hy[k] + t * sy - py, r, rr):
                return True
    return False


@nb.njit(cache=True)
def hull_span(hx, hy, nh, r, geo, dk, ak):
    """Device-angle interval of the dilated hull seen from P (P outside it); each
    vertex's distance from P and plane angle seen from it (math.hypot, math.atan2) into
    dk, ak (hull_beams_into takes them)."""
    px, py = geo[0], geo[1]
    for k in range(nh):
        dk[k] = math.hypot(hx[k] - px, hy[k] - py)
        ak[k] = math.atan2(hy[k] - py, hx[k] - px)
    a0 = ak[0]
    lo, hi = 0.0, 0.0
    for k in range(nh):
        bk = math.asin(min(1.0, r / dk[k]))
        rel = wrap(ak[k] - a0)
        if k == 0 or rel - bk < lo:
            lo = rel - bk
        if k == 0 or rel + bk > hi:
            hi = rel + bk
    return device_span(a0, lo, hi, geo)


@nb.njit(cache=True)
def hull_beams_into(hx, hy, nh, r, dk, ak, i0, i1, geo, ub, uc, cand, out, tab, buf, bound):
    """out[i] = the dilated hull's largest distance from P within beam i's footprint for
    i0 <= i <= i1 (NONE where it misses), except where bound < buf[i] ((n_beams,)):
    those beams keep their value (pass bound = inf for all). dk, ak: as hull_span gives
    them. cand: (n_beams,) all NONE on entry and exit.
    Per ray as hull_ray_far, with the terms of every vertex disk and offset edge that do
    not depend on the ray computed once into tab ((8, >= nh) scratch)."""
    px, py = geo[0], geo[1]
    _hull_table(px, py, hx, hy, nh, r, tab)
    if geo[7]:
        for k in range(nh):
            if dk[k] > 0.0:
                ik = beam_of_angle(ak[k], geo)
                if i0 <= ik <= i1 and dk[k] + r > cand[ik]:
                    cand[ik] = dk[k] + r
        prev = NONE
        have = -1  # the boundary ray prev holds
        for i in range(i0, i1 + 1):
            if bound < buf[i]:
                cand[i] = NONE
                continue
            if have != i:
                prev = _hull_ray_far_table(ub[i, 0], ub[i, 1], nh, tab)
            nxt = _hull_ray_far_table(ub[i + 1, 0], ub[i + 1, 1], nh, tab)
            have = i + 1
            out[i] = max(prev, nxt, cand[i])
            cand[i] = NONE
            prev = nxt
    else:
        for i in range(i0, i1 + 1):
            if bound < buf[i]:
                continue
            out[i] = _hull_ray_far_table(uc[i, 0], uc[i, 1], nh, tab)


@nb.njit(cache=True)
def _hull_table(px, py, hx, hy, nh, r, tab):
    """hull_ray_far's ray-independent terms: per vertex k the disk's (tab[0:3, k]), per
    edge k -> k + 1 the offset segment's (tab[3:8, k]; a degenerate edge gets e = 0,
    which no ray meets, as hull_ray_far skips it)."""
    for k in range(nh):
        wx, wy = hx[k] - px, hy[k] - py
        tab[0, k] = wx
        tab[1, k] = wy
        tab[2, k] = wx * wx + wy * wy - r * r
        tab[5, k] = 0.0
        tab[6, k] = 0.0
        edge, q0x, q0y, ex, ey = _offset_edge(hx, hy, nh, k, r)
        if not edge:
            continue
        dx, dy = q0x - px, q0y - py
        tab[3, k] = dx
        tab[4, k] = dy
        tab[5, k] = ex
        tab[6, k] = ey
        tab[7, k] = dx * ey - dy * ex


@nb.njit(cache=True, inline="always")
def _hull_ray_far_table(ux, uy, nh, tab) -> float:
    """hull_ray_far from _hull_table's terms: the same operations, so the same value."""
    best = NONE
    for k in range(nh):
        b = ux * tab[0, k] + uy * tab[1, k]
        disc = b * b - tab[2, k]
        if disc >= 0.0:
            t = b + math.sqrt(disc)
            if t >= 0.0:
                best = max(best, t)
        ex, ey = tab[5, k], tab[6, k]
        den = ux * ey - uy * ex
        if den != 0.0:
            s = (tab[3, k] * uy - tab[4, k] * ux) / den
            if 0.0 <= s <= 1.0:
                t = tab[7, k] / den
                if t >= 0.0:
                    best = max(best, t)
    return best


@nb.njit(cache=True)
def _chain(px_, py_, n, hx, hy):
    """Convex hull of the first n points (sorted in place by x, then y; insertion sort,
    n is small) into hx, hy counter-clockwise (monotone chain); returns its size."""
    for i in range(1, n):
        a, b = px_[i], py_[i]
        k = i
        while k > 0 and (px_[k - 1] > a or (px_[k - 1] == a and py_[k - 1] > b)):
            px_[k], py_[k] = px_[k - 1], py_[k - 1]
            k -= 1
        px_[k], py_[k] = a, b
    k = 0
    for i in range(n):
        while k >= 2 and _cross(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1], px_[i], py_[i]) <= 0:
            k -= 1
        hx[k], hy[k] = px_[i], py_[i]
        k += 1
    low = k + 1
    for i in range(n - 2, -1, -1):
        while k >= low and _cross(hx[k - 2], hy[k - 2], hx[k - 1], hy[k - 1], px_[i], py_[i]) <= 0:
            k -= 1
        hx[k], hy[k] = px_[i], py_[i]
        k += 1
    return max(1, k - 1)  # the last point repeats the first


@nb.njit(cache=True)
def _requirements(x, y, r, geo, ub, uc):
    n = geo[4]
    out = np.full(n, NONE)
    cand = np.full(n, NONE)
    hx = np.empty(2 * len(x) + 2)
    hy = np.empty(2 * len(x) + 2)
    nh = _chain(x.copy(), y.copy(), len(x), hx, hy)
    if hull_contains(geo[0], geo[1], hx, hy, nh, r):
        return out, True, False
    dk, ak = np.empty(nh), np.empty(nh)
    dlo, dhi = hull_span(hx, hy, nh, r, geo, dk, ak)
    i0, i1 = beam_range(dlo, dhi, geo)
    if i1 >= i0:
        tab = np.empty((8, max(nh, 1)))
        hull_beams_into(hx, hy, nh, r, dk, ak, i0, i1, geo, ub, uc, cand, out, tab, out, np.inf)
    return out, False, in_view(dlo, dhi, geo)


def requirements(points, r: float, beams):
    """Per-beam requirement of the convex hull of points (k, 2) dilated by r (for tests
    and tools): (distances (n_beams,) metres, NONE where missed; scanner inside?; in view?)."""
    from fieldc.kernel.geo import geo_of

    geo, ub, uc = geo_of(beams)
    pts = np.asarray(points, dtype=np.float64)
    return _requirements(
        np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), float(r), geo, ub, uc
    )


@nb.njit(cache=True)
def scratch_size(n_joints: int) -> int:
    """Length of the scratch rows and hull arrays zonotope_hull needs."""
    return max(MAX_HULL, 4 * (n_joints + 1) + 2)
