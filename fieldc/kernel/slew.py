"""The slewing kernel: per-beam requirements of the points where obstacles cross the scan
plane on their way to the arm (the docs' Slewing page), exact at poses and bounded over cells.

The scanner scans a plane parallel to the arm's, at lateral distance e from the vertical
slew axis. A body point b at horizontal radius rho from the axis (ahead of it, rho at
least the protected radius rmin >= e) is struck, while the superstructure slews towards
the plane, by an obstacle at the same radius and height, which crossed the plane first at

    c = (axis_x + s, y),   s = sqrt(rho^2 - e^2),   rho^2 = r^2 + u^2,   r = x - axis_x

(u: the point's lateral coordinate from the axis, towards the plane). A link's body is its
dilated outline in the plane times its dilated lateral interval, so for a plane point p
of the body the crossing points are the horizontal segment from (axis_x + f_lo(r), y) to
(axis_x + f_hi(r), y), where f(r) = sqrt(max(max(r, 0)^2 + u^2, rmin^2) - e^2) with u the
smallest |u| of the link (f_lo) or the largest (f_hi). Each f is continuous and
non-decreasing in r; points in the blind zone (r <= 0 or rho < rmin) map to the protected
radius's own crossing point, a superset of nothing, so the bound stays sound.

Bound of one piece over a cell. The piece's swept region lies in the first-order hull K
(fieldc.kernel.sweep: a convex polygon with vertices V dilated by rz). For p = k + z,
k in hull(V), |z| <= rz:

    f(k_x + z_x) = f(k_x) + f'(xi) z_x,     |f(sum l_i v_i) - sum l_i f(v_i)| <= dev

with dev = sup|f''| dx^2 / 8 over the vertices' x-range dx (Jensen's gap), and
(f'(xi) z_x, z_y) inside the ellipse with semi-axes (a rz, rz), a = max(1, sup f' over
[k_x - rz, k_x + rz]), which lies inside the stadium of radius rz around the horizontal
segment of half-length w = (a - 1) rz. f' is convex and decreasing where f is smooth, so
w at a convex combination of vertices is at most the combination of theirs. Every
crossing point of the piece therefore lies in the convex hull of, for each vertex v, the
horizontal segment at v_y from axis_x + min(f_lo - w_lo, f_hi - w_hi) to axis_x +
max(f_lo + w_lo, f_hi + w_hi) (f and w at v), dilated by rz + dev: a convex polygon with
rounded corners, whose exact per-beam maximum fieldc.kernel.sweep computes.

Where that does not hold (f' unbounded, as at the protected radius when it equals e, or
the clamp bending f inside the x-range), the piece is taken by its rim instead: the edges
of a polygon around its body (rim_edges), each bounded by crossing_arcs with rz its own
remainder only. Along an edge, r and y are affine in the edge's parameter t; f is the
clamp's constant and then concave (f'' = (u^2 - e^2) / (r^2 + u^2 - e^2)^1.5 < 0, the plane
lying beyond every link), so each map's image of the edge is a vertical segment and a
convex arc, held by the triangle of the arc's ends and its end tangents' meeting point
(exact at the ends, and an infinite slope at the protected radius is a tangent along the
edge's own height). Both maps' images of the edges, shifted by -rz for the near map and
+rz for the far one and clipped to the link's blind radius (a blind point crosses
nowhere), hold the ends of every row of crossing points; their hull dilated by rz holds
them all. An edge is halved while a triangle may stand more than THIN_M beyond its arc
at the centre pose (the arc bends most near the protected radius), or until the part is
MIN_PART_M short; a cell's edges are cut as its centre's, and the hull is continuous in
the edge's swept polygon, so a cell's bound tends to its centre's. A field covers the
inside of what it covers (it starts at the scanner), so the rim suffices.

At a pose (no cell) the hull is the piece itself, so the bound there is this model's
exact value; it exceeds the true crossing requirement by at most the stadium's excess
over the ellipse, w / 4, Jensen's gap, the rim polygon's excess r0 (1/cos(pi/RING) - 1),
and a triangle's gap (THIN_M). Refinement splits cells until their bound is within the
tolerance of that value at sampled poses, exactly as for the paper's model. Pieces longer
than SUB_PIECE_M are cut into equal parts first, which keeps dx, and so dev, small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from fieldc.kernel import sweep
from fieldc.kernel.capsule import NONE
from fieldc.kernel.envelope import (
    FOV_OUT,
    INSIDE,
    KEEP_SLACK_M,
    _dealt,
    _gate,
    _kinematics,
    _n_chunks,
    _norms,
    _reduce,
)
from fieldc.kernel.footprint import beam_range, in_view
from fieldc.kernel.geo import geo_of
from fieldc.kernel.geometry import Beams, Pieces

SUB_PIECE_M = 0.5  # pieces are cut into parts at most this long (keeps Jensen's gap small)
CRUDE_A = 1.25  # above this stretch, or where the clamp bends f, the rim is taken
# crossing_arcs: five points per map for each edge of a hull of up to MAX_HULL vertices,
# and _chain's own room
MAX_PTS = 10 * sweep.MAX_HULL + 8


@dataclass(frozen=True)
class SlewGeometry:
    """One scanner's slewing geometry, mirrored so that its plane lies at u = +e.

    axis_x_m: the slew axis's x in the plane frame; e_m: the plane's distance from the
    axis (> 0); rmin_m: the protected radius, max(e, body_radius); u_lo_m, u_hi_m:
    (n_links,) each link's dilated lateral interval in u (u = sigma (w - axis_w), sigma
    +1 for a scanner on the left, -1 on the right); side: "left" or "right".
    """

    axis_x_m: float
    e_m: float
    rmin_m: float
    u_lo_m: np.ndarray
    u_hi_m: np.ndarray
    side: str

    @property
    def w_near_m(self) -> np.ndarray:
        """(n_links,) the smallest |u| of each link's interval (0 when it holds the axis)."""
        return np.where(
            (self.u_lo_m <= 0.0) & (self.u_hi_m >= 0.0),
            0.0,
            np.minimum(np.abs(self.u_lo_m), np.abs(self.u_hi_m)),
        )

    @property
    def w_far_m(self) -> np.ndarray:
        """(n_links,) the largest |u| of each link's interval."""
        return np.maximum(np.abs(self.u_lo_m), np.abs(self.u_hi_m))

    def packed(self) -> tuple:
        """What the compiled code takes: (axis_x, e^2, rmin^2, near |u|^2, far |u|^2)."""
        return (
            float(self.axis_x_m),
            float(self.e_m) ** 2,
            float(self.rmin_m) ** 2,
            np.ascontiguousarray(self.w_near_m**2),
            np.ascontiguousarray(self.w_far_m**2),
        )


