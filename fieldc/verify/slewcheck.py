"""The checks of one side scanner on a slewing machine: coverage and the speed table.

Coverage (what the scanner sees of the arm is where its body crosses the scan plane,
fieldc.verify.crossing):

- falsification: random continuous poses (each with the lookup's field) and every cell
  corner (with the field of every cell having it), exact crossing segments at sampled
  heights; anything outside the field or the field of view is a counterexample;
- proof: every cell's box, widened by each joint's max_speed * (latency + window), each
  piece enclosed three ways (_enlarged) and its link checked as in
  fieldc.verify.crossing; a cell that does not fit is examined at its centre (a
  counterexample there fails the build) and otherwise halved, as the /1 proof does,
  down to MAX_DEPTH halvings and MAX_SUB_CELLS sub-cells in all.

The speed table (fieldc.verify.slewgeo): a cell's speed omega is valid when omega T +
omega^2 / (2 dec) <= D, D the smallest slew angle between detection and contact over the
cell widened by max_speed * (latency + window + T + omega / dec):

- falsification: D at the widened box's centre and corners, and at every random pose
  for its own cell; a table speed above what such a pose permits is a failure (a speed
  that lets an obstacle seen at the plane meet the body);
- proof: a lower bound of D over the widened box from each piece end's largest x over
  it (box_end_x: the least of the motion bound, first order and intervals), the box
  halved where it does not suffice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fieldc.verify.arm import chord, motion_bound_m
from fieldc.verify.crossing import (
    EPS_M,
    MIN_STRIP_M,
    STRIP_M,
    _boxes_fit,
    _pose_excess,
    link_first,
)
from fieldc.verify.exact import _chunks, _scan_args
from fieldc.verify.falsify import corner_pairs, grid_poses, random_poses
from fieldc.verify.setup import Setup
from fieldc.verify.slewgeo import SlewGeo, d_min_deg, omega_of, speed_widen_s
from fieldc.verify.zonotope import first_order_hulls, remainder_m

MAX_DEPTH = 40
MAX_SUB_CELLS = 400_000
SPEED_DEPTH = 24
SPEED_SUB_BOXES = 400_000
BATCH = 50_000
FIT_ROWS = 8_192  # boxes whose capsules are built at once
SHOWN = 20
SPEED_EPS = 1e-9  # deg/s (relative and absolute) a table speed may exceed a bound by


@dataclass(frozen=True)
class SlewScanner:
    """One scanner's slewing build: setup (its own view of the machine, cells widened by
    max_speed * (latency + window)), geo, speeds (n_cells,) deg/s, latency_s, joint
    speeds (n_joints,) deg/s."""

    name: str
    setup: Setup
    geo: SlewGeo
    speeds: np.ndarray
    latency_s: float
    joint_speed: np.ndarray


def _arm(s: Setup) -> tuple:
    p = s.pieces
    n = s.chain.n_joints
    outline = np.zeros(n, dtype=np.bool_)
    for o in s.outlines:
        outline[o.link] = True
    return (
        s.chain.base_m,
        s.chain.lengths_m,
        p.link,
        p.va_m,
        p.vb_m,
        np.ascontiguousarray(p.radius_m, dtype=np.float64),
        link_first(p.link, n),
        outline,
    )


def _slew(geo: SlewGeo) -> np.ndarray:
    return np.array([geo.axis_x, geo.e, geo.rmin])


def crossing_excess(ss: SlewScanner, angles_deg: np.ndarray, field: np.ndarray):
    """Per pose: (excess m, beam, fov overshoot in beam units) of its crossing segments
    against its field."""
    s = ss.setup
    angles = np.ascontiguousarray(angles_deg, dtype=np.float64).reshape(-1, s.chain.n_joints)
    return _pose_excess(
        angles,
        _arm(s),
        (ss.geo.a, ss.geo.b),
        _slew(ss.geo),
        _scan_args(s.beams),
        float(s.error_m),
        np.ascontiguousarray(s.fields_m, dtype=np.float64),
        np.ascontiguousarray(field, dtype=np.int64),
        _chunks(len(angles)),
    )


def cell_of_pose(s: Setup, angles_deg: np.ndarray) -> np.ndarray:
    """Flat C-order lookup cell of poses inside the joint box (the last cell also takes
    a == max)."""
    idx = []
    for j, (joint, e) in enumerate(zip(s.build.machine.arm.joints, s.edges_deg, strict=True)):
        k = np.floor((angles_deg[:, j] - joint.min_deg) / joint.step_deg).astype(np.int64)
        idx.append(np.clip(k, 0, len(e) - 2))
    return np.ravel_multi_index(tuple(idx), s.build.counts)


def cell_name(s: Setup, cell: int) -> str:
    idx = np.unravel_index(int(cell), s.build.counts)
    return ", ".join(
        f"{n} {e[i]:g}..{e[i + 1]:g}"
        for n, e, i in zip(s.joint_names, s.edges_deg, idx, strict=True)
    )


def _corner_cell(s: Setup, point: int, field: int) -> int:
    """A cell having grid point `point` as a corner and field `field`."""
    counts = s.build.counts
    g = np.unravel_index(int(point), tuple(c + 1 for c in counts))
    for o in range(1 << len(counts)):
        idx = []
        for j, c in enumerate(counts):
            k = int(g[j]) - ((o >> j) & 1)
            if not 0 <= k < c:
                break
            idx.append(k)
        else:
            cell = int(np.ravel_multi_index(tuple(idx), counts))
            if s.build.field_of_cell[cell] == field:
                return cell
    return -1


def _report(ss: SlewScanner, check: str, angles, cell: int, field: int, excess, beam, over):
    s = ss.setup
    angles = [float(a) for a in angles]
    out = {
        "check": check,
        "scanner": ss.name,
        "cell": int(cell),
        "where": cell_name(s, cell) if cell >= 0 else "",
        "angles_deg": angles,
        "pose": s.describe(angles),
        "field": int(field),
    }
    if over > 1e-9:
        out["beam"] = None
        out["outside_fov_deg"] = (
            None if over >= 1e8 else round(float(over) * s.beams.resolution_deg, 4)
        )
        out["excess_mm"] = None if not np.isfinite(excess) else round(1000.0 * float(excess), 3)
        out["what"] = (
            f"scanner {ss.name}: the scanner lies inside the crossing region"
            if over >= 1e8
            else f"scanner {ss.name}: the arm crosses the plane {out['outside_fov_deg']} deg "
            "outside the field of view"
        )
    else:
        out["beam"] = int(beam)
        out["excess_mm"] = round(1000.0 * float(excess), 3)
        out["what"] = (
            f"scanner {ss.name}, beam {int(beam)}: the arm crosses the plane "
            f"{out['excess_mm']} mm beyond field {field}"
        )
    return out


# ---- coverage: falsification ------------------------------------------------------------


def falsify_coverage(ss: SlewScanner, samples: int, rng: np.random.Generator) -> dict:
    s = ss.setup
    rand = random_poses(s, samples, rng)
    point, corner_field = corner_pairs(s)
    kinds = {
        "random": (lambda a, b: rand[a:b], s.field_of_pose(rand) if samples else np.zeros(0, int)),
        "corners": (lambda a, b: grid_poses(s, point[a:b]), corner_field),
    }
    tested, uncovered, worst, closest, cex = {}, {}, {}, {}, []
    for kind, (poses_of, field) in kinds.items():
        bad_total, top, near, found = 0, -np.inf, -np.inf, []
        for a in range(0, len(field), BATCH):
            f = field[a : a + BATCH]
            p = poses_of(a, a + BATCH)
            excess, beam, over = crossing_excess(ss, p, f)
            bad = (excess > EPS_M) | (over > 1e-9)
            fin = np.isfinite(excess)
            if fin.any():
                near = max(near, float(excess[fin].max()))
            bad_total += int(bad.sum())
            if bad.any():
                top = max(top, float(excess[bad].max()))
                order = np.flatnonzero(bad)[np.argsort(-excess[bad])][:SHOWN]
                for k in order:
                    cell = (
                        int(cell_of_pose(s, p[k : k + 1])[0])
                        if kind == "random"
                        else _corner_cell(s, int(point[a + k]), int(f[k]))
                    )
                    found.append(
                        (
                            excess[k],
                            _report(ss, kind, p[k], cell, f[k], excess[k], beam[k], over[k]),
                        )
                    )
        tested[kind] = int(len(field))
        uncovered[kind] = bad_total
        worst[kind] = round(1000.0 * top, 3) if bad_total and np.isfinite(top) else None
        closest[kind] = round(1000.0 * near, 3) if np.isfinite(near) else None
        found.sort(key=lambda t: -t[0] if np.isfinite(t[0]) else -np.inf)
        cex += [r for _, r in found[:SHOWN]]
    return {
        "status": "failed" if any(uncovered.values()) else "ok",
        "tested": tested,
        "uncovered": uncovered,
        "worst_excess_mm": worst,
        "max_excess_mm": closest,
        "counterexamples": cex,
    }


# ---- coverage: proof ----------------------------------------------------------------------


def _enlarged(s: Setup, c: np.ndarray, h: np.ndarray):
    """Capsules enclosing every piece over boxes (centres c, half-widths h deg), three
    kinds per piece, each holding the piece's body at every pose of the box alone:

    0. the piece at the centre, its radius enlarged by its ends' motion bound;
    1. first order: the edges of conv(Z(a) u Z(b)) (fieldc.verify.zonotope), radius
       r + max(e(a), e(b));
    2. intervals: each end's x and y range over the box (each term of the chain at its
       extreme over its absolute angle's interval), the piece inside conv(A u B) of the
       two ends' rectangles (at every pose it is the segment between a point of A and one
       of B), radius r: the edges of A and B and the four segments joining their
       corresponding corners hold that hull's boundary (it is the union of the
       rectangles (1 - t) A + t B).

    Returns seg (n, C, 4), rad (n, C), piece (C,), kind (C,) and first (J + 1,): capsules
    come link by link, piece by piece."""
    pc = s.pieces
    seg_c = s.segments_m(c)
    joints = s.chain.frames(c)[0]
    hr = np.radians(h)
    n, n_pieces = seg_c.shape[0], seg_c.shape[1]
    ends = np.concatenate([seg_c[..., :2], seg_c[..., 2:]], axis=1)
    ends_link = np.concatenate([pc.link, pc.link])
    delta = motion_bound_m(ends, joints, ends_link, hr)
    grow = np.maximum(delta[:, :n_pieces], delta[:, n_pieces:])
    (lo_a, hi_a), (lo_b, hi_b) = _end_ranges(s, c, h, pc.va_m, pc.vb_m)
    segs, rads, piece, kind, link = [], [], [], [], []
    for p in range(n_pieces):
        m = int(pc.link[p])
        r = float(pc.radius_m[p])
        segs.append(seg_c[:, p, None, :])
        rads.append((r + grow[:, p] * (1.0 + 1e-12) + 1e-12)[:, None])
        a, b = seg_c[:, p, :2], seg_c[:, p, 2:]
        hull, count = first_order_hulls(
            np.ascontiguousarray(np.stack([a, b], axis=1)), joints, m + 1, hr
        )
        k = np.arange(hull.shape[1] - 1)
        nxt = np.where(k[None, :] + 1 < count[:, None], k[None, :] + 1, 0)
        segs.append(
            np.concatenate([hull[:, :-1], np.take_along_axis(hull, nxt[..., None], 1)], axis=2)
        )
        e = np.maximum(
            remainder_m(s.chain.lengths_m, m, float(np.hypot(*pc.va_m[p])), hr),
            remainder_m(s.chain.lengths_m, m, float(np.hypot(*pc.vb_m[p])), hr),
        )
        rads.append(np.repeat(((r + e) * (1.0 + 1e-12) + 1e-12)[:, None], len(k), axis=1))
        segs.append(_box_hull_edges(lo_a[:, p], hi_a[:, p], lo_b[:, p], hi_b[:, p]))
        rads.append(np.full((n, 12), r * (1.0 + 1e-12) + 1e-9))
        piece += [p] * (1 + len(k) + 12)
        kind += [0] + [1] * len(k) + [2] * 12
        link += [m] * (1 + len(k) + 12)
    return (
        np.ascontiguousarray(np.concatenate(segs, axis=1)),
        np.ascontiguousarray(np.concatenate(rads, axis=1)),
        np.array(piece, dtype=np.int64),
        np.array(kind, dtype=np.int64),
        link_first(np.array(link, dtype=np.int64), s.chain.n_joints),
    )


def _end_ranges(s: Setup, c: np.ndarray, h: np.ndarray, *points: np.ndarray) -> list:
    """Each body point's (link frame v (S, 2), on its piece's link) x and y range over
    the boxes: per array of points, (lo, hi) (n, S, 2), widened outward by a rounding
    guard."""
    pc = s.pieces
    lengths = s.chain.lengths_m
    phi_c = np.cumsum(np.radians(c), axis=1)
    phi_h = np.cumsum(np.radians(h), axis=1)
    p_lo, p_hi = phi_c - phi_h, phi_c + phi_h
    half = 0.5 * math.pi
    ranges = []
    for shift in (0.0, half):  # cos for x; sin(t) = cos(t - pi/2) for y
        top = np.cumsum(lengths[None, :] * _cos_max(p_lo - shift, p_hi - shift), axis=1)
        bot = -np.cumsum(
            lengths[None, :] * _cos_max(p_lo - shift + math.pi, p_hi - shift + math.pi), axis=1
        )
        ranges.append((top, bot))
    out = []
    for v in points:
        norm, arg = np.hypot(v[:, 0], v[:, 1]), np.arctan2(v[:, 1], v[:, 0])
        lo = np.empty((len(c), len(v), 2))
        hi = np.empty((len(c), len(v), 2))
        for p in range(len(v)):
            m = int(pc.link[p])
            for axis, shift in enumerate((0.0, half)):
                top, bot = ranges[axis]
                before_hi = top[:, m - 1] if m else 0.0
                before_lo = bot[:, m - 1] if m else 0.0
                lo_t, hi_t = p_lo[:, m] + arg[p] - shift, p_hi[:, m] + arg[p] - shift
                hi[:, p, axis] = s.chain.base_m[axis] + before_hi + norm[p] * _cos_max(lo_t, hi_t)
                lo[:, p, axis] = (
                    s.chain.base_m[axis]
                    + before_lo
                    - norm[p] * _cos_max(lo_t + math.pi, hi_t + math.pi)
                )
        out.append((lo - 1e-12 * (1.0 + np.abs(lo)), hi + 1e-12 * (1.0 + np.abs(hi))))
    return out


def _box_hull_edges(lo_a, hi_a, lo_b, hi_b) -> np.ndarray:
    """(n, 12, 4): the edges of rectangles A = [lo_a, hi_a] and B and the four segments
    joining their corresponding corners."""

    def corners(lo, hi):
        return [
            np.stack([lo[:, 0], lo[:, 1]], axis=1),
            np.stack([hi[:, 0], lo[:, 1]], axis=1),
            np.stack([hi[:, 0], hi[:, 1]], axis=1),
            np.stack([lo[:, 0], hi[:, 1]], axis=1),
        ]

    ca, cb = corners(lo_a, hi_a), corners(lo_b, hi_b)
    out = []
    for cs in (ca, cb):
        for i in range(4):
            out.append(np.concatenate([cs[i], cs[(i + 1) % 4]], axis=1))
    for i in range(4):
        out.append(np.concatenate([ca[i], cb[i]], axis=1))
    return np.stack(out, axis=1)


def _split_joint(s: Setup, h, ends, joints, failing_link):
    """The joint whose halving shrinks the failing links' motion bound most, and whether
    halving any joint shrinks it at all. failing_link: (n, J) bool."""
    n_joints = s.chain.n_joints
    ends_link = np.concatenate([s.pieces.link, s.pieces.link])
    failing_end = failing_link[:, ends_link]
    shrink = chord(np.radians(h)) - chord(np.radians(h / 2))
    gain = np.zeros_like(h)
    for j in range(n_joints):
        dist = np.hypot(*(ends - joints[:, j, None]).transpose(2, 0, 1))
        lever = np.where(failing_end & (ends_link >= j)[None, :], dist, 0.0).max(axis=1)
        gain[:, j] = shrink[:, j] * lever
    joint = np.argmax(gain, axis=1)
    return joint, gain[np.arange(len(h)), joint] > 0


def _halve(c, h, joint):
    rows = np.arange(len(c))
    hh = h.copy()
    hh[rows, joint] *= 0.5
    lo, hi = c.copy(), c.copy()
    lo[rows, joint] -= hh[rows, joint]
    hi[rows, joint] += hh[rows, joint]
    return np.vstack([lo, hi]), np.vstack([hh, hh])


def prove_coverage(
    ss: SlewScanner, max_depth: int = MAX_DEPTH, max_sub_cells: int = MAX_SUB_CELLS
) -> dict:
    s = ss.setup
    build = s.build
    field = build.field_of_cell.copy()
    cell_id = np.arange(len(field))
    if build.fallback is not None:
        fb = build.distances_mm[build.fallback]
        if not (fb[None, :] >= build.distances_mm).all():
            field = np.concatenate([field, np.full(len(field), build.fallback)])
            cell_id = np.concatenate([cell_id, cell_id])
    n_joints = s.chain.n_joints
    scan = _scan_args(s.beams)
    fields_m = np.ascontiguousarray(s.fields_m, dtype=np.float64)
    c, h = s.cell_boxes(cell_id)
    f, cid = field, cell_id
    depth = np.zeros(len(f), dtype=np.int64)
    lok = np.zeros((len(f), n_joints), dtype=bool)
    counts = {"cex": 0, "undecided": 0, "sub": 0, "proved_sub": 0}
    cex: list[dict] = []
    undecided: list[dict] = []
    refuted: set[int] = set()
    fit_args = (_slew(ss.geo), (ss.geo.a, ss.geo.b), scan, float(s.error_m), fields_m)
    lok = _top_level(ss, c, h, f, cid, fit_args)
    top = True
    while len(f):
        if not top:
            lok = lok | _fits(s, c, h, ~lok, f, fit_args)
        top = False
        fine: np.ndarray = np.asarray(lok.all(axis=1))
        counts["proved_sub"] += int(fine[depth > 0].sum())
        rest = np.flatnonzero(~fine)
        if not len(rest):
            break
        c, h, f, cid, depth, lok = c[rest], h[rest], f[rest], cid[rest], depth[rest], lok[rest]
        seg_c = s.segments_m(c)
        ends = np.concatenate([seg_c[..., :2], seg_c[..., 2:]], axis=1)
        joints = s.chain.frames(c)[0]
        excess, beam, over = crossing_excess(ss, c, f)
        bad = (excess > EPS_M) | (over > 1e-9)
        for k in np.flatnonzero(bad):
            counts["cex"] += 1
            refuted.add(int(f[k]))
            if len(cex) < SHOWN:
                cex.append(
                    _report(ss, "proof", c[k], int(cid[k]), f[k], excess[k], beam[k], over[k])
                )
        joint, can = _split_joint(s, h, ends, joints, ~lok)
        keep = ~bad
        gone = np.isin(f, list(refuted)) & keep
        room = max_sub_cells - counts["sub"]
        split = keep & ~gone & (depth < max_depth) & can
        if 2 * split.sum() > room:
            split[np.flatnonzero(split)[max(0, room // 2) :]] = False
        for k in np.flatnonzero(keep & ~split):
            counts["undecided"] += 1
            if len(undecided) < SHOWN:
                why = (
                    "its field already has a counterexample"
                    if gone[k]
                    else f"still undecided after {depth[k]} halvings"
                    if depth[k] >= max_depth or not can[k]
                    else "the sub-cell budget is spent"
                )
                undecided.append(
                    {
                        "scanner": ss.name,
                        "cell": int(cid[k]),
                        "where": cell_name(s, int(cid[k])),
                        "field": int(f[k]),
                        "box_deg": [
                            [float(a - b), float(a + b)] for a, b in zip(c[k], h[k], strict=True)
                        ],
                        "links": [s.joint_names[m] for m in np.flatnonzero(~lok[k])],
                        "why": why,
                    }
                )
        sel = np.flatnonzero(split)
        if not len(sel):
            break
        c, h = _halve(c[sel], h[sel], joint[sel])
        f = np.concatenate([f[sel], f[sel]])
        cid = np.concatenate([cid[sel], cid[sel]])
        depth = np.concatenate([depth[sel], depth[sel]]) + 1
        lok = np.vstack([lok[sel], lok[sel]])
        counts["sub"] += len(f)
    status = "failed" if counts["cex"] else "not proved" if counts["undecided"] else "ok"
    return {
        "status": status,
        "cells": int(len(build.field_of_cell)),
        "sub_cells": counts["sub"],
        "proved_sub_cells": counts["proved_sub"],
        "counterexamples": counts["cex"],
        "not_proved": counts["undecided"],
        "not_proved_cells": undecided,
        "counterexample_list": cex,
    }


def _top_level(ss: SlewScanner, c, h, f, cid, fit_args) -> np.ndarray:
    """Which links fit over the lookup cells: (n, J) bool. Link m's swept body depends
    only on joints 0..m, so it is checked once per distinct (cells of joints 0..m, field)."""
    s = ss.setup
    n_joints = s.chain.n_joints
    ok = np.zeros((len(f), n_joints), dtype=bool)
    n_keys = int(f.max()) + 1 if len(f) else 1
    for m in range(n_joints):
        stride = int(np.prod(s.build.counts[m + 1 :], dtype=np.int64))
        _, rep, inverse = np.unique(
            (cid // stride) * n_keys + f, return_index=True, return_inverse=True
        )
        todo = np.zeros((len(rep), n_joints), dtype=bool)
        todo[:, m] = True
        ok[:, m] = _fits(s, c[rep], h[rep], todo, f[rep], fit_args)[inverse.ravel(), m]
    return ok


def _fits(s: Setup, c, h, todo, f, fit_args) -> np.ndarray:
    """Which of the links todo (n, J) fit over the boxes (centres c, half-widths h) in
    fields f (n,): (n, J) bool, True where not checked. Taken FIT_ROWS boxes at a time
    (a box's capsules take a few kB)."""
    out = np.ones(todo.shape, dtype=bool)
    for a in range(0, len(f), FIT_ROWS):
        b = min(len(f), a + FIT_ROWS)
        seg, rad, piece, kind, first = _enlarged(s, c[a:b], h[a:b])
        out[a:b], _ = _boxes_fit(  # type: ignore[call-arg]
            seg, rad, piece, kind, first, np.ascontiguousarray(todo[a:b]), *fit_args,
            np.ascontiguousarray(f[a:b], dtype=np.int64), STRIP_M, MIN_STRIP_M, _chunks(b - a),
        )  # fmt: skip
    return out


# ---- the speed table -----------------------------------------------------------------------


def link_reach_r(ss: SlewScanner, seg: np.ndarray, end_x: np.ndarray | None = None) -> np.ndarray:
    """Each link's largest r (x - axis x) of its dilated body: (n, J). seg: (n, S, 4) piece
    ends; end_x: (n, 2S) the ends' x to use instead (an upper bound over a box)."""
    s = ss.setup
    n_pieces = seg.shape[1]
    if end_x is None:
        end_x = np.concatenate([seg[..., 0], seg[..., 2]], axis=1)
    x = np.maximum(end_x[:, :n_pieces], end_x[:, n_pieces:]) + s.pieces.radius_m[None, :]
    first = link_first(s.pieces.link, s.chain.n_joints)
    return np.maximum.reduceat(x, first[:-1], axis=1) - ss.geo.axis_x


def link_low_r(ss: SlewScanner, seg: np.ndarray) -> np.ndarray:
    """Each link's smallest r of its dilated body: (n, J)."""
    s = ss.setup
    x = np.minimum(seg[..., 0], seg[..., 2]) - s.pieces.radius_m[None, :]
    first = link_first(s.pieces.link, s.chain.n_joints)
    return np.minimum.reduceat(x, first[:-1], axis=1) - ss.geo.axis_x


def d_of_r(ss: SlewScanner, r: np.ndarray) -> np.ndarray:
    """(n, J) links' largest r -> (n,) the smallest slew angle, degrees."""
    g = ss.geo
    return d_min_deg(r, g.u_lo[None, :], g.u_hi[None, :], g.e, g.rmin).min(axis=1)


def speed_boxes(ss: SlewScanner, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres and half-widths (k, J) of cells widened for their own table speed."""
    s = ss.setup
    idx = np.unravel_index(np.asarray(cells, dtype=np.int64), s.build.counts)
    lo = np.stack([e[i] for e, i in zip(s.edges_deg, idx, strict=True)], axis=1)
    hi = np.stack([e[i + 1] for e, i in zip(s.edges_deg, idx, strict=True)], axis=1)
    widen = speed_widen_s(ss.geo, ss.latency_s, ss.speeds[cells])
    return 0.5 * (lo + hi), 0.5 * (hi - lo) + ss.joint_speed[None, :] * widen[:, None]


def _omega(ss: SlewScanner, d: np.ndarray) -> np.ndarray:
    return omega_of(d, ss.geo.total_s, ss.geo.deceleration)


def _too_fast(v: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    return v > allowed * (1.0 + SPEED_EPS) + SPEED_EPS


def check_speeds(
    ss: SlewScanner, samples: int, rng: np.random.Generator, split: bool = True
) -> dict:
    """The table's falsification and proof (split False: the top level only, the cells it
    does not prove counted as not proved)."""
    s = ss.setup
    v = ss.speeds
    n_cells = len(v)
    n_joints = s.chain.n_joints
    corners = np.array(
        [[1.0 if (o >> j) & 1 else -1.0 for j in range(n_joints)] for o in range(1 << n_joints)]
    )
    offsets = np.vstack([np.zeros((1, n_joints)), corners])  # centre, then corners
    d_sample = np.full(n_cells, np.inf)
    d_lower = np.full(n_cells, np.inf)
    per = max(1, BATCH // len(offsets))
    for a in range(0, n_cells, per):
        cells = np.arange(a, min(n_cells, a + per))
        c, h = speed_boxes(ss, cells)
        poses = (c[:, None, :] + offsets[None, :, :] * h[:, None, :]).reshape(-1, n_joints)
        r = link_reach_r(ss, s.segments_m(poses))
        d_sample[cells] = d_of_r(ss, r).reshape(len(cells), -1).min(axis=1)
        d_lower[cells] = _box_d_lower(ss, c, h)
    up = _omega(ss, d_sample)
    falsified = _too_fast(v, up)
    rand_bad: list[tuple[int, np.ndarray, float]] = []
    if samples:
        rand = random_poses(s, samples, rng)
        for a in range(0, samples, BATCH):
            p = rand[a : a + BATCH]
            cell = cell_of_pose(s, p)
            d = d_of_r(ss, link_reach_r(ss, s.segments_m(p)))
            bad = _too_fast(v[cell], _omega(ss, d))
            for k in np.flatnonzero(bad):
                rand_bad.append((int(cell[k]), p[k], float(d[k])))
            np.minimum.at(d_sample, cell, d)
    worst: dict[int, tuple[int, np.ndarray, float]] = {}
    for item in rand_bad:  # per cell its random pose with the smallest angle
        if item[0] not in worst or item[2] < worst[item[0]][2]:
            worst[item[0]] = item
    rand_bad = [worst[c] for c in sorted(worst) if not falsified[c]]
    up = _omega(ss, d_sample)
    top = _omega(ss, d_lower)
    proved = ~_too_fast(v, top)
    rest = np.flatnonzero(~proved & ~falsified)
    sub, undecided = _speed_split(ss, rest) if split else (0, [int(x) for x in rest])
    failures: list[dict] = []
    for k in np.flatnonzero(falsified)[:SHOWN]:
        failures.append(_speed_report(ss, int(k), float(d_sample[k]), float(up[k])))
    for k_cell, pose, d_pose in rand_bad[: max(0, SHOWN - len(failures))]:
        rep = _speed_report(ss, k_cell, d_pose, float(_omega(ss, np.array(d_pose))))
        rep["pose"] = s.describe(pose)
        rep["angles_deg"] = [float(x) for x in pose]
        failures.append(rep)
    n_fals = int(falsified.sum()) + len(rand_bad)
    cap = ss.geo.max_speed
    bound_up = np.minimum(up, cap)
    below = v < cap * (1.0 - 1e-12)
    ratio = v[below] / np.maximum(bound_up[below], 1e-300)
    mine = np.minimum(top, cap)
    return {
        "status": "failed" if n_fals else "not proved" if len(undecided) else "ok",
        "cells": int(n_cells),
        "falsified_cells": n_fals,
        "proved_top_level": int(proved.sum()),
        "proved_split": int((~proved & ~falsified).sum()) - len(undecided),
        "sub_boxes": sub,
        "not_proved": len(undecided),
        "not_proved_cells": [
            {
                "scanner": ss.name,
                "cell": int(k),
                "where": cell_name(s, int(k)),
                "speed_dps": float(v[k]),
            }
            for k in undecided[:SHOWN]
        ],  # fmt: skip
        "failures": failures,
        "slowest_dps": float(v.min()) if n_cells else None,
        "median_dps": float(np.median(v)) if n_cells else None,
        "share_at_max": float(np.mean(v >= cap * (1.0 - 1e-12))) if n_cells else None,
        "table_over_sampled_bound": _spread(ratio),
        "table_over_own_bound": _spread(v[below] / np.maximum(mine[below], 1e-300)),
    }


def _spread(x: np.ndarray) -> dict | None:
    """Largest, median and smallest of a ratio (None when there is none)."""
    if not len(x):
        return None
    return {
        "max": round(float(x.max()), 6),
        "median": round(float(np.median(x)), 6),
        "min": round(float(x.min()), 6),
    }


def _box_d_lower(ss: SlewScanner, c: np.ndarray, h: np.ndarray) -> np.ndarray:
    """A lower bound of D over boxes (centres c, half-widths h): each link's largest x
    over the box is at most the largest of its piece ends' bounds (box_end_x), plus the
    piece's radius (x is affine along a piece at every pose)."""
    seg = ss.setup.segments_m(c)
    return d_of_r(ss, link_reach_r(ss, seg, box_end_x(ss.setup, c, h, seg)))


def box_end_x(s: Setup, c: np.ndarray, h: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """An upper bound of every piece end's x over boxes (centres c, half-widths h deg;
    seg: the pieces at c): (n, 2S), the smallest of three bounds, each sound alone:

    - the motion bound: x(c) + delta (fieldc.verify.arm.motion_bound_m);
    - first order: x(q) - x(c) is at most sum_{j <= m} h_j |y(c) - J_j,y(c)|, the x extent
      of the end's zonotope (fieldc.verify.zonotope: generators i (p - J_j)), plus the
      remainder e(v) (v the end's place on its link m);
    - intervals: x = base x + sum_{k < m} l_k cos(phi_k) + |v| cos(phi_m + arg v), each
      term at its largest over its absolute angle's interval.
    """
    pc = s.pieces
    joints = s.chain.frames(c)[0]
    hr = np.radians(h)
    ends = np.concatenate([seg[..., :2], seg[..., 2:]], axis=1)
    ends_link = np.concatenate([pc.link, pc.link])
    by_motion = ends[..., 0] + motion_bound_m(ends, joints, ends_link, hr)
    first = np.empty_like(by_motion)
    v_norm = np.hypot(*np.concatenate([pc.va_m, pc.vb_m]).T)
    lengths = s.chain.lengths_m
    for k, m in enumerate(ends_link):
        lever = np.abs(ends[:, k, 1, None] - joints[:, : m + 1, 1])  # (n, m + 1)
        e = remainder_m(lengths, int(m), float(v_norm[k]), hr)
        first[:, k] = ends[:, k, 0] + (lever * hr[:, : m + 1]).sum(axis=1) + e
    (_, hi_a), (_, hi_b) = _end_ranges(s, c, h, pc.va_m, pc.vb_m)
    by_interval = np.concatenate([hi_a[..., 0], hi_b[..., 0]], axis=1)
    best = np.minimum(np.minimum(by_motion, first), by_interval)
    return best + 1e-12 * (1.0 + np.abs(best))


def _cos_max(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """max cos over [lo, hi] (radians, lo <= hi)."""
    k = np.ceil(lo / (2.0 * math.pi))
    top = k * (2.0 * math.pi) <= hi
    return np.where(top, 1.0, np.maximum(np.cos(lo), np.cos(hi)))


def _speed_split(ss: SlewScanner, cells: np.ndarray) -> tuple[int, list[int]]:
    """Halve the widened boxes of cells whose speed the top level did not prove: (sub-boxes
    examined, cells still not proved)."""
    s = ss.setup
    if not len(cells):
        return 0, []
    c, h = speed_boxes(ss, cells)
    owner = cells.copy()
    v = ss.speeds
    sub = 0
    failed: set[int] = set()
    for _ in range(SPEED_DEPTH):
        seg = s.segments_m(c)
        joints = s.chain.frames(c)[0]
        ends = np.concatenate([seg[..., :2], seg[..., 2:]], axis=1)
        fail_links = np.ones((len(c), s.chain.n_joints), dtype=bool)
        joint, can = _split_joint(s, h, ends, joints, fail_links)
        failed |= set(int(x) for x in owner[~can])
        keep = can & ~np.isin(owner, list(failed))
        if sub + 2 * int(keep.sum()) > SPEED_SUB_BOXES:
            failed |= set(int(x) for x in owner[keep])
            break
        c, h = _halve(c[keep], h[keep], joint[keep])
        owner = np.concatenate([owner[keep], owner[keep]])
        sub += len(owner)
        ok = ~_too_fast(v[owner], _omega(ss, _box_d_lower(ss, c, h)))
        c, h, owner = c[~ok], h[~ok], owner[~ok]
        if not len(owner):
            break
    failed |= set(int(x) for x in owner)  # what is left after the last halving
    return sub, sorted(failed)


def _speed_report(ss: SlewScanner, cell: int, d_deg: float, allowed: float) -> dict:
    v = float(ss.speeds[cell])
    return {
        "check": "speed",
        "scanner": ss.name,
        "cell": cell,
        "where": cell_name(ss.setup, cell),
        "speed_dps": v,
        "permitted_dps": round(allowed, 4) if math.isfinite(allowed) else None,
        "d_theta_deg": round(d_deg, 4) if math.isfinite(d_deg) else None,
        "what": (
            f"scanner {ss.name}, cell {cell} ({cell_name(ss.setup, cell)}): the table's slew "
            f"speed {v:g} deg/s exceeds the {allowed:.4f} deg/s a sampled pose permits "
            f"(detection to contact {d_deg:.4f} deg)"
        ),
    }


# ---- the blind zone -------------------------------------------------------------------------


def blind_links_seen(ss: SlewScanner, poses: np.ndarray) -> list[str]:
    """Links with a point in the blind zone (r <= 0 or rho < rmin) at one of poses."""
    s = ss.setup
    g = ss.geo
    seen = np.zeros(s.chain.n_joints, dtype=bool)
    for a in range(0, len(poses), BATCH):
        low = link_low_r(ss, s.segments_m(poses[a : a + BATCH]))
        blind = (low <= 0.0) | (np.hypot(np.maximum(low, 0.0), g.a[None, :]) < g.rmin)
        seen |= blind.any(axis=0)
    return [n for n, b in zip(s.joint_names, seen, strict=True) if b]
