"""Check 3, falsification: random continuous poses and the cells' corners, exact geometry.

Random poses are uniform in the joint box and take the field the lookup gives them.
Cells are closed boxes, so a corner must be covered by the field of every cell it
belongs to: each distinct (grid point, field) pair is one test. A pose is a
counterexample when the dilated arm reaches beyond its field on some beam (by more than
a nanometre) or leaves the field of view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from fieldc.verify.exact import grid_excess_m, pose_excess_at
from fieldc.verify.proof import EXCESS_EPS_M, MAX_REPORTED, _pose_report
from fieldc.verify.setup import Setup

BATCH = 100_000


@dataclass(frozen=True)
class FalsifyResult:
    """Per kind ("random", "corners"): poses tested, poses uncovered, the worst excess
    (mm; None if no pose reaches beyond), the largest excess over all poses (mm, negative:
    the closest any pose comes to its field's edge), the worst counterexamples."""

    tested: dict[str, int]
    uncovered: dict[str, int]
    worst_excess_mm: dict[str, float | None]
    max_excess_mm: dict[str, float | None]
    uncovered_fields: tuple[int, ...]
    counterexamples: tuple[dict, ...]

    @property
    def ok(self) -> bool:
        return not any(self.uncovered.values())


def random_poses(setup: Setup, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, n_joints) degrees, uniform in the joint box."""
    lo = np.array([e[0] for e in setup.edges_deg])
    hi = np.array([e[-1] for e in setup.edges_deg])
    return lo + (hi - lo) * rng.random((n, len(lo)))


def corner_tests(setup: Setup) -> tuple[np.ndarray, np.ndarray]:
    """Every distinct (grid point, field of a cell having that corner):
    poses (k, n_joints) degrees, fields (k,)."""
    point, field = corner_pairs(setup)
    return grid_poses(setup, point), field


def corner_pairs(setup: Setup) -> tuple[np.ndarray, np.ndarray]:
    """corner_tests as (flat grid point index (k,), field (k,)): grid points in C order,
    each one's distinct fields ascending."""
    counts = np.array(setup.build.counts, dtype=np.int64)
    cells = np.ascontiguousarray(setup.build.field_of_cell, dtype=np.int64)
    per_point = _corner_fields(cells, counts, None)
    start = np.zeros(len(per_point) + 1, dtype=np.int64)
    np.cumsum(per_point, out=start[1:])
    out = np.empty(int(start[-1]), dtype=np.int64)
    _corner_fields(cells, counts, (start, out))
    point = np.repeat(np.arange(len(per_point), dtype=np.int64), per_point)
    return point, out


def grid_poses(setup: Setup, point: np.ndarray) -> np.ndarray:
    """Flat grid point indices (k,) -> their poses (k, n_joints) degrees."""
    grid_shape = tuple(c + 1 for c in setup.build.counts)
    gidx = np.unravel_index(point, grid_shape)
    return np.stack([e[g] for e, g in zip(setup.edges_deg, gidx, strict=True)], axis=1)


@nb.njit(cache=True, parallel=True)
def _corner_fields(cells, counts, fill):
    """Per grid point (C order over counts + 1 points per joint) the distinct fields of
    the cells (C order, field_of_cell) having it as a corner: their number (fill None),
    or written ascending into fill[1][fill[0][p]:] (fill: (start, out))."""
    n_joints = counts.shape[0]
    shape = counts + 1
    n_points = 1
    for j in range(n_joints):
        n_points *= shape[j]
    n_around = 1 << n_joints
    # cell flat index strides, and what each corner offset o subtracts: bit
    # n_joints - 1 - j of o set means the cell below the point on joint j
    stride = np.ones(n_joints, dtype=np.int64)
    for j in range(n_joints - 2, -1, -1):
        stride[j] = stride[j + 1] * counts[j + 1]
    below = np.zeros(n_around, dtype=np.int64)
    for o in range(n_around):
        for j in range(n_joints):
            below[o] += ((o >> (n_joints - 1 - j)) & 1) * stride[j]
    per_point = np.zeros(n_points, dtype=np.int64)
    n_chunks = 64
    per = (n_points + n_chunks - 1) // n_chunks
    for chunk in nb.prange(n_chunks):
        found = np.empty(n_around, dtype=np.int64)
        for p in range(chunk * per, min(n_points, (chunk + 1) * per)):
            rest = p
            at = 0  # the point's own cell index (its joints' indices as a cell's)
            first = 0  # offsets that must take the cell below: the point is a last edge
            never = 0  # offsets that must not: the point is a first edge
            for j in range(n_joints - 1, -1, -1):
                g = rest % shape[j]
                rest //= shape[j]
                at += g * stride[j]
                bit = 1 << (n_joints - 1 - j)
                if g == counts[j]:
                    first |= bit
                if g == 0:
                    never |= bit
            k = 0
            for o in range(n_around):
                if (o & first) != first or (o & never) != 0:
                    continue
                flat = at - below[o]
                f = cells[flat]
                i = k  # insert f into found[:k], ascending, once
                while i > 0 and found[i - 1] > f:
                    i -= 1
                if i > 0 and found[i - 1] == f:
                    continue
                for t in range(k, i, -1):
                    found[t] = found[t - 1]
                found[i] = f
                k += 1
            per_point[p] = k
            if fill is not None:
                start, out = fill
                for t in range(k):
                    out[start[p] + t] = found[t]
    return per_point


def falsify(setup: Setup, samples: int, rng: np.random.Generator, advance=None) -> FalsifyResult:
    rand = random_poses(setup, samples, rng)
    point, corner_field = corner_pairs(setup)
    s = setup

    def random_excess(a, b, f):
        return pose_excess_at(s.chain, s.pieces, rand[a:b], s.beams, s.error_m, s.fields_m, f)

    def corner_excess(a, b, f):
        return grid_excess_m(
            s.chain, s.pieces, s.edges_deg, point[a:b], s.beams, s.error_m, s.fields_m, f
        )

    kinds = {
        "random": (lambda a, b: rand[a:b], s.field_of_pose(rand), random_excess),
        "corners": (lambda a, b: grid_poses(s, point[a:b]), corner_field, corner_excess),
    }
    tested, uncovered, worst, closest, cex = {}, {}, {}, {}, []
    fields: set[int] = set()
    for kind, (poses_of, field, excess_of) in kinds.items():
        bad_total, top, near = 0, -np.inf, -np.inf
        found = []
        for a in range(0, len(field), BATCH):
            f = field[a : a + BATCH]
            excess, beam, over = excess_of(a, a + BATCH, f)
            bad = (excess > EXCESS_EPS_M) | (over > 1e-9)
            if np.isfinite(excess).any():
                near = max(near, float(excess[np.isfinite(excess)].max()))
            bad_total += int(bad.sum())
            if bad.any():
                top = max(top, float(excess[bad].max()))
                fields.update(int(x) for x in np.unique(f[bad]))
                order = np.flatnonzero(bad)[np.argsort(-excess[bad])][:MAX_REPORTED]
                p = poses_of(a, a + BATCH)
                found += [
                    (
                        excess[k],
                        _pose_report(setup, kind, p[k], int(f[k]), excess[k], beam[k], over[k]),
                    )
                    for k in order
                ]
            if advance:
                advance(len(f))
        tested[kind] = len(field)
        uncovered[kind] = bad_total
        worst[kind] = round(1000.0 * top, 3) if bad_total and np.isfinite(top) else None
        closest[kind] = round(1000.0 * near, 3) if np.isfinite(near) else None
        found.sort(key=lambda t: -t[0] if np.isfinite(t[0]) else np.inf)
        cex += [r for _, r in found[:MAX_REPORTED]]
    return FalsifyResult(
        tested=tested,
        uncovered=uncovered,
        worst_excess_mm=worst,
        max_excess_mm=closest,
        uncovered_fields=tuple(sorted(fields)),
        counterexamples=tuple(cex),
    )
