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

from fieldc.verify.arm import chord, motion_bound_m, to_plane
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
DISAGREE_M = 1e-9  # exact slack below -this for a shape shapely places: a bug
MAX_REPORTED = 20


@dataclass(frozen=True)
class ProofResult:
    """status: "ok" | "failed" (a counterexample) | "not proved" (undecided sub-cells).
    min_slack_mm: per field, the smallest radial slack of the shapes that decided it
    (None for a field with no cells, or when a shape leaves the field of view); negative
    where something pokes out."""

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
    for: True / inf). A link is placed when the exact radial slack of all its shapes is
    >= 0. Shapely checks the circumscribed polygons in the inscribed regions on the side:
    counts["shapely"] shapes it places too, counts["exact_only"] it cannot place (within
    its resolution: a shape closer to its field's edge than the polygons' excess), and
    counts["disagree"] it places although the exact slack is negative (a bug: reported).
    """

    def __init__(self, setup: Setup):
        self.s = setup
        self.geo = _geo(setup)
        self.pos = (float(setup.beams.position_m[0]), float(setup.beams.position_m[1]))
        self.links = setup.chain.n_joints
        self.counts = {"shapes": 0, "shapely": 0, "exact_only": 0, "disagree": 0}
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
        h_rad = np.radians(halves_deg)
        lengths = s.chain.lengths_m
        joints, phi = s.chain.frames(centres_deg)
        ok = np.ones((n, self.links), dtype=bool)
        slack = np.full((n, self.links), np.inf)
        counts = dict.fromkeys(self.counts, 0)
        px, py = self.pos
        regions = getattr(self._local, "regions", None)
        if regions is None:
            regions = self._local.regions = s.regions.copy()
        rho = regions.radius_m
        wedge = s.beams.wedge

        def record(m: int, alternatives: list[tuple[np.ndarray, np.ndarray]]) -> None:
            """alternatives: (polygon corners for shapely, exact slack) of enclosures of
            the same swept set: one that fits is enough."""
            placed = np.zeros(n, dtype=bool)
            exact = np.full(n, -np.inf)
            for coords, ex in alternatives:
                placed |= regions.holds(shapely.polygons(coords), field)
                exact = np.maximum(exact, ex)
            counts["shapes"] += n
            counts["shapely"] += int((placed & (exact >= 0.0)).sum())
            counts["exact_only"] += int((~placed & (exact >= 0.0)).sum())
            counts["disagree"] += int((placed & (exact < -DISAGREE_M)).sum())
            ok[:, m] &= exact >= 0.0
            slack[:, m] = np.minimum(slack[:, m], exact)

        pc = s.pieces
        for m in links:
            pieces = np.flatnonzero(pc.link == m)
            if len(pieces):
                link = pc.link[pieces]
                a = to_plane(joints, phi, link, pc.va_m[pieces])
                b = to_plane(joints, phi, link, pc.vb_m[pieces])
                da = motion_bound_m(a, joints, link, h_rad)
                db = motion_bound_m(b, joints, link, h_rad)
                for t, p in enumerate(pieces):
                    at, bt = np.ascontiguousarray(a[:, t]), np.ascontiguousarray(b[:, t])
                    # enclosure 1: the tapered capsule of the motion bound
                    ra = np.maximum(pc.radius_m[p] + da[:, t], MIN_RADIUS_M)
                    rb = np.maximum(pc.radius_m[p] + db[:, t], MIN_RADIUS_M)
                    quad, nested = tangent_quads_m(at, ra, bt, rb)
                    exact = np.minimum(
                        disk_slack_m(at, ra, field, rho, px, py, self.geo, wedge),
                        disk_slack_m(bt, rb, field, rho, px, py, self.geo, wedge),
                    )
                    q = polygon_slack_m(quad, field, rho, px, py, self.geo, wedge)
                    exact = np.minimum(exact, np.where(nested, np.inf, q))
                    caps = (tapered_capsules_m(at, ra, bt, rb), exact)
                    # enclosure 2: first order plus remainder
                    e = np.maximum(
                        remainder_m(lengths, m, float(np.hypot(*pc.va_m[p])), h_rad),
                        remainder_m(lengths, m, float(np.hypot(*pc.vb_m[p])), h_rad),
                    )
                    rho_z = np.maximum(pc.radius_m[p] + e, MIN_RADIUS_M)
                    hull, count = first_order_hulls(at, bt, joints, m + 1, h_rad)
                    zono = (
                        rounded_polygons(hull, count, rho_z, SEGMENTS),
                        rounded_slack_m(hull, count, rho_z, field, rho, px, py, self.geo, wedge),
                    )
                    record(m, [caps, zono])
            for ol in s.outlines:
                if ol.link != m:
                    continue
                k = len(ol.vertices_m)
                coords = np.ascontiguousarray(
                    to_plane(joints, phi, np.full(k, ol.link), ol.vertices_m)
                )
                record(m, [(coords, polygon_slack_m(coords, field, rho, px, py, self.geo, wedge))])
        return ok, slack, counts


def _geo(s: Setup) -> np.ndarray:
    lo, hi = s.beams.fov_units
    b = s.beams
    return np.array(
        [b.rotation_deg, b.mirror, b.start_deg, b.resolution_deg, b.centre_device_deg, lo, hi]
    )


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
            np.minimum.at(slack_min, f[bad], leaf_slack[bad])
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
            np.minimum.at(slack_min, f[stuck], leaf_slack[stuck])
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
    problems = []
    if ev.counts["disagree"]:
        problems.append(
            f"proof: shapely places {ev.counts['disagree']} shapes that the exact radial check "
            "finds outside their field: a bug in verify, the proof is void"
        )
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
