"""Check 2, proof: every cell's swept region lies inside its field's region (shapely).

For each lookup cell (a closed box of joint angles, widened by max_speed * latency; the
widened box is what gets subdivided) each body piece's swept set is enclosed twice: in
the tapered capsule of the motion bound (fieldc.verify.swept) and in the first-order hull
with its remainder (fieldc.verify.zonotope); one enclosure that fits is enough.

A piece fits when the exact radial slack of the enclosure is >= 0: the enclosure's parts
are disks and polygons whose farthest point in every beam's footprint is computed in
closed form. Shapely checks the same enclosures as polygons circumscribing them, in the
field's region as a polygon inside the true one (fieldc.verify.region): where it agrees,
two routes say so; where a shape is closer to its field's edge than the polygons' excess
shapely cannot place it and the exact check decides alone (counted and reported); where
shapely places a shape that the exact check finds outside, verify has a bug and the proof
is void.

A cell that does not fit is examined at its centre with exact geometry
(fieldc.verify.exact): a pose outside its field there is a counterexample. Otherwise the
cell is halved on the joint whose motion bound shrinks most, and the halves are checked
in turn, down to MAX_DEPTH halvings and MAX_SUB_CELLS sub-cells in all; what is still
undecided then is "not proved". Once a field has a counterexample its other undecided
cells are not split further.

The first links' swept sets depend only on the first joints' cells, so at the top level
each link is checked once per distinct (cells of joints 0..m, field).
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import shapely

from fieldc.verify.arm import beam_geometry, chord, motion_bound_m, to_plane
from fieldc.verify.exact import pose_excess_m
from fieldc.verify.setup import Setup
from fieldc.verify.swept import (
    SEGMENTS,
    disk_slack_m,
    polygon_slack_m,
    tangent_quads_m,
    tapered_capsules_m,
)
from fieldc.verify.zonotope import first_order_hulls, remainder_m, rounded_polygons, rounded_slack_m

MAX_DEPTH = 64  # halvings of one lookup cell
MAX_SUB_CELLS = 3_000_000  # sub-cells examined below the lookup cells, in all
CHUNK = 8192  # cells per work unit
MIN_RADIUS_M = 1e-6  # keeps every polygon two-dimensional
EXCESS_EPS_M = 1e-9  # a pose is uncovered when it reaches this far beyond its field
DISPUTE_M = 0.005  # shapely's resolution: farther inside than this it must agree
MAX_REPORTED = 20


@dataclass(frozen=True)
class ProofResult:
    """status: "ok" | "failed" (a counterexample) | "not proved" (undecided sub-cells).
    min_slack_mm: per field, the smallest radial slack of the shapes that decided it
    (None for a field with no cells, or when only shapes leaving the field of view
    decided it); negative where something pokes out: at a counterexample, the exact
    amount the field falls short by."""

    status: str
    min_slack_mm: tuple[float | None, ...]
    cells: int
    sub_cells: int
    proved_sub_cells: int
    counterexamples: tuple[dict, ...]
    n_counterexamples: int
    not_proved: tuple[dict, ...]
    n_not_proved: int
    shapes: dict  # shapes checked; placed by shapely too; by the exact check only; disputed
    problems: tuple[str, ...]


def grid_cells(setup: Setup) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """centres_deg, halves_deg: (n_cells, n_joints); index: (n_cells, n_joints) int64."""
    idx = np.stack(
        [
            m.ravel()
            for m in np.meshgrid(*[np.arange(len(e) - 1) for e in setup.edges_deg], indexing="ij")
        ],
        axis=1,
    )
    lo = np.stack([e[idx[:, j]] for j, e in enumerate(setup.edges_deg)], axis=1)
    hi = np.stack([e[idx[:, j] + 1] for j, e in enumerate(setup.edges_deg)], axis=1)
    return 0.5 * (lo + hi), 0.5 * (hi - lo), idx


class _Evaluator:
    """Checks batches of (sub-)cells link by link.

    run(...) -> ok (n, n_joints) bool and slack_m (n, n_joints) per link (links not asked
    for: True / inf). A piece is placed when the exact radial slack of one of its
    enclosures is >= 0 and shapely, given that enclosure's circumscribed polygon and the
    field's inscribed region, agrees; or, where shapely cannot place it, when it lies
    within DISPUTE_M of the field's edge (closer than shapely can resolve). Counts:
    shapes, placed (by the exact check), shapely (confirmed), exact_only (within
    DISPUTE_M, shapely unable), disputed (farther in, shapely disagrees: not placed).
    """

    def __init__(self, setup: Setup):
        self.s = setup
        self.geo = _geo(setup)
        self.pos = (float(setup.beams.position_m[0]), float(setup.beams.position_m[1]))
        self.links = setup.chain.n_joints
        self.counts = {"shapes": 0, "placed": 0, "shapely": 0, "exact_only": 0, "disputed": 0}
        self.workers = max(1, min(4, os.cpu_count() or 1))
        self.pool = ThreadPoolExecutor(max_workers=self.workers)
        self._local = threading.local()
        self._warm()

    def _warm(self) -> None:
        """Compile the numba routines once, on this thread, before the pool uses them."""
        s = self.s
        c = np.array([[0.5 * (e[0] + e[-1]) for e in s.edges_deg]])
        self._chunk(c, np.zeros_like(c), np.zeros(1, dtype=np.int64), list(range(self.links)))
        self.counts = dict.fromkeys(self.counts, 0)

    def close(self) -> None:
        self.pool.shutdown()

    def run(self, centres_deg, halves_deg, field, links):
        n = len(field)
        starts = list(range(0, n, CHUNK))
        ok = np.ones((n, self.links), dtype=bool)
        slack = np.full((n, self.links), np.inf)
        if not starts:
            return ok, slack
        sl = [slice(a, a + CHUNK) for a in starts]
        parts = self.pool.map(
            lambda x: self._chunk(centres_deg[x], halves_deg[x], field[x], links), sl
        )
        for x, (o, sk, counts) in zip(sl, parts, strict=True):
            ok[x], slack[x] = o, sk
            for k, v in counts.items():
                self.counts[k] += v
        return ok, slack

    def _chunk(self, centres_deg, halves_deg, field, links):
        s = self.s
        n = len(field)
        regions = getattr(self._local, "regions", None)
        if regions is None:
            regions = self._local.regions = s.regions.copy()
        joints, phi = s.chain.frames(centres_deg)
        cx = _Context(s, regions, self.geo, self.pos, joints, phi, np.radians(halves_deg), field)
        ok = np.ones((n, self.links), dtype=bool)
        slack = np.full((n, self.links), np.inf)
        all_rows = np.arange(n)
        for m in links:
            ok[:, m], slack[:, m] = cx.link(m, all_rows)
        return ok, slack, cx.counts


class _Context:
    """One chunk of cells: their centre kinematics and half-widths, and the checks."""

    def __init__(self, s: Setup, regions, geo, pos, joints, phi, h_rad, field):
        self.s, self.regions, self.geo = s, regions, geo
        self.px, self.py = pos
        self.joints, self.phi, self.h, self.field = joints, phi, h_rad, field
        self.counts = {"shapes": 0, "placed": 0, "shapely": 0, "exact_only": 0, "disputed": 0}

    def slack_args(self, rows):
        return (
            self.field[rows],
            self.regions.radius_m,
            self.px,
            self.py,
            self.geo,
            self.s.beams.wedge,
        )

    def judge(self, rows, exact, polygon_of):
        """exact: (len(rows),) the best exact slack of one shape's enclosures;
        polygon_of(sub) -> shapely polygons of the enclosure that gave it (sub indexes
        rows). A shape shapely cannot place counts only within DISPUTE_M of its field's
        edge (shapely's resolution); farther in, it is disputed and not placed.
        Returns ok, slack (len(rows),)."""
        accepted = exact >= 0.0
        sub = np.flatnonzero(accepted)
        placed = np.zeros(len(rows), dtype=bool)
        if len(sub):
            placed[sub] = self.regions.holds(polygon_of(sub), self.field[rows[sub]])
        alone = accepted & ~placed
        disputed = alone & (exact >= DISPUTE_M)
        c = self.counts
        c["shapes"] += len(rows)
        c["placed"] += int(accepted.sum())
        c["shapely"] += int(placed.sum())
        c["exact_only"] += int((alone & ~disputed).sum())
        c["disputed"] += int(disputed.sum())
        return accepted & ~disputed, exact

    def link(self, m: int, rows):
        """Verdict and slack of link m for the cells rows: a convex outline is tried
        whole first; what does not fit is tried piece by piece."""
        s = self.s
        outline = next((o for o in s.outlines if o.link == m), None)
        if outline is None:
            return self.pieces(m, rows)
        ok, slack = self.whole_outline(m, outline, rows)
        miss = np.flatnonzero(~ok)
        if len(miss):
            ok2, slack2 = self.pieces(m, rows[miss])
            k = len(outline.vertices_m)
            coords = np.ascontiguousarray(
                to_plane(
                    self.joints[rows[miss]], self.phi[rows[miss]], np.full(k, m), outline.vertices_m
                )
            )
            ex = polygon_slack_m(coords, *self.slack_args(rows[miss]))
            ok3, slack3 = self.judge(rows[miss], ex, lambda sub: shapely.polygons(coords[sub]))
            ok[miss] = ok2 & ok3
            slack[miss] = np.maximum(slack[miss], np.minimum(slack2, slack3))
        return ok, slack

    def whole_outline(self, m, outline, rows):
        s = self.s
        verts = outline.vertices_m
        if not _convex(verts):
            return np.zeros(len(rows), dtype=bool), np.full(len(rows), -np.inf)
        h = self.h[rows]
        pts = np.ascontiguousarray(
            to_plane(self.joints[rows], self.phi[rows], np.full(len(verts), m), verts)
        )
        far = float(np.hypot(verts[:, 0], verts[:, 1]).max())
        rho_z = np.maximum(
            float(s.fields_margin_m) + remainder_m(s.chain.lengths_m, m, far, h), MIN_RADIUS_M
        )
        hull, count = first_order_hulls(pts, self.joints[rows], m + 1, h)
        exact = rounded_slack_m(hull, count, rho_z, *self.slack_args(rows))
        return self.judge(
            rows,
            exact,
            lambda sub: shapely.polygons(
                rounded_polygons(hull[sub], count[sub], rho_z[sub], SEGMENTS)
            ),
        )

    def pieces(self, m: int, rows):
        """Each piece of link m: the first-order hull, and where it does not fit the
        tapered capsule of the motion bound. All pieces must fit."""
        s, pc = self.s, self.s.pieces
        ids = np.flatnonzero(pc.link == m)
        joints, phi, h = self.joints[rows], self.phi[rows], self.h[rows]
        link = pc.link[ids]
        a = to_plane(joints, phi, link, pc.va_m[ids])
        b = to_plane(joints, phi, link, pc.vb_m[ids])
        ok = np.ones(len(rows), dtype=bool)
        slack = np.full(len(rows), np.inf)
        da = db = None
        for t, p in enumerate(ids):
            at, bt = np.ascontiguousarray(a[:, t]), np.ascontiguousarray(b[:, t])
            e = np.maximum(
                remainder_m(s.chain.lengths_m, m, float(np.hypot(*pc.va_m[p])), h),
                remainder_m(s.chain.lengths_m, m, float(np.hypot(*pc.vb_m[p])), h),
            )
            rho_z = np.maximum(pc.radius_m[p] + e, MIN_RADIUS_M)
            hull, count = first_order_hulls(np.stack([at, bt], axis=1), joints, m + 1, h)
            exact = rounded_slack_m(hull, count, rho_z, *self.slack_args(rows))
            use_caps = np.zeros(len(rows), dtype=bool)
            ra = rb = None
            miss = np.flatnonzero(exact < 0.0)
            if len(miss):
                if da is None:
                    da = motion_bound_m(a, joints, link, h)
                    db = motion_bound_m(b, joints, link, h)
                ra = np.maximum(pc.radius_m[p] + da[:, t], MIN_RADIUS_M)
                rb = np.maximum(pc.radius_m[p] + db[:, t], MIN_RADIUS_M)
                caps = _capsule_slack(
                    at[miss], ra[miss], bt[miss], rb[miss], *self.slack_args(rows[miss])
                )
                better = caps > exact[miss]
                exact[miss[better]] = caps[better]
                use_caps[miss[better]] = True

            def polygon_of(
                sub,
                hull=hull,
                count=count,
                rho_z=rho_z,
                use_caps=use_caps,
                at=at,
                bt=bt,
                ra=ra,
                rb=rb,
            ):
                out = np.empty(len(sub), dtype=object)
                z = ~use_caps[sub]
                if z.any():
                    r = sub[z]
                    out[z] = shapely.polygons(
                        rounded_polygons(hull[r], count[r], rho_z[r], SEGMENTS)
                    )
                if (~z).any():
                    r = sub[~z]
                    out[~z] = shapely.polygons(tapered_capsules_m(at[r], ra[r], bt[r], rb[r]))
                return out

            o, sl = self.judge(rows, exact, polygon_of)
            ok &= o
            slack = np.minimum(slack, sl)
        return ok, slack


def _convex(vertices: np.ndarray) -> bool:
    """Is the polygon convex (all turns one way)?"""
    d = np.roll(vertices, -1, axis=0) - vertices
    turn = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    return bool((turn >= 0).all() or (turn <= 0).all())


def _capsule_slack(a, ra, b, rb, field, rho, px, py, geo, wedge) -> np.ndarray:
    """Exact radial slack of tapered capsules: two disks and their tangent quadrilateral."""
    quad, nested = tangent_quads_m(a, ra, b, rb)
    exact = np.minimum(
        disk_slack_m(a, ra, field, rho, px, py, geo, wedge),
        disk_slack_m(b, rb, field, rho, px, py, geo, wedge),
    )
    q = polygon_slack_m(quad, field, rho, px, py, geo, wedge)
    return np.minimum(exact, np.where(nested, np.inf, q))


def _geo(s: Setup) -> np.ndarray:
    return beam_geometry(s.beams)


def prove(
    setup: Setup,
    refuted: set[int] | None = None,
    max_depth: int = MAX_DEPTH,
    max_sub_cells: int = MAX_SUB_CELLS,
    advance=None,
) -> ProofResult:
    s = setup
    build = s.build
    refuted = set(refuted or ())
    centres, halves, idx = grid_cells(s)
    halves = halves + s.widen_deg  # the box each cell must cover; split as a whole
    field = build.field_of_cell.copy()
    cell_id = np.arange(len(field))
    if build.fallback is not None:
        fb = build.distances_mm[build.fallback]
        if not (fb[None, :] >= build.distances_mm).all():
            # the fallback field must cover the whole box on its own
            centres, halves, idx = (np.vstack([x, x]) for x in (centres, halves, idx))
            field = np.concatenate([field, np.full(len(field), build.fallback)])
            cell_id = np.concatenate([cell_id, cell_id])
    n_fields = build.n_fields
    n_joints = s.chain.n_joints
    slack_min = np.full(n_fields, np.inf)
    used = np.bincount(field, minlength=n_fields) > 0
    ev = _Evaluator(s)
    cex: list[dict] = []
    undecided: list[dict] = []
    counts = {"cex": 0, "undecided": 0, "sub": 0, "proved_sub": 0}
    ends_link = np.concatenate([s.pieces.link, s.pieces.link])
    try:
        ok, slack = _top_level(ev, s, centres, halves, idx, field)
        if advance:
            advance(1.0)
        done = ok.all(axis=1)
        np.minimum.at(slack_min, field[done], slack[done].min(axis=1))
        sel = ~done
        queue = (
            centres[sel],
            halves[sel],
            field[sel],
            cell_id[sel],
            np.zeros(sel.sum(), int),
            ok[sel],
            slack[sel],
        )
        while len(queue[2]):
            c, h, f, cid, depth, lok, lsl = queue
            seg = s.segments_m(c)
            excess, beam, over = pose_excess_m(
                seg, s.pieces.radius_m, s.beams, s.error_m, s.fields_m, f
            )
            bad = (excess > EXCESS_EPS_M) | (over > 1e-9)
            for k in np.flatnonzero(bad):
                counts["cex"] += 1
                refuted.add(int(f[k]))
                if len(cex) < MAX_REPORTED:
                    cex.append(
                        _pose_report(s, "proof", c[k], int(f[k]), excess[k], beam[k], over[k])
                    )
            leaf_slack = lsl.min(axis=1)
            # a counterexample's field is short by its exact excess there
            np.minimum.at(
                slack_min, f[bad], -np.where(np.isfinite(excess[bad]), excess[bad], np.inf)
            )
            keep = ~bad
            refuted_mask = np.isin(f, list(refuted)) & keep
            # split the joint that shrinks the failing links' motion bound most
            joints_c = s.chain.frames(c)[0]
            ends = np.concatenate([seg[..., :2], seg[..., 2:]], axis=1)  # (n, E, 2)
            failing_end = ~lok[:, ends_link]  # (n, E)
            shrink = chord(np.radians(h)) - chord(np.radians(h / 2))  # (n, J)
            gain = np.zeros_like(h)
            for j in range(n_joints):
                dist = np.hypot(*(ends - joints_c[:, j, None]).transpose(2, 0, 1))
                lever = np.where(failing_end & (ends_link >= j)[None, :], dist, 0.0).max(axis=1)
                gain[:, j] = shrink[:, j] * lever
            joint = np.argmax(gain, axis=1)
            can_split = gain[np.arange(len(f)), joint] > 0
            room = max_sub_cells - counts["sub"]
            split = keep & ~refuted_mask & (depth < max_depth) & can_split
            if 2 * split.sum() > room:
                split[np.flatnonzero(split)[max(0, room // 2) :]] = False
            stuck = keep & ~split
            for k in np.flatnonzero(stuck):
                counts["undecided"] += 1
                if len(undecided) < MAX_REPORTED:
                    why = (
                        "its field already has a counterexample"
                        if refuted_mask[k]
                        else f"still undecided after {depth[k]} halvings"
                        if depth[k] >= max_depth or not can_split[k]
                        else "the sub-cell budget is spent"
                    )
                    undecided.append(
                        _cell_report(s, c[k], h[k], int(f[k]), int(cid[k]), why, leaf_slack[k])
                    )
            finite = stuck & np.isfinite(leaf_slack)
            np.minimum.at(slack_min, f[finite], leaf_slack[finite])
            sel = np.flatnonzero(split)
            if not len(sel):
                break
            j = joint[sel]
            rows = np.arange(len(sel))
            hh = h[sel].copy()
            hh[rows, j] *= 0.5
            lo, hi = c[sel].copy(), c[sel].copy()
            lo[rows, j] -= hh[rows, j]
            hi[rows, j] += hh[rows, j]
            c2, h2 = np.vstack([lo, hi]), np.vstack([hh, hh])
            f2 = np.concatenate([f[sel], f[sel]])
            cid2 = np.concatenate([cid[sel], cid[sel]])
            d2 = np.concatenate([depth[sel], depth[sel]]) + 1
            j2 = np.concatenate([j, j])
            ok2 = np.concatenate([lok[sel], lok[sel]])
            sl2 = np.concatenate([lsl[sel], lsl[sel]])
            counts["sub"] += len(f2)
            # links before the split joint do not move differently: keep their verdicts
            for jj in np.unique(j2):
                rows2 = np.flatnonzero(j2 == jj)
                o, sk = ev.run(c2[rows2], h2[rows2], f2[rows2], list(range(int(jj), n_joints)))
                ok2[rows2, jj:] = o[:, jj:]
                sl2[rows2, jj:] = sk[:, jj:]
            fine = ok2.all(axis=1)
            counts["proved_sub"] += int(fine.sum())
            np.minimum.at(slack_min, f2[fine], sl2[fine].min(axis=1))
            nok = ~fine
            queue = (c2[nok], h2[nok], f2[nok], cid2[nok], d2[nok], ok2[nok], sl2[nok])
            if advance:
                advance(0.0, f"{counts['sub']} sub-cells")
    finally:
        ev.close()
    problems: list[str] = []
    status = (
        "failed" if counts["cex"] else "not proved" if counts["undecided"] or problems else "ok"
    )
    slack_mm = tuple(
        float(np.round(1000.0 * slack_min[k], 3)) if used[k] and np.isfinite(slack_min[k]) else None
        for k in range(n_fields)
    )
    return ProofResult(
        status=status,
        min_slack_mm=slack_mm,
        cells=len(build.field_of_cell),
        sub_cells=counts["sub"],
        proved_sub_cells=counts["proved_sub"],
        counterexamples=tuple(cex),
        n_counterexamples=counts["cex"],
        not_proved=tuple(undecided),
        n_not_proved=counts["undecided"],
        shapes=dict(ev.counts),
        problems=tuple(problems),
    )


def _top_level(ev: _Evaluator, s: Setup, centres, halves, idx, field):
    """Each link once per distinct (cells of joints 0..link, field)."""
    n = len(field)
    n_joints = s.chain.n_joints
    ok = np.ones((n, n_joints), dtype=bool)
    slack = np.full((n, n_joints), np.inf)
    dims = tuple(int(idx[:, j].max()) + 1 for j in range(n_joints))
    for m in range(n_joints):
        key = np.ravel_multi_index(tuple(idx[:, : m + 1].T), dims[: m + 1])
        key = key * (int(field.max()) + 1) + field
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        o, sl = ev.run(centres[first], halves[first], field[first], [m])
        ok[:, m] = o[inverse.ravel(), m]
        slack[:, m] = sl[inverse.ravel(), m]
    return ok, slack


def _pose_report(s: Setup, check: str, angles, field: int, excess, beam, over) -> dict:
    angles = [float(a) for a in angles]
    out = {
        "check": check,
        "angles_deg": angles,
        "pose": s.describe(angles),
        "field": field,
    }
    if over > 1e-9:
        out["beam"] = None
        out["outside_fov_deg"] = (
            None if over >= 1e8 else round(float(over) * s.beams.resolution_deg, 4)
        )
        out["excess_mm"] = None if not np.isfinite(excess) else round(1000.0 * float(excess), 3)
        out["what"] = (
            "the scanner lies inside the arm"
            if over >= 1e8
            else f"the arm leaves the field of view by {out['outside_fov_deg']} deg"
        )
    else:
        out["beam"] = int(beam)
        out["excess_mm"] = round(1000.0 * float(excess), 3)
        out["what"] = (
            f"beam {int(beam)}: the arm reaches {out['excess_mm']} mm beyond field {field}"
        )
    return out


def _cell_report(s: Setup, centre, half, field: int, cell: int, why: str, slack_m) -> dict:
    box = [[float(c - h), float(c + h)] for c, h in zip(centre, half, strict=True)]
    where = ", ".join(
        f"{n} {lo:.4f}..{hi:.4f}" for n, (lo, hi) in zip(s.joint_names, box, strict=True)
    )
    return {
        "cell": cell,
        "field": field,
        "box_deg": box,
        "where": where,
        "why": why,
        "slack_mm": round(1000.0 * float(slack_m), 3) if np.isfinite(slack_m) else None,
    }