def slew_geometry(machine, scanner) -> SlewGeometry:
    """The geometry of `scanner` (one of machine.all_scanners()) under machine.slew; the
    machine is checked (offset, lateral extents, the plane clear of the dilated body)."""
    slew = machine.slew
    ax, aw = float(slew.axis_m[0]), float(slew.axis_m[1])
    sigma = 1.0 if scanner.offset_m > aw else -1.0
    e = sigma * (float(scanner.offset_m) - aw)
    margin = machine.fields.margin_m
    lo, hi = [], []
    for j in machine.arm.joints:
        w0, w1 = j.link.lateral_m
        a, b = sigma * (w0 - margin - aw), sigma * (w1 + margin - aw)
        lo.append(min(a, b))
        hi.append(max(a, b))
    radius = e if slew.body_radius_m is None else max(e, float(slew.body_radius_m))
    return SlewGeometry(
        axis_x_m=ax,
        e_m=e,
        rmin_m=radius,
        u_lo_m=np.array(lo, dtype=np.float64),
        u_hi_m=np.array(hi, dtype=np.float64),
        side="left" if sigma > 0 else "right",
    )


def sub_pieces(pieces: Pieces, max_len_m: float = SUB_PIECE_M) -> Pieces:
    """Each piece cut into equal parts at most max_len_m long (the same region)."""
    link, va, vb, r0 = [], [], [], []
    for s in range(len(pieces.link)):
        a, b = pieces.va_m[s], pieces.vb_m[s]
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / max_len_m))
        for k in range(n):
            link.append(pieces.link[s])
            va.append(a + (b - a) * (k / n))
            vb.append(a + (b - a) * ((k + 1) / n) if k + 1 < n else b)
            r0.append(pieces.r0_m[s])
    return Pieces(
        link=np.array(link, dtype=np.int64),
        va_m=np.array(va, dtype=np.float64).reshape(-1, 2),
        vb_m=np.array(vb, dtype=np.float64).reshape(-1, 2),
        r0_m=np.array(r0, dtype=np.float64),
    )


THIN_M = 0.01  # a rim part is halved while its hull may stand this far beyond its crossing points
MIN_PART_M = 0.01  # or its part this short
RING = 24  # sides of the polygon around a piece's end disks where the box bound is loose


def rim_edges(pieces: Pieces, max_len_m: float = SUB_PIECE_M, sides: int = RING):
    """The boundary of each piece's body (its segment dilated by r0), held by a convex
    polygon (the hull of two regular polygons with apothem r0 around the ends, so it
    holds both end disks and the dilation between them), cut among the piece's parts as
    sub_pieces cuts it: each part gets the polygon's edges within its stretch along the
    piece (the first and last part also the end caps). Returns (start (n_parts + 1,)
    int64, a (k, 2), b (k, 2)) in the link frame: part s's edges are start[s]:start[s+1].
    The union of a piece's parts' edges is the polygon's boundary; the polygon exceeds
    the body by at most r0 (1/cos(pi/sides) - 1)."""
    from shapely.geometry import MultiPoint

    circum = 1.0 / math.cos(math.pi / sides)
    start, ea, eb = [0], [], []
    for s in range(len(pieces.link)):
        a, b = pieces.va_m[s], pieces.vb_m[s]
        d = b - a
        length = float(np.hypot(*d))
        axis = d / length if length > 0 else np.array([1.0, 0.0])
        base = math.atan2(axis[1], axis[0]) + math.pi / sides  # an edge parallel to the piece
        ang = base + 2.0 * math.pi * np.arange(sides) / sides
        ring = pieces.r0_m[s] * circum * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        pts = np.vstack([a + ring, b + ring])
        hull = np.asarray(MultiPoint([tuple(q) for q in pts]).convex_hull.exterior.coords)[:-1]
        edges = [(hull[k], hull[(k + 1) % len(hull)]) for k in range(len(hull))]
        n = max(1, math.ceil(length / max_len_m))
        for part in range(n):
            lo = -np.inf if part == 0 else length * part / n
            hi = np.inf if part == n - 1 else length * (part + 1) / n
            for p0, p1 in edges:
                t0, t1 = float((p0 - a) @ axis), float((p1 - a) @ axis)
                # the edge's stretch within lo <= t <= hi (t along the piece)
                if t0 == t1:
                    if lo <= t0 <= hi:
                        ea.append(p0)
                        eb.append(p1)
                    continue
                f0, f1 = (lo - t0) / (t1 - t0), (hi - t0) / (t1 - t0)
                g0, g1 = max(0.0, min(f0, f1)), min(1.0, max(f0, f1))
                if g1 > g0:
                    ea.append(p0 + g0 * (p1 - p0))
                    eb.append(p0 + g1 * (p1 - p0))
            start.append(len(ea))
    return (
        np.array(start, dtype=np.int64),
        np.array(ea, dtype=np.float64).reshape(-1, 2),
        np.array(eb, dtype=np.float64).reshape(-1, 2),
    )


