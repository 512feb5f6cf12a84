"""Check 3, falsification: random continuous poses and the cells' corners, exact geometry.

Random poses are uniform in the joint box and take the field the lookup gives them.
Cells are closed boxes, so a corner must be covered by the field of every cell it
belongs to: each distinct (grid point, field) pair is one test. A pose is a
counterexample when the dilated arm reaches beyond its field on some beam (by more than
a nanometre) or leaves the field of view.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from fieldc.verify.exact import pose_excess_m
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
    counts = setup.build.counts
    n_joints = len(counts)
    grid_shape = tuple(c + 1 for c in counts)
    padded = np.pad(
        setup.build.field_of_cell.reshape(counts).astype(np.int16), 1, constant_values=-1
    )
    # for grid point g and corner offset o, the cell g - o (or -1 outside the grid)
    around = np.stack(
        [
            padded[
                tuple(slice(1 - o, 1 - o + n) for o, n in zip(offset, grid_shape, strict=True))
            ].ravel()
            for offset in itertools.product((0, 1), repeat=n_joints)
        ],
        axis=1,
    )
    around.sort(axis=1)
    fresh = np.ones(around.shape, dtype=bool)
    fresh[:, 1:] = around[:, 1:] != around[:, :-1]
    point, slot = np.nonzero(fresh & (around >= 0))
    gidx = np.unravel_index(point, grid_shape)
    poses = np.stack([e[g] for e, g in zip(setup.edges_deg, gidx, strict=True)], axis=1)
    return poses, around[point, slot].astype(np.int64)


def falsify(setup: Setup, samples: int, rng: np.random.Generator, advance=None) -> FalsifyResult:
    rand = random_poses(setup, samples, rng)
    kinds = {"random": (rand, setup.field_of_pose(rand)), "corners": corner_tests(setup)}
    tested, uncovered, worst, closest, cex = {}, {}, {}, {}, []
    fields: set[int] = set()
    for kind, (poses, field) in kinds.items():
        bad_total, top, near = 0, -np.inf, -np.inf
        found = []
        for a in range(0, len(poses), BATCH):
            p, f = poses[a : a + BATCH], field[a : a + BATCH]
            excess, beam, over = pose_excess_m(
                setup.segments_m(p),
                setup.pieces.radius_m,
                setup.beams,
                setup.error_m,
                setup.fields_m,
                f,
            )
            bad = (excess > EXCESS_EPS_M) | (over > 1e-9)
            if np.isfinite(excess).any():
                near = max(near, float(excess[np.isfinite(excess)].max()))
            bad_total += int(bad.sum())
            if bad.any():
                top = max(top, float(excess[bad].max()))
                fields.update(int(x) for x in np.unique(f[bad]))
                order = np.flatnonzero(bad)[np.argsort(-excess[bad])][:MAX_REPORTED]
                found += [
                    (
                        excess[k],
                        _pose_report(setup, kind, p[k], int(f[k]), excess[k], beam[k], over[k]),
                    )
                    for k in order
                ]
            if advance:
                advance(len(p))
        tested[kind] = len(poses)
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
