"""Exact coverage of single poses: how far the dilated arm reaches on every beam.

verify's own evaluator (numba), for the falsification sample, the centres of sub-cells
the proof cannot place, and the tightness measure. At a fixed pose every piece is a
capsule: the points within r of a segment AB. For a beam's footprint W (the plane angles
within half a resolution of the beam, or its ray alone) the largest distance from the
scanner P of the capsule within W is attained either where one of W's bounding rays
leaves the capsule, or at the far point of an end disk (|A - P| + r, in A's direction)
when that direction lies in W: the capsule is convex, |x - P| is convex, so its maxima
over the capsule are extreme points, and on an end circle the distance only peaks in
the centre's direction. Every candidate is a point of the capsule, so the largest is the
exact maximum.

A pose is covered by a field F when, for every beam i the arm touches, requirement_i +
measurement error <= F_i (0 = no field: any arm point on that beam is uncovered), and no
arm point lies outside the field of view (a scanner inside a piece sees it everywhere).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numba as nb
import numpy as np

from fieldc.verify.arm import Beams, Chain, Pieces, beam_geometry, device_units, segments_into

NOTHING = -1.0  # requirement of a beam that sees no part of the arm
INSIDE = 1.0e9  # fov overshoot (beam units) when the scanner lies inside a piece
PARALLEL_MIN = 4096  # poses: fewer are evaluated on one thread (a launch costs ms)


@nb.njit(cache=True, inline="always")
def _far(px, py, dx, dy, ax, ay, bx, by, r) -> float:
    """Farthest t >= 0 with P + t d within r of segment AB; NOTHING if the ray misses."""
    best = NOTHING
    for cx, cy in ((ax, ay), (bx, by)):
        wx, wy = cx - px, cy - py
        b = dx * wx + dy * wy
        disc = b * b - (wx * wx + wy * wy - r * r)
        if disc >= 0.0:
            t = b + math.sqrt(disc)
            if t >= 0.0 and t > best:
                best = t
    ex, ey = bx - ax, by - ay
    length = math.hypot(ex, ey)
    if length > 0.0:
        ex, ey = ex / length, ey / length
        nx, ny = -ey, ex
        dn = dx * nx + dy * ny
        if dn != 0.0:
            s0 = (px - ax) * nx + (py - ay) * ny
            for side in (-r, r):
                t = (side - s0) / dn
                if t >= 0.0:
                    along = (px + t * dx - ax) * ex + (py + t * dy - ay) * ey
                    if 0.0 <= along <= length and t > best:
                        best = t
    return best


@nb.njit(cache=True)
def _pose_into(req, seg, radius, scan, cap) -> tuple:
    """Fill req (n_beams,) with this pose's requirements (max with what is there).

    cap: (n_beams,) a beam whose cap is at least a piece's farthest possible point is
    not looked at for that piece (a field minus the error: it cannot be exceeded there);
    -inf everywhere to get every requirement.

    seg: (S, 4) piece ends ax ay bx by in the plane; radius: (S,); scan: (scanner x, y,
    fieldc.verify.arm.beam_geometry, wedge footprints), as _scan_args makes it.
    Returns (fov overshoot in beam units, lowest and highest beam touched)."""
    px, py, geo, wedge = scan
    rot, mirror, start, res, centre = geo[0], geo[1], geo[2], geo[3], geo[4]
    fov_lo, fov_hi = geo[5], geo[6]
    n = req.shape[0]
    over = 0.0
    touched_lo, touched_hi = n, -1
    for s in range(seg.shape[0]):
        ax, ay, bx, by, r = seg[s, 0], seg[s, 1], seg[s, 2], seg[s, 3], radius[s]
        # scanner inside the piece?
        ex, ey = bx - ax, by - ay
        ll = ex * ex + ey * ey
        t = 0.0 if ll == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / ll))
        if math.hypot(ax + t * ex - px, ay + t * ey - py) <= r:
            over = INSIDE
            continue
        da = math.hypot(ax - px, ay - py)
        db = math.hypot(bx - px, by - py)
        reach = max(da, db) + r
        ua = device_units(px, py, ax, ay, rot, mirror, start, res, centre)
        cross = (ax - px) * (by - py) - (ay - py) * (bx - px)
        dot = (ax - px) * (bx - px) + (ay - py) * (by - py)
        ub = ua + mirror * math.degrees(math.atan2(cross, dot)) / res
        ca = math.degrees(math.asin(min(1.0, r / da))) / res if da > 0.0 else 180.0 / res
        cb = math.degrees(math.asin(min(1.0, r / db))) / res if db > 0.0 else 180.0 / res
        lo = min(ua - ca, ub - cb)
        hi = max(ua + ca, ub + cb)
        over = max(over, fov_lo - lo, hi - fov_hi)
        if wedge:
            k0 = max(0, math.ceil(lo + 0.5))
            k1 = min(n, math.floor(hi + 0.5))
            for k in range(k0, k1 + 1):  # ray k bounds beams k - 1 and k
                if (k == 0 or cap[k - 1] >= reach) and (k == n or cap[k] >= reach):
                    continue
                far = _far(px, py, geo[8 + 4 * k], geo[9 + 4 * k], ax, ay, bx, by, r)
                if far >= 0.0:
                    if k - 1 >= 0 and far > req[k - 1]:
                        req[k - 1] = far
                    if k < n and far > req[k]:
                        req[k] = far
            for u, d in ((ua, da), (ub, db)):
                for i in range(max(0, math.ceil(u - 0.5)), min(n - 1, math.floor(u + 0.5)) + 1):
                    if d + r > req[i]:
                        req[i] = d + r
            i0, i1 = max(0, math.ceil(lo - 0.5)), min(n - 1, math.floor(hi + 0.5))
        else:
            i0, i1 = max(0, math.ceil(lo)), min(n - 1, math.floor(hi))
            for i in range(i0, i1 + 1):
                if cap[i] >= reach:
                    continue
                far = _far(px, py, geo[10 + 4 * i], geo[11 + 4 * i], ax, ay, bx, by, r)
                if far > req[i]:
                    req[i] = far
        touched_lo = min(touched_lo, i0)
        touched_hi = max(touched_hi, i1)
    return over, touched_lo, touched_hi


@nb.njit(cache=True, inline="always")
def _outputs(n_poses):
    """The kernels' results before any pose: excess (n,) -inf, beam (n,) -1, over (n,) 0."""
    return (
        np.full(n_poses, -np.inf),
        np.full(n_poses, -1, dtype=np.int64),
        np.zeros(n_poses),
    )