# ---- the crossing map ---------------------------------------------------------------


@nb.njit(cache=True, inline="always")
def _f(r, u2, e2, rmin2) -> float:
    """s of a point at r (from the axis, forward) with lateral u^2: the clamped map."""
    rr = max(r, 0.0)
    return math.sqrt(max(rr * rr + u2, rmin2) - e2)


@nb.njit(cache=True, inline="always")
def _slope(r, c) -> float:
    """max(1, f'(r)) where f = sqrt(r^2 + c) (r^2 + c > 0)."""
    return max(1.0, r / math.sqrt(r * r + c))


@nb.njit(cache=True)
def _smooth(r0, r1, u2, e2, rmin2) -> bool:
    """Is f smooth with f' <= CRUDE_A over [r0, r1] (r from the axis)? Not where the
    clamp (or r = 0) bends it, or f' grows without bound (the protected radius e)."""
    rc = math.sqrt(max(rmin2 - u2, 0.0))
    if r1 <= rc:
        return True  # constant over the range
    if r0 < rc:
        return False  # the clamp's kink lies inside
    q = r0 * r0 + u2 - e2
    return q > 0.0 and _slope(r0, u2 - e2) <= CRUDE_A


@nb.njit(cache=True, inline="always")
def _gap(r0, r1, u2, e2, rmin2) -> float:
    """Jensen's gap bound of f over [r0, r1] (f smooth there): sup|f''| (r1 - r0)^2 / 8,
    |f''| = |c| / (r^2 + c)^1.5 largest at r0."""
    rc = math.sqrt(max(rmin2 - u2, 0.0))
    if r1 <= rc:
        return 0.0
    c = u2 - e2
    q = r0 * r0 + c
    return abs(c) / (q * math.sqrt(q)) * (r1 - r0) ** 2 / 8.0


@nb.njit(cache=True, inline="always")
def _widen(r, rz, u2, e2, rmin2) -> float:
    """(sup f' - 1)+ rz over [r - rz, r + rz] (f smooth there): f' decreases in r."""
    rc = math.sqrt(max(rmin2 - u2, 0.0))
    lo = r - rz
    if r + rz <= rc:
        return 0.0
    return (_slope(lo, u2 - e2) - 1.0) * rz


@nb.njit(cache=True)
def crossing_hull(hx, hy, nh, rz, axis_x, e2, rmin2, u2lo, u2hi, px_, py_, ox, oy):
    """The crossing points of the convex polygon (hx, hy)[:nh] dilated by rz, for a link
    whose lateral |u|^2 ranges over [u2lo, u2hi]: into (ox, oy) counter-clockwise;
    returns (count, radius, crude): their convex hull dilated by radius holds every
    crossing point; crude: it is the box bound. count 0: every point is in the blind zone
    (none to cover). px_, py_: scratch (>= 2 nh + 4)."""
    xlo, xhi = np.inf, -np.inf
    ylo, yhi = np.inf, -np.inf
    for k in range(nh):
        xlo = min(xlo, hx[k])
        xhi = max(xhi, hx[k])
        ylo = min(ylo, hy[k])
        yhi = max(yhi, hy[k])
    r0, r1 = xlo - rz - axis_x, xhi + rz - axis_x
    rr = max(r1, 0.0)
    if rr * rr + u2hi < rmin2 or r1 <= 0.0:
        return 0, 0.0, False  # blind: no point of this piece is protected
    ok = _smooth(r0, r1, u2lo, e2, rmin2) and _smooth(r0, r1, u2hi, e2, rmin2)
    n = 0
    if ok:
        for k in range(nh):
            r = hx[k] - axis_x
            flo, fhi = _f(r, u2lo, e2, rmin2), _f(r, u2hi, e2, rmin2)
            wl, wh = _widen(r, rz, u2lo, e2, rmin2), _widen(r, rz, u2hi, e2, rmin2)
            # the segment from the near map's stadium to the far map's, both axes in it
            px_[n], py_[n] = axis_x + min(flo - wl, fhi - wh), hy[k]
            px_[n + 1], py_[n + 1] = axis_x + max(flo + wl, fhi + wh), hy[k]
            n += 2
        g0, g1 = xlo - axis_x, xhi - axis_x
        radius = rz + max(_gap(g0, g1, u2lo, e2, rmin2), _gap(g0, g1, u2hi, e2, rmin2))
    else:
        # the box of the protected points' crossings: a protected point lies at r > rb
        # (the far |u|'s blind radius), so its hull point at x > axis_x + rb - rz: the
        # polygon clipped there holds every one (the blind part's y-range left out)
        rb = math.sqrt(max(rmin2 - u2hi, 0.0))
        xc = axis_x + rb - rz
        cy0, cy1 = np.inf, -np.inf
        for k in range(nh):
            k1 = k + 1 if k + 1 < nh else 0
            x_a, y_a, x_b, y_b = hx[k], hy[k], hx[k1], hy[k1]
            if x_a >= xc:
                cy0, cy1 = min(cy0, y_a), max(cy1, y_a)
            if (x_a - xc) * (x_b - xc) < 0.0:
                yy = y_a + (xc - x_a) / (x_b - x_a) * (y_b - y_a)
                cy0, cy1 = min(cy0, yy), max(cy1, yy)
        if cy0 <= cy1:
            ylo, yhi = cy0, cy1
        x0 = axis_x + _f(max(r0, rb), u2lo, e2, rmin2)
        x1 = axis_x + _f(r1, u2hi, e2, rmin2)
        px_[0], py_[0] = x0, ylo - rz
        px_[1], py_[1] = x1, ylo - rz
        px_[2], py_[2] = x1, yhi + rz
        px_[3], py_[3] = x0, yhi + rz
        n = 4
        radius = 0.0
    return sweep._chain(px_, py_, n, ox, oy), radius, not ok


