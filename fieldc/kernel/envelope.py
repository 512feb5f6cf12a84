"""Stage 4: the envelope kernel: per-beam requirements of poses (exact) and of cells
(bounded: every pose of a box of joint angles).

Requirements are bare geometric distances in metres (no measurement error, no
rounding); NONE (-1) means "no part of the arm on this beam". Per piece (fieldc.kernel.geometry)
and beam a cell's requirement is the smaller of two valid bounds of the piece's swept
region: the tapered capsule of docs/proof.md (fieldc.kernel.capsule; its radii the tighter
of two Lipschitz bounds) and the first-order hull (fieldc.kernel.sweep). The smaller of two
upper bounds of the same quantity is an upper bound.

Compiled with numba; the drivers run cells in parallel on all cores and reduce per group.
`arm` bundles (link, va, vb, r0, lengths, base, |va| and |vb|) and `geo` the scanner
(fieldc.kernel.footprint).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.kernel import capsule, sweep
from fieldc.kernel.footprint import beam_of_angle, beam_range, in_view
from fieldc.kernel.geo import geo_of
from fieldc.kernel.geometry import Beams, Pieces

NONE = capsule.NONE

# status bits of a cell
FOV_OUT = 1  # some (bounded) piece reaches outside the field of view
INSIDE = 2  # the scanner lies inside some (bounded) piece
# a bounded pass passes over a piece that stays below its group's floor less this on every
# beam of its capsule (see _bounded_pass): far above the rounding of any bound
KEEP_SLACK_M = 1e-6


@nb.njit(cache=True, inline="always")
def _chord(h: float) -> float:
    return 2.0 * math.sin(min(h, math.pi) * 0.5)


@nb.njit(cache=True, inline="always")
def _reach_bound(v_norm, m, dj, own) -> float:
    """Displacement bound of a point X of link m (|v| = v_norm from its joint) over the
    cell, from the actual distances dj[j] = |X - J_j(c)| (math.hypot) to the joints at
    the centre pose.

    Move the joints one at a time, distal first: turning joint j by at most h_j moves the
    point by at most chord(h_j) * rho_j, where rho_j bounds the distance from joint j to
    the point while the joints after j take any value of the cell:
    rho_m = |v|, rho_j = |x - J_j(c)| + sum_{k>j} chord(h_k) rho_k.
    The bound is sum_j chord(h_j) rho_j; like the chain bound it is convex along a piece.
    """
    d = own[m] * v_norm
    for j in range(m - 1, -1, -1):
        rho = dj[j] + d
        d += own[j] * rho
    return d


@nb.njit(cache=True)
def _sc(n_joints):
    """The kinematics and hull scratch of one thread: (22, k) (see _kinematics,
    sweep.zonotope_hull, _cell_requirements)."""
    return np.zeros((22, max(sweep.scratch_size(n_joints), 4 * n_joints + 2)))


@nb.njit(cache=True)
def _scratch(n_beams, n_pieces, n_joints):
    """Per-thread buffers of _cell_requirements: buf, who, work, sc, cand, piece_c,
    piece_z, per-piece capsule data (n_pieces, 17) float and (n_pieces, 7) int, the visit
    order (n_pieces,), +inf (n_beams,) and the skip gate (n_beams,) (see there)."""
    return (
        np.full(n_beams, NONE),
        np.zeros(n_beams, dtype=np.int64),
        np.zeros((n_pieces, n_joints)),
        _sc(n_joints),
        np.full(n_beams, NONE),
        np.full(n_beams, NONE),
        np.full(n_beams, NONE),
        np.zeros((n_pieces, 17)),
        np.zeros((n_pieces, 7), dtype=np.int64),
        np.zeros(n_pieces, dtype=np.int64),
        np.full(n_beams, np.inf),
        np.full(n_beams, NONE),
    )


@nb.njit(cache=True)
def _kinematics(c, h, bounded, lengths, base, sc, n_joints):
    """Forward kinematics at the centre c and the Lipschitz chord factors; views of sc:
    phi (link angles), jx, jy (joint positions), dcum (D_{m-1}), chords (of H_m), own
    (of h_m), cs, sn (cos and sin of phi)."""
    phi = sc[5, :n_joints]
    dcum = sc[5, n_joints : 2 * n_joints + 1]
    chords = sc[5, 2 * n_joints + 1 : 3 * n_joints + 1]
    own = sc[5, 3 * n_joints + 1 : 4 * n_joints + 1]
    jx = sc[6, : n_joints + 1]
    jy = sc[6, n_joints + 1 : 2 * n_joints + 2]
    cs = sc[9, 8 : 8 + n_joints]
    sn = sc[9, 8 + n_joints : 8 + 2 * n_joints]
    jx[0], jy[0] = base[0], base[1]
    acc = 0.0
    hacc = 0.0
    dcum[0] = 0.0
    for m in range(n_joints):
        acc += c[m]
        phi[m] = acc
        cs[m] = math.cos(acc)
        sn[m] = math.sin(acc)
        jx[m + 1] = jx[m] + lengths[m] * cs[m]
        jy[m + 1] = jy[m] + lengths[m] * sn[m]
        hacc += h[m]
        chords[m] = _chord(hacc) if bounded else 0.0
        own[m] = _chord(h[m]) if bounded else 0.0
        dcum[m + 1] = dcum[m] + lengths[m] * chords[m]
    return phi, jx, jy, dcum, chords, own, cs, sn


@nb.njit(cache=True)
def piece_capsule(s, h, bounded, arm, kin, sc):
    """Piece s at the centre pose (kin: _kinematics) and its capsule radii over the cell:
    (ax, ay, ra, bx, by, rb). Two valid Lipschitz radii; one of them for both ends keeps
    the radius along the piece below the interpolation of its ends (both are convex).
    Bounded: sc[18, j], sc[19, j] = |A - J_j|, |B - J_j| for the joints j <= link[s]."""
    link, r0, norms = arm[0], arm[3], arm[6]
    va, vb = arm[1], arm[2]
    _, jx, jy, dcum, chords, own, cos_, sin_ = kin
    m = link[s]
    cs, sn = cos_[m], sin_[m]
    ax = jx[m] + cs * va[s, 0] - sn * va[s, 1]
    ay = jy[m] + sn * va[s, 0] + cs * va[s, 1]
    bx = jx[m] + cs * vb[s, 0] - sn * vb[s, 1]
    by = jy[m] + sn * vb[s, 0] + cs * vb[s, 1]
    na = norms[s, 0]
    nb2 = norms[s, 1]
    ra = r0[s] + dcum[m] + na * chords[m]
    rb = r0[s] + dcum[m] + nb2 * chords[m]
    if bounded:
        ha, hb = sc[18], sc[19]
        for j in range(m + 1):
            ha[j] = math.hypot(ax - jx[j], ay - jy[j])
            hb[j] = math.hypot(bx - jx[j], by - jy[j])
        da = _reach_bound(na, m, ha, own)
        db = _reach_bound(nb2, m, hb, own)
        if max(da, db) < max(ra, rb) - r0[s]:
            ra, rb = r0[s] + da, r0[s] + db
    return ax, ay, ra, bx, by, rb


@nb.njit(cache=True)
def _norms(va, vb):
    """|va|, |vb| of each piece (math.hypot): (n_pieces, 2)."""
    out = np.empty((va.shape[0], 2))
    for s in range(va.shape[0]):
        out[s, 0] = math.hypot(va[s, 0], va[s, 1])
        out[s, 1] = math.hypot(vb[s, 0], vb[s, 1])
    return out


ALL, ARM, LAST = 0, 1, 2  # the pieces _pieces_into takes: all, all but the last link's, its


@nb.njit(cache=True)
def _cell_requirements(c, h, bounded, arm, geo, ub, uc, scratch, enough, want_near):
    """Requirements of one cell (bounded) or pose (not bounded) into buf: _pieces_into of
    all pieces (see there), none passed over for a floor (keep -inf)."""
    never = np.full(geo[4], -np.inf)
    return _pieces_into(c, h, bounded, arm, geo, ub, uc, scratch, enough, never, want_near,
                        ALL, geo[4], -1)  # fmt: skip


@nb.njit(cache=True)
def _memo(n_beams, n_joints):
    """A thread's memo of _requirements: key (2 n_joints + 2,) float64 (the centre's and
    the half-widths' joints, the tag, the nearest distance), values (n_beams,), who
    (n_beams,) int64, ints (4,) int64 (valid, lo, hi, status)."""
    return (
        np.zeros(2 * n_joints + 2),
        np.full(n_beams, NONE),
        np.zeros(n_beams, dtype=np.int64),
        np.zeros(4, dtype=np.int64),
    )


@nb.njit(cache=True)
def _requirements(c, h, bounded, arm, geo, ub, uc, scratch, enough, keep, want_near, memo,
                  tag):  # fmt: skip
    """_cell_requirements, the pieces of every link but the last taken from memo when the
    cell memo last saw had the same centre and half-widths on the joints before the last
    and the same tag (a bounded pass's group, whose `enough` those pieces' bounds depend
    on): those pieces depend on nothing else, and in a C-ordered grid they repeat along
    the last joint. The same results bit for bit (buf, who where buf holds a value,
    work, status, near); a pass keeps one memo per thread (_memo)."""
    key, vals, whos, ints = memo
    n_j = c.shape[0]
    last = n_j - 1
    hit = ints[0] != 0 and key[2 * n_j] == tag
    j = 0
    while hit and j < last:
        hit = key[j] == c[j] and key[n_j + j] == h[j]
        j += 1
    buf, who = scratch[0], scratch[1]
    if hit:
        lo, hi, st, nr = ints[1], ints[2], ints[3], key[2 * n_j + 1]
        for i in range(lo, hi + 1):
            buf[i] = vals[i]
            who[i] = whos[i]
    else:
        lo, hi, st, nr = _pieces_into(c, h, bounded, arm, geo, ub, uc, scratch, enough, keep,
                                      want_near, ARM, geo[4], -1)  # fmt: skip
        for j in range(last):
            key[j] = c[j]
            key[n_j + j] = h[j]
        key[2 * n_j] = tag
        key[2 * n_j + 1] = nr
        for i in range(lo, hi + 1):
            vals[i] = buf[i]
            whos[i] = who[i]
        ints[0], ints[1], ints[2], ints[3] = 1, lo, hi, st
    lo2, hi2, st2, nr2 = _pieces_into(c, h, bounded, arm, geo, ub, uc, scratch, enough, keep,
                                      want_near, LAST, lo, hi)  # fmt: skip
    return lo2, hi2, st | st2, min(nr, nr2)


@nb.njit(cache=True)
def _pieces_into(c, h, bounded, arm, geo, ub, uc, scratch, enough, keep, want_near, part, lo0,
                 hi0):  # fmt: skip
    """Requirements of one cell (bounded) or pose (not bounded) into buf (n_beams,),
    NONE where nothing; who[i] = the piece that set buf[i] (the first in piece order
    among equal values); work[s, j] = joint j's share of piece s's displacement. buf,
    cand, piece_c, piece_z are all NONE on entry; buf is NONE outside the returned range
    on exit, the others everywhere.
    enough: (n_beams,) a piece whose capsule bound is at most this on all its beams
    skips the (costlier) hull bound; the cell's acceptance against lower + tolerance
    cannot change by it (pass -inf everywhere to always take the smaller bound).
    keep: (n_beams,) a piece whose far bound stays below this on every beam of its
    capsule is passed over as if earlier pieces held more there (-inf: none is).
    Returns (lo, hi, status, near): the beam range written, status bits, and the
    nearest distance from P to any piece (inf unless want_near).
    part: the pieces taken, ALL, ARM (those of every link but the last) or LAST (the
    last link's); lo0..hi0 (n_beams, -1 for none): where buf already holds other pieces'
    maxima (who theirs), folded into as if those pieces came first. Split into parts the
    results are the same: buf is their maximum either way (ties to the first piece).

    The pieces are visited farthest capsule first (the order changes no result: max and
    min are exact, ties go to the lower piece); a beam where a piece's capsule provably
    stays below what earlier pieces wrote (capsule.far_bound) cannot change buf or who
    and is not computed, unless its capsule value could still decide `enough`."""
    buf, who, work, sc, cand, piece_c, piece_z, pdat, pint, order, always, above = scratch
    link, va, vb, r0, lengths, base, norms = arm
    n_joints = len(lengths)
    n_pieces = link.shape[0]
    kin = _kinematics(c, h, bounded, lengths, base, sc, n_joints)
    jx, jy = kin[1], kin[2]
    px, py = geo[0], geo[1]
    lo_all, hi_all = lo0, hi0
    status = 0
    near = np.inf
    hx, hy = sc[7], sc[8]
    ha, hb = sc[18], sc[19]
    last = n_joints - 1
    n_sel = 0
    # the capsules: their geometry, far bounds and the visit order (insertion sort)
    for s in range(n_pieces):
        m = link[s]
        if (part == ARM and m == last) or (part == LAST and m != last):
            continue
        ax, ay, ra, bx, by, rb = piece_capsule(s, h, bounded, arm, kin, sc)
        if bounded:
            for j in range(n_joints):
                work[s, j] = 0.0
                if j <= m:
                    work[s, j] = h[j] * max(ha[j], hb[j])
        d = pdat[s]
        d[0], d[1], d[2], d[3], d[4], d[5] = ax, ay, ra, bx, by, rb
        tx = d[6:14]
        # bound 1: the tapered capsule (exact geometry when not bounded)
        wax, way, wbx, wby = ax - px, ay - py, bx - px, by - py
        da, db = math.hypot(wax, way), math.hypot(wbx, wby)
        tang, inside, dist = capsule.setup_at(ax, ay, ra, bx, by, rb, px, py, tx, da, db,
                                              want_near)  # fmt: skip
        near = min(near, dist)
        caps_ok = not inside
        ci0, ci1 = 0, -1
        ia, ib = -10, -10
        far = np.inf
        if caps_ok:
            aa, ab = math.atan2(way, wax), math.atan2(wby, wbx)
            dlo, dhi = capsule.span_at(ra, rb, da, db, aa, ab, geo)
            caps_ok = in_view(dlo, dhi, geo)
            ci0, ci1 = beam_range(dlo, dhi, geo)
            if caps_ok:
                far = capsule.far_bound(da + ra, db + rb, tang, tx, px, py)
                ia = beam_of_angle(aa, geo) if (ax != px or ay != py) else -10
                ib = beam_of_angle(ab, geo) if (bx != px or by != py) else -10
        if not bounded:  # the exact pose's status and range need no hull
            if not caps_ok:
                status |= FOV_OUT
                if inside:
                    status |= INSIDE
            elif ci1 >= ci0:
                lo_all = min(lo_all, ci0)
                hi_all = max(hi_all, ci1)
        d[14], d[15], d[16] = far, da + ra, db + rb
        q = pint[s]
        q[0], q[1], q[2], q[3], q[4], q[5], q[6] = tang, inside, caps_ok, ci0, ci1, ia, ib
        k = n_sel
        while k > 0 and pdat[order[k - 1], 14] < far:
            order[k] = order[k - 1]
            k -= 1
        order[k] = s
        n_sel += 1
    for o in range(n_sel):
        s = order[o]
        d = pdat[s]
        ax, ay, ra, bx, by, rb = d[0], d[1], d[2], d[3], d[4], d[5]
        far, fa, fb = d[14], d[15], d[16]
        tx = d[6:14]
        q = pint[s]
        tang, inside, caps_ok, ci0, ci1 = q[0] != 0, q[1] != 0, q[2] != 0, q[3], q[4]
        ia, ib = q[5], q[6]
        if not bounded:
            if caps_ok and not _below(far, buf, keep, ci0, ci1):
                capsule.beams_at(ax, ay, ra, bx, by, rb, tang, tx, ci0, ci1, geo, ub, uc, ia,
                                 ib, fa, fb, far, always, buf, buf, who, s, True)  # fmt: skip
            continue
        gate = buf  # a beam's value is not computed where far stays below this
        if caps_ok and far < np.inf:
            # below the maximum on every beam of its capsule: those beams are already in
            # lo..hi (written by earlier pieces), the status needs no hull when the
            # capsule is in view, so nothing of this piece can change a result; below
            # keep likewise (see there), on its own beams as on all
            if _gate(far, buf, keep, above, ci0, ci1):
                continue
            gate = above
        m = link[s]
        # the capsule's values first: enough on its own where it already passes
        caps_done = False
        easy = False
        if caps_ok and ci1 >= ci0:
            capsule.beams_at(ax, ay, ra, bx, by, rb, tang, tx, ci0, ci1, geo, ub, uc, ia, ib,
                             fa, fb, far, enough, gate, piece_c, who, s, False)  # fmt: skip
            caps_done = True
            easy = True
            for i in range(ci0, ci1 + 1):
                if piece_c[i] > enough[i]:
                    easy = False
                    break
        # bound 2: the first-order hull
        zono_ok = False
        z_inside = False
        nh, rz = 0, 0.0
        zi0, zi1 = 0, -1
        if not easy:
            nh, e = sweep.zonotope_hull(ax, ay, bx, by, norms[s, 0], norms[s, 1], m, jx, jy, h,
                                        lengths, sc, hx, hy)  # fmt: skip
            rz = r0[s] + e
            z_inside = sweep.hull_contains(px, py, hx, hy, nh, rz)
            if not z_inside:
                dlo, dhi = sweep.hull_span(hx, hy, nh, rz, geo, sc[20], sc[21])
                zono_ok = in_view(dlo, dhi, geo)
                zi0, zi1 = beam_range(dlo, dhi, geo)
        if not caps_ok and not zono_ok:
            status |= FOV_OUT
            if inside and z_inside:
                status |= INSIDE
            continue
        if caps_ok and zono_ok:
            i0, i1 = max(ci0, zi0), min(ci1, zi1)
        elif caps_ok:
            i0, i1 = ci0, ci1
        else:
            i0, i1 = zi0, zi1
        if i1 >= i0:
            lo_all = min(lo_all, i0)
            hi_all = max(hi_all, i1)
        if caps_ok and not caps_done and i1 >= i0:
            capsule.beams_at(ax, ay, ra, bx, by, rb, tang, tx, i0, i1, geo, ub, uc, ia, ib, fa,
                             fb, far, enough, gate, piece_c, who, s, False)  # fmt: skip
        if zono_ok:
            # far bounds the piece's values min(capsule, hull) where the capsule is in view
            sweep.hull_beams_into(hx, hy, nh, rz, sc[20], sc[21], i0, i1, geo, ub, uc, cand,
                                  piece_z, sc[10:18], gate, far)  # fmt: skip
        # skipped beams hold NONE in piece_c / piece_z, so v = NONE: no change
        for i in range(i0, i1 + 1):
            if caps_ok and zono_ok:
                v = min(piece_c[i], piece_z[i])
            elif caps_ok:
                v = piece_c[i]
            else:
                v = piece_z[i]
            piece_z[i] = NONE
            if v > buf[i] or (v == buf[i] and v > NONE and s < who[i]):
                buf[i] = v
                who[i] = s
        for i in range(min(i0, ci0), max(i1, ci1) + 1):
            piece_c[i] = NONE
    return lo_all, hi_all, status, near


@nb.njit(cache=True, inline="always")
def _below(far, buf, keep, i0, i1) -> bool:
    """Whether far (finite) stays below buf or keep on every beam i0..i1."""
    if not far < np.inf:
        return False
    for i in range(i0, i1 + 1):
        if not (far < buf[i] or far < keep[i]):
            return False
    return True


@nb.njit(cache=True, inline="always")
def _gate(far, buf, keep, gate, i0, i1) -> bool:
    """gate[i] = max(buf[i], keep[i]) on beams i0..i1 (where a value below it need not be
    computed); returns _below(far, buf, keep, i0, i1)."""
    below = far < np.inf
    for i in range(i0, i1 + 1):
        gate[i] = max(buf[i], keep[i])
        below = below and far < gate[i]
    return below


@nb.njit(cache=True)
def _reduce(out):
    """Max over the chunk axis: (n_chunks, n_groups, n_beams) -> (n_groups, n_beams)."""
    res = np.full(out.shape[1:], NONE)
    for t in range(out.shape[0]):
        for g in range(out.shape[1]):
            for i in range(out.shape[2]):
                if out[t, g, i] > res[g, i]:
                    res[g, i] = out[t, g, i]
    return res


@nb.njit(cache=True, parallel=True, nogil=True)
def _exact_pass(centres, group, n_groups, floor, gated, arm, geo, ub, uc, n_chunks):
    """Exact requirements at poses, max-reduced per group and with floor (n_groups,
    n_beams): (n_groups, n_beams); per pose: status bits, nearest distance, largest
    requirement. gated: a piece whose far bound stays below what its group holds already
    (floor, or a pose before it in its chunk) on every beam of its capsule is passed
    over, which changes no maximum (the largest requirement of a pose is then that of
    the pieces computed)."""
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
            # gated, the memo's pieces were passed over against their group's maxima
            keep, tag = (out[t, g], g) if gated else (never, 0)
            lo, hi, st, nr = _requirements(
                centres[k], zero, False, arm, geo, ub, uc, scratch, never, keep, True, memo, tag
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
def _exact_cells(centres, arm, geo, ub, uc, n_chunks):
    """Exact requirements of every pose: (n, n_beams) float32 metres, NONE = nothing;
    and each pose's status bits (n,) int64."""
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
            lo, hi, st, _ = _requirements(
                centres[k], zero, False, arm, geo, ub, uc, scratch, never, never, False, memo, 0
            )
            status[k] = st
            for i in range(lo, hi + 1):
                res[k, i] = buf[i]
                buf[i] = NONE
    return res, status


@nb.njit(cache=True, parallel=True, nogil=True)
def _exact_mm(centres, arm, geo, ub, uc, col_of, error_m, limit, out, n_chunks):
    """Exact requirements of every pose as whole millimetres into out (n, k) uint16: out[p,
    col_of[i]] = ceil((r + error_m) * 1000) capped at limit, r the requirement on beam i
    rounded to float32 (as exact_cells gives it), 0 = nothing; col_of (n_beams,) int64,
    -1 for a beam without a column. Returns (status bits of all poses or-ed, whether
    some pose reached a beam without a column)."""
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
            lo, hi, st, _ = _requirements(
                centres[k], zero, False, arm, geo, ub, uc, scratch, never, never, False, memo, 0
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
def _bounded_pass(centres, halves, group, n_groups, lower, tol, accept_all, floor, arm, geo, ub,
                  uc, n_chunks):  # fmt: skip
    """Bounded requirements of cells (every pose of the cell's box). A cell whose bound
    exceeds its group's lower bound by more than tol on some beam, or leaves the field
    of view, is rejected and gets the joint to split: the joint with the largest share
    in the displacement of the piece that exceeds (or moves most). Other cells are
    folded into their group's field; accept_all folds every cell in the field of view.
    Returns fields (n_groups, n_beams), reject (n,) bool, split_joint (n,), status (n,).

    floor (n_groups, n_beams): a field the caller's final fields are known to reach
    (refine's lower bound: its leaves cover every pose it was taken at). A piece whose
    far bound stays below keep = min(floor - KEEP_SLACK_M, lower + tol) on every beam of
    its capsule is passed over, and so is a beam of a piece where it stays below keep:
    within lower + tol such a value rejects no cell, and the largest value on a beam,
    where the final fields take it, is never one below floor. So fields differ from those
    with floor = -inf only where they stay below keep; reject, split and status not at
    all."""
    n, n_joints = centres.shape
    n_beams = geo[4]
    n_pieces = arm[0].shape[0]
    out = np.full((n_chunks, n_groups, n_beams), NONE)
    reject = np.zeros(n, dtype=np.bool_)
    split = np.zeros(n, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    # a piece whose capsule bound stays within lower + tol needs no hull (see there)
    enough = np.full((n_groups, n_beams), -np.inf)
    if not accept_all:
        enough = lower + tol
    # a piece that stays below keep changes no result (see above); within enough, it
    # rejects no cell either
    keep = floor - KEEP_SLACK_M
    if not accept_all:
        keep = np.minimum(keep, enough)
    order = _dealt(n, n_chunks)
    for t in nb.prange(n_chunks):
        scratch = _scratch(n_beams, n_pieces, n_joints)
        memo = _memo(n_beams, n_joints)
        buf, who, work = scratch[0], scratch[1], scratch[2]
        moves = np.empty(n_pieces)
        for q in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            k = order[q]
            g = group[k]
            lo, hi, st, _ = _requirements(centres[k], halves[k], True, arm, geo, ub, uc,
                                          scratch, enough[g], keep[g], False, memo, g)  # fmt: skip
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


@nb.njit(cache=True, parallel=True, nogil=True)
def _reached(centres, arm, geo, n_chunks):
    """Beams on which the exact pass could write a requirement for some pose: (n_beams,)
    bool, the union over poses and in-view pieces of the beam ranges _cell_requirements
    writes (no per-beam distances: a small share of an exact pass). The pieces of every
    link but the last are taken once per run of poses with the same joints before the
    last (as in _requirements: the union is the same)."""
    n, n_joints = centres.shape
    n_beams = geo[4]
    n_pieces = arm[0].shape[0]
    last = n_joints - 1
    marks = np.zeros((n_chunks, n_beams), dtype=np.bool_)
    zero = np.zeros(n_joints)
    order = _dealt(n, n_chunks)
    for t in nb.prange(n_chunks):
        sc = _sc(n_joints)
        tx = sc[9, :8]
        prev = -1
        for q in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            k = order[q]
            same = prev >= 0
            for j in range(last):
                same = same and centres[k, j] == centres[prev, j]
            prev = k
            kin = _kinematics(centres[k], zero, False, arm[4], arm[5], sc, n_joints)
            for s in range(n_pieces):
                if same and arm[0][s] != last:
                    continue  # marked for the pose before
                ax, ay, ra, bx, by, rb = piece_capsule(s, zero, False, arm, kin, sc)
                _, inside, _ = capsule.setup(ax, ay, ra, bx, by, rb, geo[0], geo[1], tx)
                if inside:
                    continue
                dlo, dhi = capsule.span(ax, ay, ra, bx, by, rb, geo)
                if not in_view(dlo, dhi, geo):
                    continue
                i0, i1 = beam_range(dlo, dhi, geo)
                for i in range(i0, i1 + 1):
                    marks[t, i] = True
    out = np.zeros(n_beams, dtype=np.bool_)
    for t in range(n_chunks):
        for i in range(n_beams):
            out[i] = out[i] or marks[t, i]
    return out


SPREAD = 16  # blocks of neighbouring cells per chunk of a pass (see _dealt)


@nb.njit(cache=True)
def _dealt(n, n_chunks):
    """The order in which a pass's chunks take the cells: (n,) a permutation of range(n),
    chunk t taking its t-th n_chunks-th (about the blocks dealt to it). The cells are
    cut into n_chunks * SPREAD blocks of neighbours, dealt round-robin: neighbouring
    cells cost alike, and the threading layer gives each thread a run of consecutive
    chunks (OpenMP's static schedule), so contiguous chunks would leave a thread idle
    while the other finishes the costly end of the grid. Every result is the same in
    any order (per-cell values; maxima)."""
    n_blocks = n_chunks * SPREAD
    order = np.empty(n, dtype=np.int64)
    q = 0
    for t in range(n_chunks):
        for b in range(t, n_blocks, n_chunks):
            for k in range(b * n // n_blocks, (b + 1) * n // n_blocks):
                order[q] = k
                q += 1
    return order


def _n_chunks(n: int) -> int:
    return max(1, min(n, 8 * nb.get_num_threads()))


class Kernel:
    """The envelope kernel bound to one machine's pieces and beams."""

    def __init__(self, pieces: Pieces, beams: Beams, lengths_m: np.ndarray, base_m):
        self.pieces = pieces
        self.beams = beams
        self.arm = (
            pieces.link,
            pieces.va_m,
            pieces.vb_m,
            pieces.r0_m,
            np.ascontiguousarray(lengths_m, dtype=np.float64),
            np.asarray(base_m, dtype=np.float64),
            _norms(pieces.va_m, pieces.vb_m),
        )
        self.geo, self.ub, self.uc = geo_of(beams)

    @staticmethod
    def _rad(angles_deg: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.radians(angles_deg), dtype=np.float64)

    def exact(self, centres_deg: np.ndarray, group: np.ndarray, n_groups: int, floor=None):
        """Exact requirements at poses, per group.

        centres_deg: (n, n_joints) degrees; group: (n,) int64 in [0, n_groups).
        Returns lower (n_groups, n_beams) metres (NONE = nothing), status (n,) int bits,
        near (n,) metres, far (n,) metres (largest requirement of each pose).
        floor: None, or (n_groups, n_beams) metres: lower is then its maximum with floor,
        and pieces that cannot raise it are not computed (the same lower, status and
        near; far only of the pieces computed)."""
        c = self._rad(centres_deg)
        g = np.ascontiguousarray(group, dtype=np.int64)
        gated = floor is not None
        fl = np.full((n_groups, self.geo[4]), NONE) if floor is None else floor
        return _exact_pass(c, g, n_groups, np.ascontiguousarray(fl, dtype=np.float64), gated,
                           self.arm, self.geo, self.ub, self.uc, _n_chunks(len(c)))  # fmt: skip

    def exact_cells(self, centres_deg: np.ndarray) -> np.ndarray:
        """Exact requirement of each pose on each beam: (n, n_beams) float32 metres,
        NONE (-1) where the beam sees nothing. Memory n * n_beams * 4 bytes: chunk it."""
        return self.exact_cells_status(centres_deg)[0]

    def reached_beams(self, centres_deg: np.ndarray) -> np.ndarray:
        """The beams exact_cells could give a requirement for some of the poses (n,
        n_joints) degrees: (k,) int64 ascending, a superset of the beams it does."""
        c = self._rad(centres_deg)
        return np.flatnonzero(_reached(c, self.arm, self.geo, _n_chunks(len(c))))

    def exact_cells_status(self, centres_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """exact_cells and each pose's status bits: ((n, n_beams) float32, (n,) int64)."""
        c = self._rad(centres_deg)
        return _exact_cells(c, self.arm, self.geo, self.ub, self.uc, _n_chunks(len(c)))

    def exact_mm_into(self, centres_rad: np.ndarray, col_of: np.ndarray, error_m: float,
                      limit: int, out: np.ndarray) -> tuple[int, bool]:  # fmt: skip
        """exact_cells of poses (n, n_joints) in RADIANS (C-contiguous float64) as uint16
        millimetres, measurement error added, rounded up, capped at limit, into out (n,
        k) on the columns col_of ((n_beams,) int64, -1 = no column); no (n, n_beams)
        temporary. Returns (status bits of all poses or-ed, whether a pose reached a beam
        without a column)."""
        st, outside = _exact_mm(centres_rad, self.arm, self.geo, self.ub, self.uc, col_of,
                                float(error_m), int(limit), out,
                                _n_chunks(len(centres_rad)))  # fmt: skip
        return int(st), bool(outside)

    def bounded(self, centres_deg, halves_deg, group, lower, tol_m: float, accept_all=False,
                floor=None):  # fmt: skip
        """Bounded requirements of cells (centres_deg, halves_deg: (n, n_joints) degrees).

        Returns fields (n_groups, n_beams) metres from the accepted cells, reject (n,) bool,
        split_joint (n,) int, status (n,) int bits. floor: None, or (n_groups, n_beams) a
        field the final fields are known to reach; the fields may then leave out what
        stays below it (see _bounded_pass)."""
        c = self._rad(centres_deg)
        h = self._rad(halves_deg)
        g = np.ascontiguousarray(group, dtype=np.int64)
        lw = np.ascontiguousarray(lower, dtype=np.float64)
        fl = np.full_like(lw, -np.inf) if floor is None else np.ascontiguousarray(floor, np.float64)
        return _bounded_pass(c, h, g, lw.shape[0], lw, float(tol_m), bool(accept_all), fl,
                             self.arm, self.geo, self.ub, self.uc, _n_chunks(len(c)))  # fmt: skip

    def cell_requirements(self, centre_deg, half_deg, bounded: bool = True) -> np.ndarray:
        """One cell's (or pose's) per-beam requirement: (n_beams,) metres, NONE = nothing."""
        c = self._rad(np.atleast_2d(centre_deg))[0]
        h = self._rad(np.atleast_2d(half_deg))[0]
        scratch = _scratch(self.geo[4], len(self.pieces.link), len(c))
        never = np.full(self.geo[4], -np.inf)
        _cell_requirements(c, h, bounded, self.arm, self.geo, self.ub, self.uc, scratch, never,
                           False)  # fmt: skip
        return scratch[0].copy()

    def capsules(self, centre_deg, half_deg) -> np.ndarray:
        """The tapered capsules bounding each piece over the cell:
        (n_pieces, 6) = ax, ay, ra, bx, by, rb (metres, plane frame)."""
        return _capsules(self._rad(np.atleast_2d(centre_deg))[0],
                         self._rad(np.atleast_2d(half_deg))[0], self.arm)  # fmt: skip

    def hulls(self, centre_deg, half_deg) -> list[tuple[np.ndarray, float]]:
        """The first-order hull bounding each piece over the cell: [(vertices (k, 2), r)]."""
        c = self._rad(np.atleast_2d(centre_deg))[0]
        h = self._rad(np.atleast_2d(half_deg))[0]
        out = []
        for s in range(len(self.pieces.link)):
            hx, hy, nh, r = _hull(c, h, self.arm, s)
            out.append((np.stack([hx[:nh], hy[:nh]], axis=1), float(r)))
        return out


@nb.njit(cache=True)
def _capsules(c, h, arm):
    n_joints = len(arm[4])
    sc = _sc(n_joints)
    kin = _kinematics(c, h, True, arm[4], arm[5], sc, n_joints)
    out = np.empty((arm[0].shape[0], 6))
    for s in range(arm[0].shape[0]):
        out[s] = piece_capsule(s, h, True, arm, kin, sc)
    return out


@nb.njit(cache=True)
def _hull(c, h, arm, s):
    n_joints = len(arm[4])
    sc = _sc(n_joints)
    kin = _kinematics(c, h, True, arm[4], arm[5], sc, n_joints)
    ax, ay, _, bx, by, _ = piece_capsule(s, h, True, arm, kin, sc)
    link, r0, norms = arm[0], arm[3], arm[6]
    hx, hy = sc[7].copy(), sc[8].copy()
    nh, e = sweep.zonotope_hull(ax, ay, bx, by, norms[s, 0], norms[s, 1], link[s], kin[1], kin[2],
                                h, arm[4], sc, hx, hy)  # fmt: skip
    return hx, hy, nh, r0[s] + e
