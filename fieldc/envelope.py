"""Stage 4b: the envelope kernel: per-beam requirements of cells, exact and bounded.

For a tapered capsule S (the convex hull of disks A and B) and a beam's footprint W, the
largest distance from the scanner P of S within W is the largest of: the far
intersections of W's bounding rays with S (two disks and two tangent segments); and
|A-P| + r_A (likewise B) when A's direction lies in W (DESIGN section 5). On an arc the
distance peaks at the centre's direction, on a segment only at its ends, so nothing else
can be larger. With the `ray` footprint only the beam's own ray counts.

Requirements here are bare geometric distances in metres (no measurement error, no
rounding); -1 means "no part of the arm on this beam". Compiled with numba; the drivers
run cells in parallel on all cores.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.geometry import Beams, Pieces
from fieldc.sweep import hull_contains, hull_ray_far, scratch_size, zonotope_hull

NONE = -1.0  # requirement of a beam that sees nothing

# status bits of a cell
FOV_OUT = 1  # some (bounded) piece reaches outside the field of view
INSIDE = 2  # the scanner lies inside some (bounded) piece


@nb.njit(cache=True, inline="always")
def _chord(h: float) -> float:
    return 2.0 * math.sin(min(h, math.pi) * 0.5)


@nb.njit(cache=True, inline="always")
def _ray_far(px, py, ux, uy, ax, ay, ra, bx, by, rb, tang, tx) -> float:
    """Far intersection distance along the ray P + t u (t >= 0) with the tapered capsule;
    NONE if it misses. tx: (8,) tangent segment ends (q0x q0y q1x q1y for two segments)."""
    best = NONE
    wx, wy = ax - px, ay - py
    b = ux * wx + uy * wy
    disc = b * b - (wx * wx + wy * wy - ra * ra)
    if disc >= 0.0:
        t = b + math.sqrt(disc)
        if t >= 0.0 and t > best:
            best = t
    wx, wy = bx - px, by - py
    b = ux * wx + uy * wy
    disc = b * b - (wx * wx + wy * wy - rb * rb)
    if disc >= 0.0:
        t = b + math.sqrt(disc)
        if t >= 0.0 and t > best:
            best = t
    if tang:
        for k in range(2):
            q0x, q0y, q1x, q1y = tx[4 * k], tx[4 * k + 1], tx[4 * k + 2], tx[4 * k + 3]
            ex, ey = q1x - q0x, q1y - q0y
            den = ux * ey - uy * ex
            if den != 0.0:
                dx, dy = q0x - px, q0y - py
                t = (dx * ey - dy * ex) / den
                s = (dx * uy - dy * ux) / den
                if 0.0 <= s <= 1.0 and t >= 0.0 and t > best:
                    best = t
    return best


@nb.njit(cache=True, inline="always")
def _wrap(a: float) -> float:
    """Angle into (-pi, pi]."""
    two_pi = 2.0 * math.pi
    a = (a + math.pi) - two_pi * math.floor((a + math.pi) / two_pi)  # [0, 2 pi)
    if a <= 0.0:
        a += two_pi
    return a - math.pi


@nb.njit(cache=True, inline="always")
def _reach_bound(x, y, v_norm, m, jx, jy, own) -> float:
    """Displacement bound of the point (x, y) of link m (|v| = v_norm from its joint) over
    the cell, from the actual distances to the joints at the centre pose.

    Move the joints one at a time, distal first: turning joint j by at most h_j moves the
    point by at most chord(h_j) * rho_j, where rho_j bounds the distance from joint j to
    the point while the joints after j take any value of the cell:
    rho_m = |v|, rho_j = |x - J_j(c)| + sum_{k>j} chord(h_k) rho_k.
    The bound is sum_j chord(h_j) rho_j; like the chain bound it is convex along a piece.
    """
    d = own[m] * v_norm
    for j in range(m - 1, -1, -1):
        rho = math.hypot(x - jx[j], y - jy[j]) + d
        d += own[j] * rho
    return d


@nb.njit(cache=True, inline="always")
def _device_span(alpha0, lo, hi, rot, mirror, mid):
    """Plane-angle span [alpha0 + lo, alpha0 + hi] as device angles near mid."""
    if mirror > 0.0:
        dlo = alpha0 + lo - rot
        dhi = alpha0 + hi - rot
    else:
        dlo = rot - (alpha0 + hi)
        dhi = rot - (alpha0 + lo)
    shift = _wrap(0.5 * (dlo + dhi) - mid) - (0.5 * (dlo + dhi) - mid)
    return dlo + shift, dhi + shift


@nb.njit(cache=True, inline="always")
def _device_angle(x, y, px, py, rot, mirror, mid):
    a = (math.atan2(y - py, x - px) - rot) * mirror
    return a + _wrap(a - mid) - (a - mid)


@nb.njit(cache=True, inline="always")
def _beam_range(dlo, dhi, start, step, nb_, wedge):
    """Beams whose footprint may meet the device-angle span (one extra each side)."""
    if wedge:
        i0 = int(math.ceil((dlo - start) / step - 0.5)) - 1
        i1 = int(math.floor((dhi - start) / step + 0.5)) + 1
    else:
        i0 = int(math.ceil((dlo - start) / step)) - 1
        i1 = int(math.floor((dhi - start) / step)) + 1
    return max(i0, 0), min(i1, nb_ - 1)


@nb.njit(cache=True)
def _cell_requirements(
    c,
    h,
    bounded,
    link,
    va,
    vb,
    r0,
    n_joints,
    lengths,
    base,
    px,
    py,
    start,
    step,
    nb_,
    rot,
    mirror,
    wedge,
    ub,
    uc,
    buf,
    who,
    work,
    sc,
    cand,
):
    """Requirements of one cell into buf (n_beams,), NONE where nothing; who[i] = piece
    that set buf[i]. work: (n_pieces, n_joints) out, each joint's share of each piece's
    bound; sc: (9, k) scratch (see _scratch); cand: (n_beams,) scratch, all NONE on entry and exit.
    Returns (lo, hi, status, near): the beam range written (buf outside it is untouched
    and must already be NONE), status bits, and the nearest distance from P to any
    piece (exact geometry when not bounded).

    Not bounded: the pieces at the pose c, exactly. Bounded: every pose of the box
    c +- h; per piece and beam the smaller of two valid bounds: the tapered capsule of
    DESIGN section 5 (with the tighter of two Lipschitz radii) and the first-order hull
    of fieldc.sweep."""
    phi = sc[5, :n_joints]
    jx = sc[6, : n_joints + 1]
    jy = sc[6, n_joints + 1 : 2 * n_joints + 2]
    dcum = sc[5, n_joints : 2 * n_joints + 1]  # dcum[m] = D_{m-1}
    chords = sc[5, 2 * n_joints + 1 : 3 * n_joints + 1]
    own = sc[5, 3 * n_joints + 1 : 4 * n_joints + 1]  # chord(h_j) of each joint alone
    jx[0], jy[0] = base[0], base[1]
    acc = 0.0
    hacc = 0.0
    dcum[0] = 0.0
    for m in range(n_joints):
        acc += c[m]
        phi[m] = acc
        jx[m + 1] = jx[m] + lengths[m] * math.cos(acc)
        jy[m + 1] = jy[m] + lengths[m] * math.sin(acc)
        hacc += h[m]
        chords[m] = _chord(hacc) if bounded else 0.0
        own[m] = _chord(h[m]) if bounded else 0.0
        dcum[m + 1] = dcum[m] + lengths[m] * chords[m]
    mid = start + 0.5 * (nb_ - 1) * step
    ext_lo = start - 0.5 * step
    ext_hi = start + (nb_ - 0.5) * step
    lo_all = nb_
    hi_all = -1
    status = 0
    near = np.inf
    tx = np.empty(8)
    hx = sc[7]
    hy = sc[8]
    for s in range(link.shape[0]):
        m = link[s]
        cs, sn = math.cos(phi[m]), math.sin(phi[m])
        ax = jx[m] + cs * va[s, 0] - sn * va[s, 1]
        ay = jy[m] + sn * va[s, 0] + cs * va[s, 1]
        bx = jx[m] + cs * vb[s, 0] - sn * vb[s, 1]
        by = jy[m] + sn * vb[s, 0] + cs * vb[s, 1]
        na = math.hypot(va[s, 0], va[s, 1])
        nb2 = math.hypot(vb[s, 0], vb[s, 1])
        # -- bound 1: tapered capsule; two valid Lipschitz radii, one of them for both
        # ends keeps the radius along the piece below the interpolation of its ends
        ra = r0[s] + dcum[m] + na * chords[m]
        rb = r0[s] + dcum[m] + nb2 * chords[m]
        if bounded:
            da_ = _reach_bound(ax, ay, na, m, jx, jy, own)
            db_ = _reach_bound(bx, by, nb2, m, jx, jy, own)
            if max(da_, db_) < max(ra, rb) - r0[s]:
                ra, rb = r0[s] + da_, r0[s] + db_
            for j in range(n_joints):
                work[s, j] = 0.0
                if j <= m:
                    work[s, j] = h[j] * max(
                        math.hypot(ax - jx[j], ay - jy[j]), math.hypot(bx - jx[j], by - jy[j])
                    )
        # outer tangent segments (absent when one disk contains the other)
        ex, ey = bx - ax, by - ay
        d = math.hypot(ex, ey)
        tang = d > abs(ra - rb) and d > 0.0
        if tang:
            ex /= d
            ey /= d
            cg = (ra - rb) / d
            sg = math.sqrt(max(0.0, 1.0 - cg * cg))
            for k in range(2):
                sgn = 1.0 if k == 0 else -1.0
                nx = cg * ex - sgn * sg * ey
                ny = cg * ey + sgn * sg * ex
                tx[4 * k] = ax + ra * nx
                tx[4 * k + 1] = ay + ra * ny
                tx[4 * k + 2] = bx + rb * nx
                tx[4 * k + 3] = by + rb * ny
        da = math.hypot(ax - px, ay - py)
        db = math.hypot(bx - px, by - py)
        dist = min(da - ra, db - rb)
        inside = dist <= 0.0
        if tang:
            for k in range(2):
                q0x, q0y, q1x, q1y = tx[4 * k], tx[4 * k + 1], tx[4 * k + 2], tx[4 * k + 3]
                sx, sy = q1x - q0x, q1y - q0y
                ll = sx * sx + sy * sy
                t = ((px - q0x) * sx + (py - q0y) * sy) / ll if ll > 0.0 else 0.0
                t = min(1.0, max(0.0, t))
                dist = min(dist, math.hypot(q0x + t * sx - px, q0y + t * sy - py))
            # inside the convex quadrilateral T1a T1b T2b T2a?
            qx = (tx[0], tx[2], tx[6], tx[4])
            qy = (tx[1], tx[3], tx[7], tx[5])
            pos = 0
            neg = 0
            for k in range(4):
                k1 = (k + 1) % 4
                cr = (qx[k1] - qx[k]) * (py - qy[k]) - (qy[k1] - qy[k]) * (px - qx[k])
                if cr > 0.0:
                    pos += 1
                elif cr < 0.0:
                    neg += 1
            if pos == 0 or neg == 0:
                inside = True
        near = min(near, max(0.0, dist))
        caps_ok = not inside
        ci0, ci1 = 0, -1
        aa = math.atan2(ay - py, ax - px)
        ab = math.atan2(by - py, bx - px)
        if caps_ok:
            ba = math.asin(min(1.0, ra / da))
            bb = math.asin(min(1.0, rb / db))
            dab = _wrap(ab - aa)
            dlo, dhi = _device_span(aa, min(-ba, dab - bb), max(ba, dab + bb), rot, mirror, mid)
            caps_ok = dlo >= ext_lo and dhi <= ext_hi
            ci0, ci1 = _beam_range(dlo, dhi, start, step, nb_, wedge)
        # -- bound 2: the first-order hull (cells only)
        zono_ok = False
        z_inside = False
        nh = 0
        rz = 0.0
        zi0, zi1 = 0, -1
        if bounded:
            nh, e = zonotope_hull(ax, ay, bx, by, na, nb2, m, jx, jy, h, lengths, sc, hx, hy)
            rz = r0[s] + e
            z_inside = hull_contains(px, py, hx, hy, nh, rz)
            if not z_inside:
                a0 = math.atan2(hy[0] - py, hx[0] - px)
                zlo, zhi = 0.0, 0.0
                for k in range(nh):
                    dk = math.hypot(hx[k] - px, hy[k] - py)
                    bk = math.asin(min(1.0, rz / dk))
                    rel = _wrap(math.atan2(hy[k] - py, hx[k] - px) - a0)
                    if k == 0 or rel - bk < zlo:
                        zlo = rel - bk
                    if k == 0 or rel + bk > zhi:
                        zhi = rel + bk
                dlo, dhi = _device_span(a0, zlo, zhi, rot, mirror, mid)
                zono_ok = dlo >= ext_lo and dhi <= ext_hi
                zi0, zi1 = _beam_range(dlo, dhi, start, step, nb_, wedge)
        if not caps_ok and not zono_ok:
            status |= FOV_OUT
            if inside and (z_inside or not bounded):
                status |= INSIDE
            continue
        if caps_ok and zono_ok:
            i0, i1 = max(ci0, zi0), min(ci1, zi1)
        elif caps_ok:
            i0, i1 = ci0, ci1
        else:
            i0, i1 = zi0, zi1
        if i1 < i0:
            continue
        lo_all = min(lo_all, i0)
        hi_all = max(hi_all, i1)
        if wedge:
            # far points of disks whose direction lies in a beam's wedge
            ia, ib = -10, -10
            if caps_ok:
                ia = (
                    int(
                        math.floor(
                            (_device_angle(ax, ay, px, py, rot, mirror, mid) - start) / step + 0.5
                        )
                    )
                    if da > 0.0
                    else -10
                )
                ib = (
                    int(
                        math.floor(
                            (_device_angle(bx, by, px, py, rot, mirror, mid) - start) / step + 0.5
                        )
                    )
                    if db > 0.0
                    else -10
                )
            if zono_ok:
                for k in range(nh):
                    dk = math.hypot(hx[k] - px, hy[k] - py)
                    if dk > 0.0:
                        ik = int(
                            math.floor(
                                (_device_angle(hx[k], hy[k], px, py, rot, mirror, mid) - start)
                                / step
                                + 0.5
                            )
                        )
                        if i0 <= ik <= i1 and dk + rz > cand[ik]:
                            cand[ik] = dk + rz
            pc = _ray_far(px, py, ub[i0, 0], ub[i0, 1], ax, ay, ra, bx, by, rb, tang, tx)
            pz = hull_ray_far(px, py, ub[i0, 0], ub[i0, 1], hx, hy, nh, rz) if zono_ok else 0.0
            for i in range(i0, i1 + 1):
                v = np.inf
                if caps_ok:
                    nc = _ray_far(
                        px, py, ub[i + 1, 0], ub[i + 1, 1], ax, ay, ra, bx, by, rb, tang, tx
                    )
                    vc = max(pc, nc)
                    if i == ia:
                        vc = max(vc, da + ra)
                    if i == ib:
                        vc = max(vc, db + rb)
                    v = vc
                    pc = nc
                if zono_ok:
                    nz = hull_ray_far(px, py, ub[i + 1, 0], ub[i + 1, 1], hx, hy, nh, rz)
                    vz = max(pz, nz, cand[i])
                    cand[i] = NONE
                    v = min(v, vz)
                    pz = nz
                if v > buf[i]:
                    buf[i] = v
                    who[i] = s
        else:
            for i in range(i0, i1 + 1):
                v = np.inf
                if caps_ok:
                    v = _ray_far(px, py, uc[i, 0], uc[i, 1], ax, ay, ra, bx, by, rb, tang, tx)
                if zono_ok:
                    v = min(v, hull_ray_far(px, py, uc[i, 0], uc[i, 1], hx, hy, nh, rz))
                if v > buf[i]:
                    buf[i] = v
                    who[i] = s
    return lo_all, hi_all, status, near


@nb.njit(cache=True)
def _scratch(nb_, n_pieces, n_joints):
    """Per-thread buffers of _cell_requirements: buf, who, work, sc, cand."""
    k = max(scratch_size(n_joints), 4 * n_joints + 2)
    return (
        np.full(nb_, NONE),
        np.zeros(nb_, dtype=np.int64),
        np.zeros((n_pieces, n_joints)),
        np.zeros((9, k)),
        np.full(nb_, NONE),
    )


@nb.njit(cache=True, parallel=True)
def _exact_pass(
    centres,
    group,
    n_groups,
    link,
    va,
    vb,
    r0,
    lengths,
    base,
    px,
    py,
    start,
    step,
    nb_,
    rot,
    mirror,
    wedge,
    ub,
    uc,
    n_chunks,
):
    """Exact requirements at cell centres, max-reduced per group: (n_groups, n_beams);
    per cell: status bits, nearest distance, largest requirement."""
    n, n_joints = centres.shape
    out = np.full((n_chunks, n_groups, nb_), NONE)
    status = np.zeros(n, dtype=np.int64)
    near = np.empty(n)
    far = np.empty(n)
    zero = np.zeros(n_joints)
    for t in nb.prange(n_chunks):
        buf, who, work, sc, cand = _scratch(nb_, link.shape[0], n_joints)
        for k in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            lo, hi, st, nr = _cell_requirements(
                centres[k],
                zero,
                False,
                link,
                va,
                vb,
                r0,
                n_joints,
                lengths,
                base,
                px,
                py,
                start,
                step,
                nb_,
                rot,
                mirror,
                wedge,
                ub,
                uc,
                buf,
                who,
                work,
                sc,
                cand,
            )
            status[k] = st
            near[k] = nr
            g = group[k]
            mx = NONE
            for i in range(lo, hi + 1):
                v = buf[i]
                if v > out[t, g, i]:
                    out[t, g, i] = v
                if v > mx:
                    mx = v
                buf[i] = NONE
            far[k] = mx
    res = np.full((n_groups, nb_), NONE)
    for t in range(n_chunks):
        for g in range(n_groups):
            for i in range(nb_):
                if out[t, g, i] > res[g, i]:
                    res[g, i] = out[t, g, i]
    return res, status, near, far


@nb.njit(cache=True, parallel=True)
def _exact_cells(
    centres,
    link,
    va,
    vb,
    r0,
    lengths,
    base,
    px,
    py,
    start,
    step,
    nb_,
    rot,
    mirror,
    wedge,
    ub,
    uc,
    n_chunks,
):
    """Exact requirements of every pose: (n, n_beams) float32 metres, NONE = nothing."""
    n, n_joints = centres.shape
    res = np.full((n, nb_), np.float32(NONE))
    zero = np.zeros(n_joints)
    for t in nb.prange(n_chunks):
        buf, who, work, sc, cand = _scratch(nb_, link.shape[0], n_joints)
        for k in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            lo, hi, _, _ = _cell_requirements(
                centres[k],
                zero,
                False,
                link,
                va,
                vb,
                r0,
                n_joints,
                lengths,
                base,
                px,
                py,
                start,
                step,
                nb_,
                rot,
                mirror,
                wedge,
                ub,
                uc,
                buf,
                who,
                work,
                sc,
                cand,
            )
            for i in range(lo, hi + 1):
                res[k, i] = buf[i]
                buf[i] = NONE
    return res


@nb.njit(cache=True, parallel=True)
def _bounded_pass(
    centres,
    halves,
    group,
    n_groups,
    lower,
    tol,
    accept_all,
    link,
    va,
    vb,
    r0,
    lever,
    lengths,
    base,
    px,
    py,
    start,
    step,
    nb_,
    rot,
    mirror,
    wedge,
    ub,
    uc,
    n_chunks,
):
    """Bounded requirements of cells (every pose of the cell's box). A cell whose bound
    exceeds its group's lower bound by more than tol on some beam, or leaves the field
    of view, is rejected and gets the joint to split; otherwise it is folded into its
    group's field. accept_all folds every cell that stays in the field of view.
    Returns fields (n_groups, n_beams), reject (n,) bool, split_joint (n,), status (n,)."""
    n, n_joints = centres.shape
    out = np.full((n_chunks, n_groups, nb_), NONE)
    reject = np.zeros(n, dtype=np.bool_)
    split = np.zeros(n, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    for t in nb.prange(n_chunks):
        buf, who, work, sc, cand = _scratch(nb_, link.shape[0], n_joints)
        delta = np.empty(link.shape[0])
        for k in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            lo, hi, st, _ = _cell_requirements(
                centres[k],
                halves[k],
                True,
                link,
                va,
                vb,
                r0,
                n_joints,
                lengths,
                base,
                px,
                py,
                start,
                step,
                nb_,
                rot,
                mirror,
                wedge,
                ub,
                uc,
                buf,
                who,
                work,
                sc,
                cand,
            )
            status[k] = st
            g = group[k]
            worst = -1
            worst_delta = -1.0
            for s in range(link.shape[0]):
                tot = 0.0
                for j in range(n_joints):
                    tot += work[s, j]
                delta[s] = tot
            if st != 0:
                # out of the field of view: shrink the piece that moves most
                for s in range(link.shape[0]):
                    if delta[s] > worst_delta:
                        worst_delta = delta[s]
                        worst = s
            elif not accept_all:
                for i in range(lo, hi + 1):
                    if buf[i] > lower[g, i] + tol:
                        s = who[i]
                        if delta[s] > worst_delta:
                            worst_delta = delta[s]
                            worst = s
            if worst >= 0:
                reject[k] = True
                best = -1.0
                for j in range(n_joints):
                    contrib = work[worst, j]
                    if contrib > best:
                        best = contrib
                        split[k] = j
            else:
                for i in range(lo, hi + 1):
                    if buf[i] > out[t, g, i]:
                        out[t, g, i] = buf[i]
            for i in range(lo, hi + 1):
                buf[i] = NONE
    res = np.full((n_groups, nb_), NONE)
    for t in range(n_chunks):
        for g in range(n_groups):
            for i in range(nb_):
                if out[t, g, i] > res[g, i]:
                    res[g, i] = out[t, g, i]
    return res, reject, split, status


def _n_chunks(n: int) -> int:
    return max(1, min(n, 8 * nb.get_num_threads()))


def _lengths(pieces_machine_lengths: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(pieces_machine_lengths, dtype=np.float64)


class Kernel:
    """The envelope kernel bound to one machine's pieces and beams."""

    def __init__(self, pieces: Pieces, beams: Beams, lengths_m: np.ndarray, base_m):
        self.pieces = pieces
        self.beams = beams
        self.lengths = _lengths(lengths_m)
        self.base = np.asarray(base_m, dtype=np.float64)
        self._geo = (
            beams.position_m[0],
            beams.position_m[1],
            beams.start_rad,
            beams.step_rad,
            beams.n,
            beams.rotation_rad,
            beams.mirror,
            beams.wedge,
            np.ascontiguousarray(beams.boundary_dirs()),
            np.ascontiguousarray(beams.centre_dirs()),
        )

    def exact(self, centres_deg: np.ndarray, group: np.ndarray, n_groups: int):
        """Exact requirements at poses, per group.

        centres_deg: (n, n_joints) degrees; group: (n,) int64 in [0, n_groups).
        Returns lower (n_groups, n_beams) metres (NONE = nothing), status (n,) int bits,
        near (n,) metres, far (n,) metres (largest requirement of each pose)."""
        p = self.pieces
        c = np.ascontiguousarray(np.radians(centres_deg), dtype=np.float64)
        g = np.ascontiguousarray(group, dtype=np.int64)
        return _exact_pass(
            c,
            g,
            n_groups,
            p.link,
            p.va_m,
            p.vb_m,
            p.r0_m,
            self.lengths,
            self.base,
            *self._geo,
            _n_chunks(len(c)),
        )

    def exact_cells(self, centres_deg: np.ndarray) -> np.ndarray:
        """Exact requirement of each pose on each beam: (n, n_beams) float32 metres,
        NONE (-1) where the beam sees nothing. Memory n * n_beams * 4 bytes: chunk it."""
        p = self.pieces
        c = np.ascontiguousarray(np.radians(centres_deg), dtype=np.float64)
        return _exact_cells(
            c,
            p.link,
            p.va_m,
            p.vb_m,
            p.r0_m,
            self.lengths,
            self.base,
            *self._geo,
            _n_chunks(len(c)),
        )

    def bounded(
        self,
        centres_deg: np.ndarray,
        halves_deg: np.ndarray,
        group: np.ndarray,
        lower: np.ndarray,
        tol_m: float,
        accept_all: bool = False,
    ):
        """Bounded requirements of cells (centres_deg, halves_deg: (n, n_joints) degrees).

        Returns fields (n_groups, n_beams) metres from the accepted cells, reject (n,) bool,
        split_joint (n,) int, status (n,) int bits."""
        p = self.pieces
        c = np.ascontiguousarray(np.radians(centres_deg), dtype=np.float64)
        h = np.ascontiguousarray(np.radians(halves_deg), dtype=np.float64)
        g = np.ascontiguousarray(group, dtype=np.int64)
        lw = np.ascontiguousarray(lower, dtype=np.float64)
        return _bounded_pass(
            c,
            h,
            g,
            lw.shape[0],
            lw,
            float(tol_m),
            bool(accept_all),
            p.link,
            p.va_m,
            p.vb_m,
            p.r0_m,
            p.lever_m,
            self.lengths,
            self.base,
            *self._geo,
            _n_chunks(len(c)),
        )