@nb.njit(cache=True, inline="always")
def _arc(ra, ya, dr, dy, t0, t1, u2, e2, rmin2, axis_x, px_, py_, n):
    """The crossing points of the edge r(t) = ra + dr t, y(t) = ya + dy t, t in [t0, t1]
    (every point protected), for one lateral u^2, held by at most five points appended to
    (px_, py_) from n: where f is the clamp's constant, the two ends; where it is concave
    (f = sqrt(r^2 + u^2 - e^2), f'' < 0), x(t) = f(r(t)) is concave and y(t) affine, so
    the curve lies in the triangle of its ends and its end tangents' meeting point.
    Returns (n, the triangle's gap to the curve at that point: how loose it is)."""
    rc = math.sqrt(max(rmin2 - u2, 0.0))  # f is constant below rc (the clamp)
    gap = 0.0
    ta, tb = t0, t1
    if dr != 0.0:
        tc = (rc - ra) / dr
        if ta < tc < tb:  # the kink: a constant part, then a concave one
            if dr > 0.0:
                lo_t, lo_u = ta, tc  # constant on [ta, tc]
            else:
                lo_t, lo_u = tc, tb  # constant on [tc, tb]
            x = _f(ra + dr * lo_t, u2, e2, rmin2)
            px_[n], py_[n] = axis_x + x, ya + dy * lo_t
            px_[n + 1], py_[n + 1] = axis_x + x, ya + dy * lo_u
            n += 2
            if dr > 0.0:
                ta = tc
            else:
                tb = tc
    x0, x1 = _f(ra + dr * ta, u2, e2, rmin2), _f(ra + dr * tb, u2, e2, rmin2)
    px_[n], py_[n] = axis_x + x0, ya + dy * ta
    px_[n + 1], py_[n + 1] = axis_x + x1, ya + dy * tb
    n += 2
    if dr == 0.0 or dy == 0.0 or tb <= ta:
        return n, gap  # x or y constant along the part: its ends hold it
    r0, r1 = max(ra + dr * ta, rc), max(ra + dr * tb, rc)
    if r0 == rc and r1 == rc:
        return n, gap  # all on the constant part
    # end slopes dx/dt = dr f'(r), f' = r / f (from the right at the kink), infinite
    # where f = 0 (the protected radius e itself)
    s0 = math.copysign(np.inf, dr) if x0 <= 0.0 else dr * r0 / x0
    s1 = math.copysign(np.inf, dr) if x1 <= 0.0 else dr * r1 / x1
    if math.isinf(s0) and math.isinf(s1):
        return n, gap
    if math.isinf(s0):  # the tangent at ta is t = ta
        ts, xs = ta, x1 + s1 * (ta - tb)
    elif math.isinf(s1):
        ts, xs = tb, x0 + s0 * (tb - ta)
    else:
        if s0 - s1 <= 1e-12 * (abs(s0) + abs(s1)):
            return n, gap  # straight
        ts = (x1 - x0 + s0 * ta - s1 * tb) / (s0 - s1)
        ts = min(tb, max(ta, ts))
        xs = x0 + s0 * (ts - ta)
    px_[n], py_[n] = axis_x + xs, ya + dy * ts
    n += 1
    gap = xs - _f(ra + dr * ts, u2, e2, rmin2)
    return n, max(gap, 0.0)


@nb.njit(cache=True)
def crossing_arcs(hx, hy, nh, rz, axis_x, e2, rmin2, u2lo, u2hi, px_, py_, ox, oy):
    """The crossing points of the convex polygon (hx, hy)[:nh] (1: a point, 2: a
    segment) dilated by rz, for a link whose lateral |u|^2 ranges over [u2lo, u2hi]:
    into (ox, oy) counter-clockwise. Returns (count, radius, gap): their convex hull
    dilated by radius holds every crossing point; count 0 when every point is blind;
    gap: how far the hull may stand beyond them (its triangles' gaps to their curves).

    A protected point p = k + z (k in the polygon K, |z| <= rz) lies beyond the link's
    blind radius rb (> 0: the plane lies beyond every link), so r_k >= rb - rz; its
    crossing points run at its height from f_lo(r_p) to f_hi(r_p). On K's row through k,
    from its left boundary point L to its right one R, both maps are non-decreasing and
    r_L - rz <= r_p <= r_R + rz: the crossing points lie between f_lo(r_L - rz) and
    f_hi(r_R + rz), at k's height, within rz of p's. f_lo is constant up to its kink,
    which is at least rb, so f_lo(r_L - rz) is its value at the row's left end clipped to
    rb - rz. So the images of K's edges clipped to r >= rb - rz, shifted by -rz under
    f_lo and by +rz under f_hi (the clip chord's image is its ends'), hold both ends of
    every row that may hold a protected point, and their hull dilated by rz (+ 1e-9 m for
    rounding) holds every crossing point."""
    rb = math.sqrt(max(rmin2 - u2hi, 0.0))
    rmax = -np.inf
    for k in range(nh):
        rmax = max(rmax, hx[k] - axis_x + rz)
    if rmax <= 0.0 or rmax * rmax + u2hi < rmin2:
        return 0, 0.0, 0.0  # blind: no point is protected
    n = 0
    gap = 0.0
    n_edges = 1 if nh <= 2 else nh
    for k in range(n_edges):
        k1 = k + 1 if k + 1 < nh else 0
        dy = hy[k1] - hy[k]
        dr = hx[k1] - hx[k]
        if nh == 1:
            dr, dy = 0.0, 0.0
        for side in range(2):
            u2 = u2lo if side == 0 else u2hi
            ra = hx[k] - axis_x + (-rz if side == 0 else rz)
            # the part of K with r >= rb - rz (whose dilation may reach past rb), shifted:
            # the far map's beyond rb; the near map's beyond rb - 2 rz, where f_lo is
            # still its clamp's constant (rb <= its kink), so a row whose shifted left end
            # is blind while its right one is not still has its near end, f_lo(rb)
            cut = rb if side == 1 else rb - 2.0 * rz
            t0, t1 = 0.0, 1.0
            if dr == 0.0:
                if ra < cut:
                    continue
            else:
                tb_ = (cut - ra) / dr
                if dr > 0.0:
                    t0 = max(t0, tb_)
                else:
                    t1 = min(t1, tb_)
                if t1 < t0:
                    continue
            n, g = _arc(ra, hy[k], dr, dy, t0, t1, u2, e2, rmin2, axis_x, px_, py_, n)
            gap = max(gap, g)
    if n == 0:
        return 0, 0.0, 0.0
    return sweep._chain(px_, py_, n, ox, oy), rz + 1e-9, gap


