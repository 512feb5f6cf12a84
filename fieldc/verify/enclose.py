"""Enclosures of what each link sweeps over a cell, and whether they fit its field.

A link is tried whole first when it is a convex outline (the hull of its corners'
first-order zonotopes, fieldc.verify.zonotope), else (and where that does not fit) piece
by piece: each piece's first-order hull, and where that does not fit either the tapered
capsule of the motion bound (fieldc.verify.swept). One enclosure that fits is enough.

An enclosure fits when its exact radial slack is >= 0: its parts are disks and polygons
whose farthest point in every beam's footprint is computed in closed form. Shapely
checks the same enclosure as a polygon circumscribing it, in the field's region drawn as
a polygon inside the true one (fieldc.verify.region): where both agree, two routes say
so. Where shapely cannot place a shape the exact check placed, the difference must be
below shapely's resolution: the polygon must lie in the field's region grown by
DISPUTE_M; then the exact check decides alone (counted as exact_only). A shape that
leaves the region by more is disputed and not placed (the proof splits it further).
The resolution is a distance, not a radial slack: a shape can sit far inside its own
beams and still graze a beam boundary ray, beyond which the next beam reaches much less.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from fieldc.verify.arm import beam_geometry, motion_bound_m, to_plane
from fieldc.verify.polygons import from_flat_rings, polygons
from fieldc.verify.region import RESOLUTION_M
from fieldc.verify.setup import Setup
from fieldc.verify.swept import (
    SEGMENTS,
    disk_slack_m,
    polygon_slack_m,
    tangent_quads_m,
    tapered_capsules_m,
)
from fieldc.verify.zonotope import (
    first_order_hulls_into,
    range_min_table,
    remainder_m,
    rounded_rings_flat,
    rounded_slack_bounded_m,
)

CHUNK = 2048  # cells per work unit, at most (its buffers stay in the caches: 8192 took 10% longer)
MIN_CHUNK = 256  # cells per work unit, at least (smaller batches are split 4 per worker)
MIN_RADIUS_M = 1e-6  # keeps every polygon two-dimensional
DISPUTE_M = RESOLUTION_M  # shapely's resolution: a polygon leaving the region by more is disputed


class Evaluator:
    """Checks batches of (sub-)cells link by link.

    run(...) -> ok (n, n_joints) bool and slack_m (n, n_joints) per link (links not asked
    for: True / inf). A piece is placed when the exact radial slack of one of its
    enclosures is >= 0 and shapely, given that enclosure's circumscribed polygon and the
    field's inscribed region, agrees; or, where shapely cannot place it, when the polygon
    leaves the region by at most DISPUTE_M (shapely's resolution). Counts: shapes,
    placed (by the exact check), shapely (confirmed), exact_only (shapely confirms to
    within DISPUTE_M only), disputed (shapely sees it farther out: not placed).
    """

    def __init__(self, setup: Setup):
        self.s = setup
        self.geo = _geo(setup)
        self.table = range_min_table(setup.regions.radius_m)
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
        return self.run_many([((centres_deg, halves_deg), field, links)])[0]

    def run_many(self, jobs):
        """Several batches at once, every chunk of every batch shared among the workers.

        jobs: [(boxes, field (n,), links)], boxes either (centres_deg, halves_deg), each
        (n, n_joints), or lookup cells: (n,) flat C-order indices, their widened boxes
        made chunk by chunk (Setup.cell_boxes). Returns [(ok, slack_m)] as run."""
        total = sum(len(field) for _, field, _ in jobs)
        size = min(CHUNK, max(MIN_CHUNK, -(-total // (4 * self.workers))))
        out, tasks = [], []
        for k, (_, field, _) in enumerate(jobs):
            n = len(field)
            out.append((np.ones((n, self.links), dtype=bool), np.full((n, self.links), np.inf)))
            tasks += [(k, slice(a, a + size)) for a in range(0, n, size)]

        def work(task):
            k, x = task
            boxes, field, links = jobs[k]
            if isinstance(boxes, tuple):
                centres, halves = boxes[0][x], boxes[1][x]
            else:
                centres, halves = self.s.cell_boxes(boxes[x])
            return self._chunk(centres, halves, field[x], links)

        for (k, x), (o, sk, counts) in zip(tasks, self.pool.map(work, tasks), strict=True):
            out[k][0][x], out[k][1][x] = o, sk
            for name, v in counts.items():
                self.counts[name] += v
        return out

    def _chunk(self, centres_deg, halves_deg, field, links):
        s = self.s
        n = len(field)
        regions = getattr(self._local, "regions", None)
        if regions is None:
            regions = self._local.regions = s.regions.copy()
            self._local.scratch = Scratch()
        joints, phi = s.chain.frames(centres_deg)
        cx = Context(
            s, regions, self.geo, self.table, self.pos, joints, phi, np.radians(halves_deg), field
        )
        cx.scratch = self._local.scratch
        ok = np.ones((n, self.links), dtype=bool)
        slack = np.full((n, self.links), np.inf)
        for m in links:
            ok[:, m], slack[:, m] = cx.link(m, cx.all_rows)
        return ok, slack, cx.counts


class Scratch:
    """One worker's reused buffers (fresh memory is slow to touch on some machines): a
    view of the wanted shape into a flat buffer per name, grown when too small. A view
    is valid until the same name is asked for again."""

    def __init__(self):
        self._flat: dict[str, np.ndarray] = {}

    def take(self, name: str, shape: tuple[int, ...], dtype=np.float64) -> np.ndarray:
        size = int(np.prod(shape))
        flat = self._flat.get(name)
        if flat is None or flat.size < size or flat.dtype != dtype:
            flat = self._flat[name] = np.empty(max(size, 1), dtype=dtype)
        return flat[:size].reshape(shape)


class Context:
    """One chunk of cells: their centre kinematics and half-widths, and the checks."""

    def __init__(self, s: Setup, regions, geo, table, pos, joints, phi, h_rad, field):
        self.s, self.regions, self.geo, self.table = s, regions, geo, table
        self.px, self.py = pos
        self.joints, self.phi, self.h, self.field = joints, phi, h_rad, field
        self.counts = {"shapes": 0, "placed": 0, "shapely": 0, "exact_only": 0, "disputed": 0}
        self.scratch = Scratch()
        self.all_rows = np.arange(len(field))

    def rows_of(self, a: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """a[rows], without the copy when rows are all the chunk's cells (all_rows)."""
        return a if rows is self.all_rows else a[rows]

    def hulls(self, points, joints, ng, h):
        """first_order_hulls into this worker's buffers (valid until the next call)."""
        n, k = points.shape[0], points.shape[1]
        hull = self.scratch.take("hull", (n, 2 * ng * k + 1, 2))
        count = self.scratch.take("count", (n,), np.int64)
        first_order_hulls_into(points, joints, ng, h, hull, count)
        return hull, count

    def rounded_slack(self, hull, count, rho, rows) -> np.ndarray:
        """zonotope.rounded_slack_m of the hulls (rows: their cells), by its bounded route."""
        dview = self.scratch.take("dview", (hull.shape[1], 5))
        args = (*self.slack_args(rows), self.table, dview)
        return rounded_slack_bounded_m(hull, count, rho, *args)

    def rounded(self, hull, count, rho, rows) -> np.ndarray:
        """Shapely polygons of the hulls rows dilated by rho: zonotope.rounded_polygons
        without the padding (repeats of the last corner: the same point set, fewer
        corners for shapely to test)."""
        flat = self.scratch.take("rings", (len(rows) * (SEGMENTS + hull.shape[1] + 1), 2))
        offsets = self.scratch.take("offsets", (len(rows) + 1,), np.int64)
        rounded_rings_flat(
            hull, count, rho, np.asarray(rows, dtype=np.int64), SEGMENTS, flat, offsets
        )
        return from_flat_rings(flat, offsets)

    def slack_args(self, rows):
        return (
            self.rows_of(self.field, rows),
            self.regions.radius_m,
            self.px,
            self.py,
            self.geo,
            self.s.beams.wedge,
        )

    def judge(self, rows, exact, polygon_of):
        """exact: (len(rows),) the best exact slack of one shape's enclosures;
        polygon_of(sub) -> shapely polygons of the enclosure that gave it (sub indexes
        rows). A shape shapely cannot place counts only when its polygon leaves the
        field's region by at most DISPUTE_M (shapely's resolution); else it is disputed
        and not placed. Returns ok, slack (len(rows),)."""
        accepted = exact >= 0.0
        sub = np.flatnonzero(accepted)
        placed = np.zeros(len(rows), dtype=bool)
        near = np.zeros(len(rows), dtype=bool)
        if len(sub):
            polygons = polygon_of(sub)
            fields = self.field[rows[sub]]
            placed[sub] = self.regions.holds(polygons, fields)
            miss = ~placed[sub]
            if miss.any():
                near[sub[miss]] = self.regions.within(polygons[miss], fields[miss])
        alone = accepted & ~placed
        disputed = alone & ~near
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
            ok3, slack3 = self.judge(rows[miss], ex, lambda sub: polygons(coords[sub]))
            ok[miss] = ok2 & ok3
            slack[miss] = np.maximum(slack[miss], np.minimum(slack2, slack3))
        return ok, slack

    def whole_outline(self, m, outline, rows):
        s = self.s
        verts = outline.vertices_m
        if not _convex(verts):
            return np.zeros(len(rows), dtype=bool), np.full(len(rows), -np.inf)
        h, joints = self.rows_of(self.h, rows), self.rows_of(self.joints, rows)
        pts = np.ascontiguousarray(
            to_plane(joints, self.rows_of(self.phi, rows), np.full(len(verts), m), verts)
        )
        far = float(np.hypot(verts[:, 0], verts[:, 1]).max())
        rho_z = np.maximum(
            float(s.fields_margin_m) + remainder_m(s.chain.lengths_m, m, far, h), MIN_RADIUS_M
        )
        hull, count = self.hulls(pts, joints, m + 1, h)
        exact = self.rounded_slack(hull, count, rho_z, rows)
        return self.judge(
            rows,
            exact,
            lambda sub: self.rounded(hull, count, rho_z, sub),
        )

    def pieces(self, m: int, rows):
        """Each piece of link m: the first-order hull, and where it does not fit the
        tapered capsule of the motion bound. All pieces must fit."""
        s, pc = self.s, self.s.pieces
        ids = np.flatnonzero(pc.link == m)
        joints, phi, h = (self.rows_of(a, rows) for a in (self.joints, self.phi, self.h))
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
            hull, count = self.hulls(np.stack([at, bt], axis=1), joints, m + 1, h)
            exact = self.rounded_slack(hull, count, rho_z, rows)
            use_caps = np.zeros(len(rows), dtype=bool)
            ra = rb = None
            miss = np.flatnonzero(exact < 0.0)
            if len(miss):
                if da is None or db is None:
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
                    out[z] = self.rounded(hull, count, rho_z, r)
                if (~z).any():
                    r = sub[~z]
                    out[~z] = polygons(tapered_capsules_m(at[r], ra[r], bt[r], rb[r]))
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