@nb.njit(cache=True, inline="always")
def _score_into(req, lo, hi, error_m, fields_m, f, excess, beam, q) -> None:
    """Pose q's excess against field f over the beams lo..hi it touches (the largest
    requirement + error - field, and its beam), each req[i] set back to NOTHING."""
    for i in range(lo, hi + 1):
        if req[i] >= 0.0:
            e = req[i] + error_m - fields_m[f, i]
            if e > excess[q]:
                excess[q] = e
                beam[q] = i
        req[i] = NOTHING


@nb.njit(cache=True, parallel=True)
def _excess(segs, radius, scan, error_m, fields_m, field_of_pose, n_chunks):
    n_poses = segs.shape[0]
    n = fields_m.shape[1]
    excess, beam, over = _outputs(n_poses)
    per = (n_poses + n_chunks - 1) // n_chunks
    caps = fields_m - error_m
    for c in nb.prange(n_chunks):
        req = np.full(n, NOTHING)
        for q in range(c * per, min(n_poses, (c + 1) * per)):
            f = field_of_pose[q]
            o, lo, hi = _pose_into(req, segs[q], radius, scan, caps[f])
            over[q] = o
            _score_into(req, lo, hi, error_m, fields_m, f, excess, beam, q)
    return excess, beam, over


@nb.njit(cache=True, parallel=True)
def _excess_at(angles, arm, scan, error_m, fields_m, field_of_pose, n_chunks):
    """_excess of the poses angles (n, n_joints) degrees, each pose's pieces placed on
    the fly (fieldc.verify.arm.segments_into) instead of read from an (n, S, 4) array.
    arm: _arm_args, scan: _scan_args."""
    n_poses = angles.shape[0]
    out = _outputs(n_poses)
    per = (n_poses + n_chunks - 1) // n_chunks
    caps = fields_m - error_m
    for c in nb.prange(n_chunks):
        start, stop = c * per, min(n_poses, (c + 1) * per)
        _excess_at_rows(angles, arm, scan, error_m, fields_m, caps, field_of_pose, out, start, stop)
    return out


