"""Check 2, proof: every cell's swept region lies inside its field's region.

Every lookup cell (a closed box of joint angles, widened by max_speed * latency; the
widened box is what gets subdivided) is checked link by link (fieldc.verify.enclose:
exact enclosures, confirmed by shapely). A cell that does not fit is examined at its
centre with exact geometry (fieldc.verify.exact): a pose outside its field there is a
counterexample. Otherwise the cell is halved on the joint whose halving shrinks the
failing links' motion bound most, and the halves are checked in turn; a half inherits
the verdicts of the links before the halved joint (they move exactly as before) and of
every link that fits over the whole cell (it fits over each half: the enclosure that
decided it, its slack with it), so only the still failing links are checked again. Down to
MAX_DEPTH halvings and MAX_SUB_CELLS sub-cells in all; what is still undecided then is
"not proved". Once a field has a counterexample its other undecided cells are not split
further (refuted: fields known to have one beforehand; given as a function, it is asked
only once the top level is checked, so that the falsification can run beside it).

At the top level each link is checked once per distinct (cells of joints 0..m, field):
the first links' swept sets depend only on the first joints.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numba as nb
import numpy as np

from fieldc.verify.arm import chord
from fieldc.verify.enclose import Evaluator
from fieldc.verify.exact import pose_excess_at
from fieldc.verify.setup import Setup

MAX_DEPTH = 64  # halvings of one lookup cell
MAX_SUB_CELLS = 3_000_000  # sub-cells examined below the lookup cells, in all
EXCESS_EPS_M = 1e-9  # a pose is uncovered when it reaches this far beyond its field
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


def prove(
    setup: Setup,
    refuted: set[int] | Callable[[], Iterable[int]] | None = None,
    max_depth: int = MAX_DEPTH,
    max_sub_cells: int = MAX_SUB_CELLS,
    advance=None,
) -> ProofResult:
    s = setup
    build = s.build
    # each cell's box widened by max_speed * latency (Setup.cell_boxes): what it must
    # cover, split as a whole
    field = build.field_of_cell.copy()
    cell_id = np.arange(len(field))
    if build.fallback is not None:
        fb = build.distances_mm[build.fallback]
        if not (fb[None, :] >= build.distances_mm).all():
            # the fallback field must cover the whole box on its own
            field = np.concatenate([field, np.full(len(field), build.fallback)])
            cell_id = np.concatenate([cell_id, cell_id])
    n_fields = build.n_fields
    n_joints = s.chain.n_joints
    slack_min = np.full(n_fields, np.inf)
    used = np.bincount(field, minlength=n_fields) > 0
    ev = Evaluator(s)
    cex: list[dict] = []
    undecided: list[dict] = []
    counts = {"cex": 0, "undecided": 0, "sub": 0, "proved_sub": 0}
    ends_link = np.concatenate([s.pieces.link, s.pieces.link])
    try:
        ok, slack = _top_level(ev, s, cell_id, field)
        known = set((refuted() if callable(refuted) else refuted) or ())
        if advance:
            advance(1.0)
        done = ok.all(axis=1)
        np.minimum.at(slack_min, field[done], slack[done].min(axis=1))
        sel = ~done
        queue = (
            *s.cell_boxes(cell_id[sel]),
            field[sel],
            cell_id[sel],
            np.zeros(sel.sum(), int),
            ok[sel],
            slack[sel],
        )
        while len(queue[2]):
            c, h, f, cid, depth, lok, lsl = queue
            seg = s.segments_m(c)
            excess, beam, over = pose_excess_at(
                s.chain, s.pieces, c, s.beams, s.error_m, s.fields_m, f
            )
            bad = (excess > EXCESS_EPS_M) | (over > 1e-9)
            for k in np.flatnonzero(bad):
                counts["cex"] += 1
                known.add(int(f[k]))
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
            refuted_mask = np.isin(f, list(known)) & keep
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
            # links before the split joint do not move differently, and a link that fits
            # over the whole cell fits over each half: both keep their verdicts (and
            # slacks: the enclosure that decided them); the others are checked again
            again = ~ok2 & (np.arange(n_joints)[None, :] >= j2[:, None])
            mask = again @ (1 << np.arange(n_joints))
            groups = [(int(b), np.flatnonzero(mask == b)) for b in np.unique(mask)]
            links_of = {b: [m for m in range(n_joints) if b >> m & 1] for b, _ in groups}
            jobs = [((c2[rows2], h2[rows2]), f2[rows2], links_of[b]) for b, rows2 in groups]
            for (b, rows2), (o, sk) in zip(groups, ev.run_many(jobs), strict=True):
                links = np.array(links_of[b], dtype=np.int64)
                ok2[np.ix_(rows2, links)] = o[:, links]
                sl2[np.ix_(rows2, links)] = sk[:, links]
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


def _top_level(ev: Evaluator, s: Setup, cell_id: np.ndarray, field: np.ndarray):
    """Each link once per distinct (cells of joints 0..link, field); all links' batches
    at once. cell_id: (n,) flat lookup cells, field: (n,) -> ok, slack_m (n, n_joints)."""
    n = len(field)
    n_joints = s.chain.n_joints
    n_keys = int(field.max()) + 1
    ok = np.ones((n, n_joints), dtype=bool)
    slack = np.full((n, n_joints), np.inf)
    jobs: list = []
    inverses: list[np.ndarray | None] = []
    for m in range(n_joints):
        stride = int(np.prod(s.build.counts[m + 1 :], dtype=np.int64))
        key = (cell_id // stride) * n_keys + field  # (cells of joints 0..m, field)
        if m == n_joints - 1 and bool(np.all(key[1:] > key[:-1])):
            jobs.append((cell_id, field, [m]))  # every cell its own key, in order
            inverses.append(None)
            continue
        first, rank = distinct(key)
        jobs.append((cell_id[first], field[first], [m]))
        inverses.append(rank)
    for m, ((o, sl), inv) in enumerate(zip(ev.run_many(jobs), inverses, strict=True)):
        if inv is None:
            ok[:, m], slack[:, m] = o[:, m], sl[:, m]
        else:
            ok[:, m], slack[:, m] = o[inv, m], sl[inv, m]
    return ok, slack


def distinct(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.unique(key, return_index=True, return_inverse=True) without the sort where the
    keys are few: (first (u,) index of each distinct key's first row, keys ascending;
    inverse (n,) each row's rank). key: (n,) int64 >= 0."""
    key = np.ascontiguousarray(key, dtype=np.int64)
    space = int(key.max()) + 1 if len(key) else 0
    if space > 4 * len(key) + 1024:
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        return first, inverse.ravel()
    return _distinct(key, space)


@nb.njit(cache=True)
def _distinct(key, space):
    first_at = np.full(space, -1, dtype=np.int64)
    for i in range(key.shape[0]):
        if first_at[key[i]] < 0:
            first_at[key[i]] = i
    rank = np.empty(space, dtype=np.int64)
    u = 0
    for k in range(space):
        if first_at[k] >= 0:
            rank[k] = u
            u += 1
    first = np.empty(u, dtype=np.int64)
    for k in range(space):
        if first_at[k] >= 0:
            first[rank[k]] = first_at[k]
    inverse = np.empty(key.shape[0], dtype=np.int64)
    for i in range(key.shape[0]):
        inverse[i] = rank[key[i]]
    return first, inverse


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