# ---- one cell -------------------------------------------------------------------------


@nb.njit(cache=True)
def _scratch(n_beams, n_pieces, n_joints):
    """buf, who, work, sc, cand, piece_z, tab, ptsx, ptsy, ox, oy, dk, ak, stack, and the
    skip gate (n_beams,) (see _fold)."""
    m = MAX_PTS
    return (
        np.full(n_beams, NONE),
        np.zeros(n_beams, dtype=np.int64),
        np.zeros((n_pieces, n_joints)),
        np.zeros((22, max(sweep.scratch_size(n_joints), 4 * n_joints + 2))),
        np.full(n_beams, NONE),
        np.full(n_beams, NONE),
        np.zeros((8, m)),
        np.zeros(m),
        np.zeros(m),
        np.zeros(m),
        np.zeros(m),
        np.zeros(m),
        np.zeros(m),
        np.zeros((64, 2)),
        np.full(n_beams, NONE),
    )


@nb.njit(cache=True)
def _near(px, py, hx, hy, nh, r) -> float:
    """Distance from P to the hull (hx, hy)[:nh] dilated by r (0 if P is inside)."""
    best = np.inf
    for k in range(nh):
        k1 = k + 1 if k + 1 < nh else 0
        sx, sy = hx[k1] - hx[k], hy[k1] - hy[k]
        ll = sx * sx + sy * sy
        t = 0.0
        if ll > 0.0:
            t = min(1.0, max(0.0, ((px - hx[k]) * sx + (py - hy[k]) * sy) / ll))
        best = min(best, math.hypot(hx[k] + t * sx - px, hy[k] + t * sy - py))
    return max(0.0, best - r)


@nb.njit(cache=True)
def _fold(ox, oy, nc, rc, s, geo, ub, uc, scratch, keep):
    """The crossing hull's per-beam maxima folded into buf (who: s). Returns (i0, i1,
    in view). A beam where the hull's far bound (sweep.hull_far_bound) stays below buf or keep
    ((n_beams,), -inf: none) is not computed: there the value changes nothing buf holds
    (v < buf), or nothing the caller keeps (see Kernel.bounded and exact's floor)."""
    buf, who, cand, piece_z, tab, dk, ak = (scratch[0], scratch[1], scratch[4], scratch[5],
                                            scratch[6], scratch[11], scratch[12])  # fmt: skip
    gate = scratch[14]
    dlo, dhi = sweep.hull_span(ox, oy, nc, rc, geo, dk, ak)
    if not in_view(dlo, dhi, geo):
        return 0, -1, False
    i0, i1 = beam_range(dlo, dhi, geo)
    if i1 < i0:
        return 0, -1, True
    far = sweep.hull_far_bound(geo[0], geo[1], ox, oy, nc, rc)
    if _gate(far, buf, keep, gate, i0, i1):
        return i0, i1, True
    sweep.hull_beams_into(ox, oy, nc, rc, dk, ak, i0, i1, geo, ub, uc, cand, piece_z, tab, gate,
                          far)  # fmt: skip
    for i in range(i0, i1 + 1):
        v = piece_z[i]
        piece_z[i] = NONE
        if v > buf[i]:
            buf[i] = v
            who[i] = s
    return i0, i1, True


@nb.njit(cache=True, inline="always")
def _place(jx, jy, cs, sn, m, v):
    return jx[m] + cs * v[0] - sn * v[1], jy[m] + sn * v[0] + cs * v[1]