@nb.njit(cache=True)
def _excess_at_serial(angles, arm, scan, error_m, fields_m, field_of_pose, n_chunks):
    """_excess_at on this thread alone: a parallel launch costs milliseconds on some
    machines, more than a few thousand poses take."""
    out = _outputs(angles.shape[0])
    caps = fields_m - error_m
    _excess_at_rows(angles, arm, scan, error_m, fields_m, caps, field_of_pose, out, 0, len(angles))
    return out


@nb.njit(cache=True, inline="always")
def _excess_at_rows(angles, arm, scan, error_m, fields_m, caps, field_of_pose, out, start, stop):
    """Poses start..stop of _excess_at into out = (excess, beam, over)."""
    base, lengths, link, va, vb, radius = arm
    excess, beam, over = out
    n_joints = angles.shape[1]
    n = fields_m.shape[1]
    req = np.full(n, NOTHING)
    seg = np.empty((link.shape[0], 4))
    jx, jy = np.empty(n_joints + 1), np.empty(n_joints + 1)
    cs, sn = np.empty(n_joints), np.empty(n_joints)
    for q in range(start, stop):
        segments_into(angles, q, base, lengths, link, va, vb, jx, jy, cs, sn, seg)
        f = field_of_pose[q]
        o, lo, hi = _pose_into(req, seg, radius, scan, caps[f])
        over[q] = o
        _score_into(req, lo, hi, error_m, fields_m, f, excess, beam, q)


