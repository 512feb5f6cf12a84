"""Where a slewing arm crosses a side scanner's plane, as segments for the exact evaluator.

A link's body is its dilated planar shape times its lateral interval (fieldc.verify
.slewgeo). At a height y the shape's slice is a set of intervals [x1, x2]; every point of
an interval crosses the plane on the horizontal segment from axis x + s_lo(x - axis x) to
axis x + s_hi(x - axis x), both increasing, so the interval crosses on the one segment
from s_lo(x1) to s_hi(x2) (the segments of overlapping intervals overlap: their union is
the same segment). Those segments, radius 0, go to fieldc.verify.exact's evaluator: what
they reach on each beam against the field, and whether they leave the field of view.

- At a pose (falsification): the slices of every piece's capsule and, for an outline
  link, of the undilated polygon's inside, at the link's lowest and highest y, at the
  heights of its piece ends, at HEIGHTS heights between, and where two neighbouring
  heights' segments end more than STEP_UNITS beams apart, at heights between them
  (_pose_segments). Every segment is made of crossing points, so anything found outside
  the field is a counterexample.
- Over a box of poses (proof): every piece is held by capsules of up to N_KINDS kinds
  (fieldc.verify.slewcheck: its enlarged capsule, its first-order hull, its interval
  rectangles), each kind holding its body at every pose of the box alone, and the link's
  body lies in the horizontal hull of them: a point of the body at any pose of the box
  lies between two boundary points at its height, each within every kind of its piece.
  A strip [y0, y1] of the hull crosses inside the rectangle [s_lo(x1), s_hi(x2)] x
  [y0, y1], x1 and x2 the hull's smallest and largest x in the strip (per piece the
  tightest of its kinds; exact for each capsule). A rectangle without the scanner lies
  in the star-shaped region when its four edges do (the ray from the scanner through an
  inside point leaves it farther out, in the same beam); a strip that does not fit is
  halved down to MIN_STRIP_M. Every rectangle point lies within the strip's height of a
  crossing point, so a rectangle overshoots by at most that.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.verify.arm import device_units, segments_into
from fieldc.verify.exact import NOTHING, _pose_into

HEIGHTS = 24  # heights per link at a pose, besides its ends' and its pieces' ends'
STEP_UNITS = 1.0  # beams between neighbouring heights' segment ends, at most (refined)
MIN_DY_M = 1e-4  # heights are refined down to this far apart
EXTRA_ROWS = 1024  # crossing segments a link may add by refinement, per pose
STRIP_M = 0.25  # the proof's first strips (metres of height), halved where needed
MIN_STRIP_M = 1e-5  # strips are halved down to this (a rectangle overshoots by its height)
EPS_M = 1e-9  # what a crossing may reach beyond its field (as fieldc.verify.proof)
INSIDE = 1.0e9  # fov overshoot when the scanner lies inside a crossing rectangle
_TOL = 1e-12
N_KINDS = 3  # enclosures of one piece over a box, at most (fieldc.verify.slewcheck)


@nb.njit(cache=True, inline="always")
def _xmax_at(ax, ay, bx, by, r, y) -> float:
    """The largest x of the capsule (segment AB, radius r) on the line at height y;
    -inf where the line misses it. Its slice's ends lie on the end circles or the two
    offset segments, so the largest candidate there is exact."""
    best = -np.inf
    for cx, cy in ((ax, ay), (bx, by)):
        d = y - cy
        if abs(d) <= r * (1.0 + _TOL):
            best = max(best, cx + math.sqrt(max(r * r - d * d, 0.0)))
    dx, dy = bx - ax, by - ay
    length = math.hypot(dx, dy)
    if length > 0.0 and dy != 0.0:
        nx, ny = -dy / length, dx / length
        for side in (-r, r):
            t = (y - ay - side * ny) / dy
            if 0.0 <= t <= 1.0:
                best = max(best, ax + t * dx + side * nx)
    return best


@nb.njit(cache=True, inline="always")
def _strip_xmax(ax, ay, bx, by, r, y0, y1) -> float:
    """The largest x of the capsule within y0 <= y <= y1 (-inf: none there). The slice's
    largest x is concave in y: it peaks at the capsule's rightmost point, else at a
    strip edge."""
    lo = max(y0, min(ay, by) - r)
    hi = min(y1, max(ay, by) + r)
    if lo > hi:
        return -np.inf
    best = max(_xmax_at(ax, ay, bx, by, r, lo), _xmax_at(ax, ay, bx, by, r, hi))
    if ax > bx:
        if lo <= ay <= hi:
            best = max(best, ax + r)
    elif bx > ax:
        if lo <= by <= hi:
            best = max(best, bx + r)
    elif max(lo, min(ay, by)) <= min(hi, max(ay, by)):
        best = max(best, ax + r)
    return best


@nb.njit(cache=True, inline="always")
def _crossing(x1, x2, slew, a, b) -> tuple:
    """The crossing segment's ends (X0, X1) of a slice [x1, x2], or (inf, -inf) when no
    point of it is protected. slew: (axis x, e, rmin)."""
    axis_x, e, rmin = slew[0], slew[1], slew[2]
    r2 = x2 - axis_x
    if r2 <= 0.0 or r2 * r2 + b * b < rmin * rmin:
        return np.inf, -np.inf
    r1 = max(x1 - axis_x, 0.0)
    s_lo = math.sqrt(max(r1 * r1 + a * a, rmin * rmin) - e * e)
    s_hi = math.sqrt(max(r2 * r2 + b * b - e * e, 0.0))
    return axis_x + s_lo, axis_x + max(s_hi, s_lo)


@nb.njit(cache=True)
def _slices_at(y, seg, radius, p0, p1, is_outline, slew, a, b, scan, xs, out, k) -> tuple:
    """The crossing segments of pieces p0..p1 (and of the outline's inside) at height y,
    written into out from row k while it has room: (new k, the smallest and largest beam
    unit of their ends; inf, -inf where there is none)."""
    px, py, geo = scan[0], scan[1], scan[2]
    rot, mirror, start, res, centre = geo[0], geo[1], geo[2], geo[3], geo[4]
    amin, amax = np.inf, -np.inf
    n = 0
    for s in range(p0, p1):
        ax, ay, bx, by, r = seg[s, 0], seg[s, 1], seg[s, 2], seg[s, 3], radius[s]
        hi = _xmax_at(ax, ay, bx, by, r, y)
        if hi != -np.inf:
            lo = -_xmax_at(-ax, ay, -bx, by, r, y)
            xs[n], xs[n + 1] = lo, hi
            n += 2
    if is_outline:
        m = 0
        crossings = np.empty(p1 - p0)
        for s in range(p0, p1):
            ay, by = seg[s, 1], seg[s, 3]
            if (ay <= y) != (by <= y):
                crossings[m] = seg[s, 0] + (y - ay) * (seg[s, 2] - seg[s, 0]) / (by - ay)
                m += 1
        ordered = np.sort(crossings[:m])
        for i in range(0, m - 1, 2):
            xs[n], xs[n + 1] = ordered[i], ordered[i + 1]
            n += 2
    for i in range(0, n, 2):
        x0, x1 = _crossing(xs[i], xs[i + 1], slew, a, b)
        if x0 > x1:
            continue
        for x in (x0, x1):
            u = device_units(px, py, x, y, rot, mirror, start, res, centre)
            amin, amax = min(amin, u), max(amax, u)
        if k < out.shape[0]:
            out[k, 0], out[k, 1], out[k, 2], out[k, 3] = x0, y, x1, y
            k += 1
    return k, amin, amax


@nb.njit(cache=True)
def _pose_segments(seg, radius, first, outline, m, slew, a, b, heights, scan, out) -> int:
    """Crossing segments of link m at one pose (pieces seg[first[m]:first[m + 1]]) into
    out (k, 4); returns k. Heights: the link's lowest and highest, HEIGHTS between, its
    pieces' ends; then, between two neighbouring heights whose segments' ends differ by
    more than STEP_UNITS beams (or where only one has any), the height between them,
    down to MIN_DY_M apart, while out has room."""
    p0, p1 = first[m], first[m + 1]
    ylo, yhi = np.inf, -np.inf
    for s in range(p0, p1):
        ylo = min(ylo, min(seg[s, 1], seg[s, 3]) - radius[s])
        yhi = max(yhi, max(seg[s, 1], seg[s, 3]) + radius[s])
    xs = np.empty(4 * (p1 - p0) + 2)
    k = 0
    for q in range(2 * (p1 - p0)):
        s = p0 + q // 2
        y = seg[s, 1] if q % 2 == 0 else seg[s, 3]
        k, _, _ = _slices_at(y, seg, radius, p0, p1, outline[m], slew, a, b, scan, xs, out, k)
    size = 64
    sy0, sy1 = np.empty(size), np.empty(size)
    sa = np.empty((size, 4))
    top = 0
    y_prev = ylo
    k, lo_prev, hi_prev = _slices_at(
        ylo, seg, radius, p0, p1, outline[m], slew, a, b, scan, xs, out, k
    )
    for t in range(1, heights + 2):
        y = ylo + (yhi - ylo) * t / (heights + 1)
        k, lo_y, hi_y = _slices_at(y, seg, radius, p0, p1, outline[m], slew, a, b, scan, xs, out, k)
        sy0[0], sy1[0] = y_prev, y
        sa[0, 0], sa[0, 1], sa[0, 2], sa[0, 3] = lo_prev, hi_prev, lo_y, hi_y
        top = 1
        while top > 0 and k < out.shape[0]:
            top -= 1
            y0, y1 = sy0[top], sy1[top]
            l0, h0, l1, h1 = sa[top, 0], sa[top, 1], sa[top, 2], sa[top, 3]
            one = (l0 == np.inf) != (l1 == np.inf)
            apart = (l0 != np.inf and l1 != np.inf) and (
                abs(l0 - l1) > STEP_UNITS or abs(h0 - h1) > STEP_UNITS
            )
            if not (one or apart) or y1 - y0 <= MIN_DY_M or top + 2 > size:
                continue
            ym = 0.5 * (y0 + y1)
            k, lm, hm = _slices_at(
                ym, seg, radius, p0, p1, outline[m], slew, a, b, scan, xs, out, k
            )
            sy0[top], sy1[top] = ym, y1
            sa[top, 0], sa[top, 1], sa[top, 2], sa[top, 3] = lm, hm, l1, h1
            sy0[top + 1], sy1[top + 1] = y0, ym
            sa[top + 1, 0], sa[top + 1, 1], sa[top + 1, 2], sa[top + 1, 3] = l0, h0, lm, hm
            top += 2
        y_prev, lo_prev, hi_prev = y, lo_y, hi_y
    return k


@nb.njit(cache=True, inline="always")
def _score(req, lo, hi, error_m, fields_m, f) -> tuple:
    """(largest requirement + error - field over beams lo..hi, its beam); req reset."""
    worst, beam = -np.inf, -1
    for i in range(lo, hi + 1):
        if req[i] >= 0.0:
            e = req[i] + error_m - fields_m[f, i]
            if e > worst:
                worst, beam = e, i
        req[i] = NOTHING
    return worst, beam


@nb.njit(cache=True, parallel=True)
def _pose_excess(angles, arm, link_geo, slew, scan, error_m, fields_m, field_of_pose, n_chunks):
    base, lengths, link, va, vb, radius, first, outline = arm
    a_of, b_of = link_geo
    n_poses, n_joints = angles.shape
    n_beams = fields_m.shape[1]
    excess = np.full(n_poses, -np.inf)
    beam = np.full(n_poses, -1, dtype=np.int64)
    over = np.zeros(n_poses)
    caps = fields_m - error_m
    per = (n_poses + n_chunks - 1) // n_chunks
    most = 0
    for m in range(n_joints):
        p = first[m + 1] - first[m]
        most = max(most, (HEIGHTS + 2 + 2 * p) * (p + p // 2 + 1) + EXTRA_ROWS)
    for c in nb.prange(n_chunks):
        req = np.full(n_beams, NOTHING)
        seg = np.empty((link.shape[0], 4))
        cross = np.empty((most, 4))
        zero = np.zeros(most)
        jx, jy = np.empty(n_joints + 1), np.empty(n_joints + 1)
        cs, sn = np.empty(n_joints), np.empty(n_joints)
        for q in range(c * per, min(n_poses, (c + 1) * per)):
            segments_into(angles, q, base, lengths, link, va, vb, jx, jy, cs, sn, seg)
            f = field_of_pose[q]
            o, lo, hi = 0.0, n_beams, -1
            for m in range(n_joints):
                k = _pose_segments(
                    seg, radius, first, outline, m, slew, a_of[m], b_of[m], HEIGHTS, scan, cross
                )
                if k == 0:
                    continue
                om, lm, hm = _pose_into(req, cross[:k], zero[:k], scan, caps[f])
                o, lo, hi = max(o, om), min(lo, lm), max(hi, hm)
            over[q] = o
            excess[q], beam[q] = _score(req, lo, hi, error_m, fields_m, f)
    return excess, beam, over


@nb.njit(cache=True, inline="always")
def _rect_excess(req, x0, x1, y0, y1, scan, caps_f, error_m, fields_m, f, rect, zero) -> tuple:
    """(excess, beam, fov overshoot) of the rectangle [x0, x1] x [y0, y1]."""
    px, py = scan[0], scan[1]
    if x0 <= px <= x1 and y0 <= py <= y1:
        return np.inf, -1, INSIDE
    rect[0, 0], rect[0, 1], rect[0, 2], rect[0, 3] = x0, y0, x1, y0
    rect[1, 0], rect[1, 1], rect[1, 2], rect[1, 3] = x1, y0, x1, y1
    rect[2, 0], rect[2, 1], rect[2, 2], rect[2, 3] = x1, y1, x0, y1
    rect[3, 0], rect[3, 1], rect[3, 2], rect[3, 3] = x0, y1, x0, y0
    o, lo, hi = _pose_into(req, rect, zero, scan, caps_f)
    worst, beam = _score(req, lo, hi, error_m, fields_m, f)
    return worst, beam, o


@nb.njit(cache=True)
def _link_fits(
    seg, rad, piece, kind, p0, p1, slew, a, b, scan, error_m, fields_m, f, strip, min_strip,
    req, rect, zero,
) -> tuple:  # fmt: skip
    """Does link m's hull of enlarged pieces cross inside field f? seg[p0:p1] (radii rad)
    are capsules, piece by piece (piece: which, kind: which of up to N_KINDS enclosures of
    it the capsule belongs to); every kind's capsules hold the piece's whole body, so at a
    strip the piece reaches no farther than the least of its kinds' reaches. (fits, worst
    excess of the rectangles it ended with)."""
    ylo, yhi = np.inf, -np.inf
    for s in range(p0, p1):
        ylo = min(ylo, min(seg[s, 1], seg[s, 3]) - rad[s])
        yhi = max(yhi, max(seg[s, 1], seg[s, 3]) + rad[s])
    n0 = max(1, int(math.ceil((yhi - ylo) / strip)))
    size = n0 + 80
    st0 = np.empty(size)
    st1 = np.empty(size)
    top = 0
    for i in range(n0 - 1, -1, -1):
        st0[top] = ylo + (yhi - ylo) * i / n0
        st1[top] = ylo + (yhi - ylo) * (i + 1) / n0 if i + 1 < n0 else yhi
        top += 1
    caps_f = fields_m[f] - error_m
    worst = -np.inf
    k_hi = np.empty(N_KINDS)
    k_lo = np.empty(N_KINDS)
    while top > 0:
        top -= 1
        y0, y1 = st0[top], st1[top]
        hi = -np.inf
        lo = np.inf
        s = p0
        while s < p1:
            pid = piece[s]
            k_hi[:] = -np.inf
            k_lo[:] = np.inf
            used = 0
            while s < p1 and piece[s] == pid:
                ax, ay, bx, by, r = seg[s, 0], seg[s, 1], seg[s, 2], seg[s, 3], rad[s]
                k = kind[s]
                used |= 1 << k
                xh = _strip_xmax(ax, ay, bx, by, r, y0, y1)
                if xh != -np.inf:
                    k_hi[k] = max(k_hi[k], xh)
                    k_lo[k] = min(k_lo[k], -_strip_xmax(-ax, ay, -bx, by, r, y0, y1))
                s += 1
            ph, pl = np.inf, -np.inf
            for k in range(N_KINDS):
                if used & (1 << k):
                    ph = min(ph, k_hi[k])
                    pl = max(pl, k_lo[k])
            if ph == -np.inf or pl > ph:
                continue
            hi = max(hi, ph)
            lo = min(lo, pl)
        if hi == -np.inf:
            continue
        x0, x1 = _crossing(lo, hi, slew, a, b)
        if x0 > x1:
            continue
        ex, _, o = _rect_excess(req, x0, x1, y0, y1, scan, caps_f, error_m, fields_m, f, rect, zero)
        if ex <= EPS_M and o <= 1e-9:
            worst = max(worst, ex)
            continue
        if y1 - y0 > min_strip and top + 2 <= size:
            mid = 0.5 * (y0 + y1)
            st0[top], st1[top] = mid, y1
            st0[top + 1], st1[top + 1] = y0, mid
            top += 2
            continue
        return False, ex
    return True, worst


@nb.njit(cache=True, parallel=True)
def _boxes_fit(
    seg,
    rad,
    piece,
    kind,
    first,
    todo,
    slew,
    link_geo,
    scan,
    error_m,
    fields_m,
    field,
    strip,
    min_strip,
    n_chunks,
):
    """Per row (a box of poses): seg (n, C, 4) capsules enclosing the pieces over it, rad
    (n, C) their radii, piece and kind (C,) as _link_fits takes them, first (J + 1,) link
    m's capsules first[m]:first[m + 1]; todo (n, J) links to check -> fits (n, J) (True
    where not checked), excess (n, J)."""
    n, n_joints = todo.shape
    a_of, b_of = link_geo
    fits = np.ones((n, n_joints), dtype=np.bool_)
    worst = np.full((n, n_joints), -np.inf)
    per = (n + n_chunks - 1) // n_chunks
    for c in nb.prange(n_chunks):
        req = np.full(fields_m.shape[1], NOTHING)
        rect = np.empty((4, 4))
        zero = np.zeros(4)
        for q in range(c * per, min(n, (c + 1) * per)):
            for m in range(n_joints):
                if not todo[q, m]:
                    continue
                ok, ex = _link_fits(
                    seg[q],
                    rad[q],
                    piece,
                    kind,
                    first[m],
                    first[m + 1],
                    slew,
                    a_of[m],
                    b_of[m],
                    scan,
                    error_m,
                    fields_m,
                    field[q],
                    strip,
                    min_strip,
                    req,
                    rect,
                    zero,
                )
                fits[q, m] = ok
                worst[q, m] = ex
    return fits, worst


def link_first(link: np.ndarray, n_joints: int) -> np.ndarray:
    """(n_joints + 1,) link m's pieces are first[m]:first[m + 1] (pieces come link by link)."""
    counts = np.bincount(link, minlength=n_joints)
    return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