@nb.njit(cache=True)
def _cell(c, h, bounded, arm, rim, geo, ub, uc, sg, scratch, want_near, keep, part=0):
    """Requirements of one cell (bounded) or pose into buf (NONE elsewhere, on entry
    too); who[i]: the piece that set buf[i]; work[s, j]: joint j's share of piece s's
    displacement. Returns (lo, hi, status, near). Where a piece's crossing hull is the
    box bound, its rim polygon's edges (rim_edges) are taken one by one instead: each is
    short and thin, so its own bound is tight. part: the pieces taken, 0 all, 1 those of
    every link but the last, 2 the last link's (folded into what buf holds)."""
    work, sc = scratch[2], scratch[3]
    ptx, pty, ox, oy = scratch[7], scratch[8], scratch[9], scratch[10]
    stack = scratch[13]
    link, va, vb, r0, lengths, base, norms = arm
    start, ea, eb, enorms = rim
    axis_x, e2, rmin2, u2lo, u2hi = sg
    n_joints = len(lengths)
    kin = _kinematics(c, h, bounded, lengths, base, sc, n_joints)
    _, jx, jy, _, _, _, cos_, sin_ = kin
    px, py = geo[0], geo[1]
    hx, hy = sc[7], sc[8]
    lo_all, hi_all = geo[4], -1
    status = 0
    near = np.inf
    last = n_joints - 1
    for s in range(link.shape[0]):
        m = link[s]
        if (part == 1 and m == last) or (part == 2 and m != last):
            continue
        cs, sn = cos_[m], sin_[m]
        ax, ay = _place(jx, jy, cs, sn, m, va[s])
        bx, by = _place(jx, jy, cs, sn, m, vb[s])
        if bounded:
            nh, rem = sweep.zonotope_hull(ax, ay, bx, by, norms[s, 0], norms[s, 1], m, jx, jy,
                                          h, lengths, sc, hx, hy)  # fmt: skip
            for j in range(n_joints):
                work[s, j] = 0.0
                if j <= m:
                    work[s, j] = h[j] * max(math.hypot(ax - jx[j], ay - jy[j]),
                                            math.hypot(bx - jx[j], by - jy[j]))  # fmt: skip
        else:
            hx[0], hy[0], hx[1], hy[1] = ax, ay, bx, by
            nh, rem = (1 if ax == bx and ay == by else 2), 0.0
        nc, rc, crude = crossing_hull(hx, hy, nh, r0[s] + rem, axis_x, e2, rmin2, u2lo[m],
                                      u2hi[m], ptx, pty, ox, oy)  # fmt: skip
        if nc == 0:
            continue
        if sweep.hull_contains(px, py, ox, oy, nc, rc):
            status |= FOV_OUT | INSIDE
            continue
        if not crude:
            if want_near:
                near = min(near, _near(px, py, ox, oy, nc, rc))
            i0, i1, seen = _fold(ox, oy, nc, rc, s, geo, ub, uc, scratch, keep)
            if not seen:
                status |= FOV_OUT
            elif i1 >= i0:
                lo_all = min(lo_all, i0)
                hi_all = max(hi_all, i1)
            continue
        for k in range(start[s], start[s + 1]):
            # the edge whole, else halved while its crossing points' hull at the centre
            # pose may stand more than THIN_M beyond them and the part is not short (the
            # same cut for a cell as for its centre: the hull is continuous in the edge's
            # swept polygon, so a cell's bound tends to its centre's as the cell shrinks)
            ex, ey = eb[k, 0] - ea[k, 0], eb[k, 1] - ea[k, 1]
            length = math.hypot(ex, ey)
            stack[0, 0], stack[0, 1] = 0.0, 1.0
            depth = 1
            while depth > 0:
                depth -= 1
                f0, f1 = stack[depth, 0], stack[depth, 1]
                v0x, v0y = ea[k, 0] + f0 * ex, ea[k, 1] + f0 * ey
                v1x, v1y = ea[k, 0] + f1 * ex, ea[k, 1] + f1 * ey
                cx0, cy0 = jx[m] + cs * v0x - sn * v0y, jy[m] + sn * v0x + cs * v0y
                cx1, cy1 = jx[m] + cs * v1x - sn * v1y, jy[m] + sn * v1x + cs * v1y
                hx[0], hy[0], hx[1], hy[1] = cx0, cy0, cx1, cy1
                nh = 1 if cx0 == cx1 and cy0 == cy1 else 2
                nc, rc, gap = crossing_arcs(hx, hy, nh, 0.0, axis_x, e2, rmin2, u2lo[m], u2hi[m],
                                            ptx, pty, ox, oy)  # fmt: skip
                if gap > THIN_M and (f1 - f0) * length > MIN_PART_M and depth + 2 <= 64:
                    mid = 0.5 * (f0 + f1)
                    stack[depth, 0], stack[depth, 1] = f0, mid
                    stack[depth + 1, 0], stack[depth + 1, 1] = mid, f1
                    depth += 2
                    continue
                if bounded:
                    nh, rem = sweep.zonotope_hull(cx0, cy0, cx1, cy1, math.hypot(v0x, v0y),
                                                  math.hypot(v1x, v1y), m, jx, jy, h, lengths,
                                                  sc, hx, hy)  # fmt: skip
                    nc, rc, _ = crossing_arcs(hx, hy, nh, rem, axis_x, e2, rmin2, u2lo[m],
                                              u2hi[m], ptx, pty, ox, oy)  # fmt: skip
                if nc == 0:
                    continue
                if want_near:
                    near = min(near, _near(px, py, ox, oy, nc, rc))
                i0, i1, seen = _fold(ox, oy, nc, rc, s, geo, ub, uc, scratch, keep)
                if not seen:
                    status |= FOV_OUT
                elif i1 >= i0:
                    lo_all = min(lo_all, i0)
                    hi_all = max(hi_all, i1)
    if hi_all < 0:
        lo_all = 0
    return lo_all, hi_all, status, near


@nb.njit(cache=True)
def _memo(n_beams, n_joints):
    """A thread's memo of _memo_cell: key (2 n_joints + 2,) (the joints before the last,
    centre and half-widths, the near distance and the tag), values (n_beams,), who
    (n_beams,), ints (4,): valid, lo, hi, status."""
    return (
        np.zeros(2 * n_joints + 2),
        np.full(n_beams, NONE),
        np.zeros(n_beams, dtype=np.int64),
        np.zeros(4, dtype=np.int64),
    )