@nb.njit(cache=True, nogil=True)
def _grid_excess_rows(grid, arm, scan, error_m, fields_m, field_of_pose, out, start, stop):
    """_excess of grid points: grid = (point, shape, edges, edge_start), point (n,) flat
    C-order indices into the grid of shape (n_joints,) points per joint, joint j's angles
    edges[edge_start[j]:].

    The requirements of links 0..m at a pose depend only on joints 0..m (and, through
    the caps, on the field): per chunk they are kept, per link m and field, for the last
    grid point's joints 0..m, and used again while those stay (grid points come in C
    order, the last joint fastest). Per beam a requirement is a maximum over pieces, the
    fov overshoot a maximum and the beams touched a range, so the pieces can be taken
    in any grouping: the numbers are those of _excess. Rows start..stop, into out =
    (excess, beam, over), on the calling thread (no GIL held)."""
    point, shape, edges, edge_start = grid
    base, lengths, link, va, vb, radius = arm
    excess, beam, over = out
    n_joints = shape.shape[0]
    n_fields, n = fields_m.shape
    n_pieces = link.shape[0]
    caps = fields_m - error_m
    stride = np.ones(n_joints, dtype=np.int64)
    for j in range(n_joints - 2, -1, -1):
        stride[j] = stride[j + 1] * shape[j + 1]
    first = np.zeros(n_joints + 1, dtype=np.int64)  # link m's pieces: first[m]:first[m + 1]
    for m in range(n_joints):
        first[m + 1] = first[m]
        for s in range(n_pieces):
            if link[s] == m:
                first[m + 1] += 1
    levels = n_joints - 1
    req = np.full(n, NOTHING)
    seg = np.empty((n_pieces, 4))
    ang = np.empty((1, n_joints))
    jx, jy = np.empty(n_joints + 1), np.empty(n_joints + 1)
    cs, sn = np.empty(n_joints), np.empty(n_joints)
    kept = np.full((max(levels, 1), n_fields, n), NOTHING)
    key = np.full((max(levels, 1), n_fields), -1, dtype=np.int64)
    k_over = np.zeros((max(levels, 1), n_fields))
    k_lo = np.full((max(levels, 1), n_fields), n, dtype=np.int64)
    k_hi = np.full((max(levels, 1), n_fields), -1, dtype=np.int64)
    for q in range(start, stop):
        p = point[q]
        f = field_of_pose[q]
        for j in range(n_joints):
            ang[0, j] = edges[edge_start[j] + (p // stride[j]) % shape[j]]
        segments_into(ang, 0, base, lengths, link, va, vb, jx, jy, cs, sn, seg)
        o, lo, hi = 0.0, n, -1
        fresh = False
        for m in range(levels):
            prefix = p // stride[m]
            if fresh or key[m, f] != prefix:
                fresh = True
                row = kept[m, f]
                for i in range(k_lo[m, f], k_hi[m, f] + 1):
                    row[i] = NOTHING
                for i in range(lo, hi + 1):
                    row[i] = kept[m - 1, f, i]
                a, b = first[m], first[m + 1]
                om, lm, hm = _pose_into(row, seg[a:b], radius[a:b], scan, caps[f])
                key[m, f] = prefix
                k_over[m, f] = max(o, om)
                k_lo[m, f] = min(lo, lm)
                k_hi[m, f] = max(hi, hm)
            o, lo, hi = k_over[m, f], k_lo[m, f], k_hi[m, f]
        if levels > 0:
            for i in range(lo, hi + 1):
                req[i] = kept[levels - 1, f, i]
        last = first[levels]
        om, lm, hm = _pose_into(req, seg[last:], radius[last:], scan, caps[f])
        over[q] = max(o, om)
        lo, hi = min(lo, lm), max(hi, hm)
        _score_into(req, lo, hi, error_m, fields_m, f, excess, beam, q)


@nb.njit(cache=True, parallel=True)
def _requirements(segs, radius, scan, n_beams):
    n_poses = segs.shape[0]
    req = np.full((n_poses, n_beams), NOTHING)
    over = np.zeros(n_poses)
    every = np.full(n_beams, -np.inf)
    for q in nb.prange(n_poses):
        o, lo, hi = _pose_into(req[q], segs[q], radius, scan, every)
        over[q] = o
    return req, over


def _scan_args(beams: Beams) -> tuple:
    """The kernels' scan: (scanner x, y metres, beam_geometry, wedge footprints)."""
    return (
        float(beams.position_m[0]),
        float(beams.position_m[1]),
        beam_geometry(beams),
        bool(beams.wedge),
    )


def _arm_args(chain: Chain, pieces: Pieces) -> tuple:
    """The kernels' arm: (base, lengths, link, va, vb, radius) for segments_into."""
    radius = np.ascontiguousarray(pieces.radius_m, dtype=np.float64)
    return (chain.base_m, chain.lengths_m, pieces.link, pieces.va_m, pieces.vb_m, radius)


def _fields_args(
    error_m: float, fields_m: np.ndarray, field_of_pose: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray]:
    """The kernels' (error_m, fields_m (n_fields, n_beams), field_of_pose (n,) int64)."""
    return (
        float(error_m),
        np.ascontiguousarray(fields_m, dtype=np.float64),
        np.ascontiguousarray(field_of_pose, dtype=np.int64),
    )


def _chunks(n_poses: int) -> int:
    """Chunks of a parallel kernel: four per thread, at most one per pose."""
    return max(1, min(n_poses, 4 * nb.get_num_threads()))


def pose_excess_m(
    segments_m: np.ndarray,
    radius_m: np.ndarray,
    beams: Beams,
    error_m: float,
    fields_m: np.ndarray,
    field_of_pose: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How far each pose's arm reaches beyond its field.

    segments_m: (n, S, 4) piece ends (ax, ay, bx, by) in the plane, metres; radius_m: (S,);
    fields_m: (n_fields, n_beams) field distances, metres (0 = no field);
    field_of_pose: (n,) int.
    Returns excess_m (n,): max over touched beams of requirement + error - field (-inf
    when the arm touches no beam; a beam whose field lies beyond the farthest point a
    piece can reach is not evaluated for that piece: it cannot be exceeded there), beam
    (n,) int where it is largest (-1: none), and
    fov_units (n,): how far (beam units) the arm reaches outside the field of view, 0 if
    not at all, INSIDE if the scanner lies inside the arm.
    """
    segs = np.ascontiguousarray(segments_m, dtype=np.float64)
    radius = np.ascontiguousarray(radius_m, dtype=np.float64)
    fields = _fields_args(error_m, fields_m, field_of_pose)
    return _excess(segs, radius, _scan_args(beams), *fields, _chunks(len(segs)))


def pose_excess_at(
    chain: Chain,
    pieces: Pieces,
    angles_deg: np.ndarray,
    beams: Beams,
    error_m: float,
    fields_m: np.ndarray,
    field_of_pose: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pose_excess_m of the poses angles_deg (n, n_joints) degrees, the same numbers,
    without the (n, S, 4) array of piece ends (each pose's are placed in a scratch)."""
    angles = np.ascontiguousarray(angles_deg, dtype=np.float64)
    kernel = _excess_at if len(angles) >= PARALLEL_MIN else _excess_at_serial
    fields = _fields_args(error_m, fields_m, field_of_pose)
    return kernel(
        angles, _arm_args(chain, pieces), _scan_args(beams), *fields, _chunks(len(angles))
    )


def grid_excess_m(
    chain: Chain,
    pieces: Pieces,
    edges_deg: tuple[np.ndarray, ...],
    point: np.ndarray,
    beams: Beams,
    error_m: float,
    fields_m: np.ndarray,
    field_of_pose: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pose_excess_m of grid points, the same numbers: point (n,) flat C-order indices
    into the grid whose joint j takes the angles edges_deg[j] (degrees); best in C order
    (what a pose's first links reach is kept while their joints stay). Pieces must come
    link by link (fieldc.verify.arm.pieces_of)."""
    if (np.diff(pieces.link) < 0).any():
        raise ValueError("pieces must be ordered by link")
    point = np.ascontiguousarray(point, dtype=np.int64)
    n = len(point)
    out = (np.full(n, -np.inf), np.full(n, -1, dtype=np.int64), np.zeros(n))
    grid = (
        point,
        np.array([len(e) for e in edges_deg], dtype=np.int64),
        np.concatenate([np.asarray(e, dtype=np.float64) for e in edges_deg]),
        np.concatenate([[0], np.cumsum([len(e) for e in edges_deg])[:-1]]).astype(np.int64),
    )
    fields = _fields_args(error_m, fields_m, field_of_pose)
    args = (grid, _arm_args(chain, pieces), _scan_args(beams), *fields, out)
    # stretches on Python threads (the kernel holds no GIL): numba's omp launch costs
    # milliseconds a call here, a thread pool's wake-up microseconds
    workers = max(1, nb.get_num_threads())
    per = -(-n // (2 * workers)) if n else 1
    stretches = [(a, min(n, a + per)) for a in range(0, n, per)]
    if len(stretches) <= 1 or n < PARALLEL_MIN:
        for a, b in stretches:
            _grid_excess_rows(*args, a, b)
    else:
        list(_pool(workers).map(lambda ab: _grid_excess_rows(*args, *ab), stretches))
    return out


_POOLS: dict[int, ThreadPoolExecutor] = {}


def _pool(workers: int) -> ThreadPoolExecutor:
    """One thread pool per size, kept for the process (threads idle between batches)."""
    if workers not in _POOLS:
        _POOLS[workers] = ThreadPoolExecutor(max_workers=workers)
    return _POOLS[workers]


def pose_requirements_m(
    segments_m: np.ndarray, radius_m: np.ndarray, beams: Beams
) -> tuple[np.ndarray, np.ndarray]:
    """Per-beam requirements (largest |x - P| in the footprint, no error): (n, n_beams)
    metres, NOTHING where the arm is not seen; and the fov overshoot (n,) as above."""
    return _requirements(
        np.ascontiguousarray(segments_m, dtype=np.float64),
        np.ascontiguousarray(radius_m, dtype=np.float64),
        _scan_args(beams),
        int(beams.n),
    )