@nb.njit(cache=True)
def _memo_cell(c, h, bounded, arm, rim, geo, ub, uc, sg, scratch, want_near, keep, memo, tag):
    """_cell, the pieces of every link but the last taken from memo when the cell memo
    last saw had the same centre and half-widths on the joints before the last and the
    same tag (a pass's group where keep depends on it): those pieces depend on nothing
    else (their work rows stay as they were computed), and in a C-ordered grid they
    repeat along the last joint. The pieces are folded in the same order either way, so
    the results are the same bits (where keep passes none over)."""
    key, vals, whos, ints = memo
    buf, who = scratch[0], scratch[1]
    n_j = c.shape[0]
    last = n_j - 1
    hit = ints[0] != 0 and key[2 * n_j + 1] == tag
    j = 0
    while hit and j < last:
        hit = key[j] == c[j] and key[n_j + j] == h[j]
        j += 1
    if hit:
        lo, hi, st, nr = ints[1], ints[2], ints[3], key[2 * n_j]
        for i in range(lo, hi + 1):
            buf[i] = vals[i]
            who[i] = whos[i]
    else:
        lo, hi, st, nr = _cell(c, h, bounded, arm, rim, geo, ub, uc, sg, scratch, want_near, keep,
                               1)  # fmt: skip
        for j in range(last):
            key[j] = c[j]
            key[n_j + j] = h[j]
        key[2 * n_j] = nr
        key[2 * n_j + 1] = tag
        for i in range(lo, hi + 1):
            vals[i] = buf[i]
            whos[i] = who[i]
        ints[0], ints[1], ints[2], ints[3] = 1, lo, hi, st
    lo2, hi2, st2, nr2 = _cell(c, h, bounded, arm, rim, geo, ub, uc, sg, scratch, want_near, keep,
                               2)  # fmt: skip
    if hi < 0:
        lo, hi = lo2, hi2
    elif hi2 >= 0:
        lo, hi = min(lo, lo2), max(hi, hi2)
    return lo, hi, st | st2, min(nr, nr2)


# ---- the passes -----------------------------------------------------------------------


@nb.njit(cache=True, parallel=True, nogil=True)
def _exact_pass(centres, group, n_groups, floor, gated, arm, rim, geo, ub, uc, sg, n_chunks):
    """As fieldc.kernel.envelope's exact pass (floor, gated), with the crossing points."""
    n, n_joints = centres.shape
    n_beams = geo[4]
    out = np.empty((n_chunks, n_groups, n_beams))
    for t in range(n_chunks):
        out[t] = floor
    status = np.zeros(n, dtype=np.int64)
    near = np.empty(n)
    far = np.empty(n)
    zero = np.zeros(n_joints)
    never = np.full(n_beams, -np.inf)
    order = _dealt(n, n_chunks)
    for t in nb.prange(n_chunks):
        scratch = _scratch(n_beams, arm[0].shape[0], n_joints)
        memo = _memo(n_beams, n_joints)
        buf = scratch[0]
        for q in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            k = order[q]
            g = group[k]
            keep, tag = (out[t, g], g) if gated else (never, 0)
            lo, hi, st, nr = _memo_cell(
                centres[k], zero, False, arm, rim, geo, ub, uc, sg, scratch, True, keep, memo, tag
            )
            status[k] = st
            near[k] = nr
            mx = NONE
            for i in range(lo, hi + 1):
                v = buf[i]
                if v > out[t, g, i]:
                    out[t, g, i] = v
                if v > mx:
                    mx = v
                buf[i] = NONE
            far[k] = mx
    return _reduce(out), status, near, far


@nb.njit(cache=True, parallel=True, nogil=True)
def _exact_cells(centres, arm, rim, geo, ub, uc, sg, n_chunks):
    n, n_joints = centres.shape
    n_beams = geo[4]
    res = np.full((n, n_beams), np.float32(NONE))
    status = np.zeros(n, dtype=np.int64)
    zero = np.zeros(n_joints)
    never = np.full(n_beams, -np.inf)
    order = _dealt(n, n_chunks)
    for t in nb.prange(n_chunks):
        scratch = _scratch(n_beams, arm[0].shape[0], n_joints)
        memo = _memo(n_beams, n_joints)
        buf = scratch[0]
        for q in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            k = order[q]
            lo, hi, st, _ = _memo_cell(
                centres[k], zero, False, arm, rim, geo, ub, uc, sg, scratch, False, never, memo, 0
            )
            status[k] = st
            for i in range(lo, hi + 1):
                res[k, i] = buf[i]
                buf[i] = NONE
    return res, status


@nb.njit(cache=True, parallel=True, nogil=True)
def _exact_mm(centres, arm, rim, geo, ub, uc, sg, col_of, error_m, limit, out, n_chunks):
    n, n_joints = centres.shape
    n_beams = geo[4]
    status = np.zeros(n_chunks, dtype=np.int64)
    outside = np.zeros(n_chunks, dtype=np.bool_)
    zero = np.zeros(n_joints)
    never = np.full(n_beams, -np.inf)
    order = _dealt(n, n_chunks)
    for t in nb.prange(n_chunks):
        scratch = _scratch(n_beams, arm[0].shape[0], n_joints)
        memo = _memo(n_beams, n_joints)
        buf = scratch[0]
        for q in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            k = order[q]
            row = out[k]
            row[:] = 0
            lo, hi, st, _ = _memo_cell(
                centres[k], zero, False, arm, rim, geo, ub, uc, sg, scratch, False, never, memo, 0
            )
            status[t] |= st
            for i in range(lo, hi + 1):
                r = np.float64(np.float32(buf[i]))
                buf[i] = NONE
                if r > -1.0:
                    j = col_of[i]
                    if j < 0:
                        outside[t] = True
                    else:
                        row[j] = min(math.ceil((r + error_m) * 1000.0), limit)
    st_all = 0
    for t in range(n_chunks):
        st_all |= status[t]
    return st_all, outside.any()


@nb.njit(cache=True, parallel=True, nogil=True)
def _bounded_pass(centres, halves, group, n_groups, lower, tol, accept_all, floor, arm, rim, geo,
                  ub, uc, sg, n_chunks):  # fmt: skip
    """As fieldc.kernel.envelope's bounded pass (floor included), with the crossing
    points: a crossing hull is passed over on the beams where its far bound stays below
    keep."""
    n, n_joints = centres.shape
    n_beams = geo[4]
    n_pieces = arm[0].shape[0]
    out = np.full((n_chunks, n_groups, n_beams), NONE)
    reject = np.zeros(n, dtype=np.bool_)
    split = np.zeros(n, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    keep = floor - KEEP_SLACK_M
    if not accept_all:
        keep = np.minimum(keep, lower + tol)
    order = _dealt(n, n_chunks)
    for t in nb.prange(n_chunks):
        scratch = _scratch(n_beams, n_pieces, n_joints)
        memo = _memo(n_beams, n_joints)
        buf, who, work = scratch[0], scratch[1], scratch[2]
        moves = np.empty(n_pieces)
        for q in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            k = order[q]
            g = group[k]
            lo, hi, st, _ = _memo_cell(centres[k], halves[k], True, arm, rim, geo, ub, uc, sg,
                                       scratch, False, keep[g], memo, g)  # fmt: skip
            status[k] = st
            for s in range(n_pieces):
                moves[s] = work[s].sum()
            worst = -1
            if st != 0:
                worst = int(np.argmax(moves))
            elif not accept_all:
                for i in range(lo, hi + 1):
                    if buf[i] > lower[g, i] + tol and (worst < 0 or moves[who[i]] > moves[worst]):
                        worst = who[i]
            if worst >= 0:
                reject[k] = True
                split[k] = int(np.argmax(work[worst]))
            else:
                for i in range(lo, hi + 1):
                    if buf[i] > out[t, g, i]:
                        out[t, g, i] = buf[i]
            for i in range(lo, hi + 1):
                buf[i] = NONE
    return _reduce(out), reject, split, status


class SlewKernel:
    """The slewing kernel bound to one machine's pieces, one scanner's beams and its
    SlewGeometry: the methods of fieldc.kernel.envelope.Kernel that the build's stages
    use, with the crossing points in place of the side view."""

    def __init__(self, pieces: Pieces, beams: Beams, lengths_m, base_m, geometry: SlewGeometry):
        self.pieces = sub_pieces(pieces)
        self.beams = beams
        self.geometry = geometry
        p = self.pieces
        self.arm = (
            p.link,
            p.va_m,
            p.vb_m,
            p.r0_m,
            np.ascontiguousarray(lengths_m, dtype=np.float64),
            np.asarray(base_m, dtype=np.float64),
            _norms(p.va_m, p.vb_m),
        )
        self.geo, self.ub, self.uc = geo_of(beams)
        self.sg = geometry.packed()
        start, ea, eb = rim_edges(pieces)
        assert len(start) == len(p.link) + 1  # cut as sub_pieces cuts
        self.rim = (start, ea, eb, _norms(ea, eb))

    @staticmethod
    def _rad(angles_deg) -> np.ndarray:
        return np.ascontiguousarray(np.radians(angles_deg), dtype=np.float64)

    def exact(self, centres_deg, group, n_groups: int, floor=None):
        """Requirements at poses, per group: (lower (n_groups, n_beams) metres, status
        (n,), near (n,) metres, far (n,) metres), as Kernel.exact (floor included)."""
        c = self._rad(centres_deg)
        g = np.ascontiguousarray(group, dtype=np.int64)
        gated = floor is not None
        fl = np.full((n_groups, self.geo[4]), NONE) if floor is None else floor
        return _exact_pass(c, g, n_groups, np.ascontiguousarray(fl, dtype=np.float64), gated,
                           self.arm, self.rim, self.geo, self.ub, self.uc, self.sg,
                           _n_chunks(len(c)))  # fmt: skip

    def exact_cells_status(self, centres_deg):
        c = self._rad(centres_deg)
        return _exact_cells(c, self.arm, self.rim, self.geo, self.ub, self.uc, self.sg,
                            _n_chunks(len(c)))  # fmt: skip

    def exact_cells(self, centres_deg):
        """(n, n_beams) float32 metres, NONE where the beam sees nothing."""
        return self.exact_cells_status(centres_deg)[0]

    def reached_beams(self, centres_deg):
        """The beams exact_cells gives a requirement on for some pose: (k,) ascending."""
        seen = np.zeros(self.geo[4], dtype=bool)
        c = np.asarray(centres_deg, dtype=np.float64)
        for s in range(0, len(c), 20000):
            seen |= (self.exact_cells(c[s : s + 20000]) > NONE).any(axis=0)
        return np.flatnonzero(seen)

    def exact_mm_into(self, centres_rad, col_of, error_m: float, limit: int, out):
        st, outside = _exact_mm(centres_rad, self.arm, self.rim, self.geo, self.ub, self.uc,
                                self.sg, col_of, float(error_m), int(limit), out,
                                _n_chunks(len(centres_rad)))  # fmt: skip
        return int(st), bool(outside)

    def bounded(self, centres_deg, halves_deg, group, lower, tol_m: float, accept_all=False,
                floor=None):  # fmt: skip
        """Bounded requirements of cells, as Kernel.bounded (floor included)."""
        c = self._rad(centres_deg)
        h = self._rad(halves_deg)
        g = np.ascontiguousarray(group, dtype=np.int64)
        lw = np.ascontiguousarray(lower, dtype=np.float64)
        fl = np.full_like(lw, -np.inf) if floor is None else np.ascontiguousarray(floor, np.float64)
        return _bounded_pass(c, h, g, lw.shape[0], lw, float(tol_m), bool(accept_all), fl,
                             self.arm, self.rim, self.geo, self.ub, self.uc, self.sg,
                             _n_chunks(len(c)))  # fmt: skip

    def cell_requirements(self, centre_deg, half_deg, bounded: bool = True):
        """One cell's (or pose's) per-beam requirement: (n_beams,) metres, NONE = nothing."""
        c = self._rad(np.atleast_2d(centre_deg))[0]
        h = self._rad(np.atleast_2d(half_deg))[0]
        scratch = _scratch(self.geo[4], len(self.pieces.link), len(c))
        never = np.full(self.geo[4], -np.inf)
        _cell(c, h, bounded, self.arm, self.rim, self.geo, self.ub, self.uc, self.sg, scratch,
              False, never)  # fmt: skip
        return scratch[0].copy()
