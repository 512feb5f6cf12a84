"""The passes' memo of the arm's first links (envelope._requirements; _reached likewise)
changes no bit.

A pass takes the pieces of every link but the last from the cell before when the joints
before the last are the same (and, bounded, the half-widths and the group): in a grid in
C order they repeat along the last joint. Here cells come in runs that share those
joints, and everything is compared with the kernel without the memo: cell by cell
(_cell_requirements on a fresh scratch) and pass by pass (the same cells shuffled, so
that no two neighbours share them; every pass's result is the same in any order).
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest
from test_kernel_recorded import setups

from fieldc.kernel import envelope

RUNS = 40  # runs compared cell by cell
PASS_RUNS = 800  # runs compared pass by pass: enough that a pass's blocks hold whole runs
RUN = 6  # cells per run: the last joint's values


def runs_of_cells(ranges: np.ndarray, seed: int, runs: int = RUNS):
    """Centres, halves (runs * RUN, n_joints) in radians and groups (n,): each run one
    draw of the joints before the last and of their half-widths, the last joint's centre
    and half-width drawn per cell; the group changes inside a few runs."""
    rng = np.random.default_rng(seed)
    lo, hi = np.radians(ranges[:, 0]), np.radians(ranges[:, 1])
    n_j = len(lo)
    first = lo + rng.random((runs, n_j)) * (hi - lo)
    half = np.radians(np.exp(rng.uniform(np.log(0.005), np.log(25.0), (runs, n_j))))
    first[1::4] = first[::4]  # the same centres as the run before, other half-widths
    c = np.repeat(first, RUN, axis=0)
    h = np.repeat(half, RUN, axis=0)
    c[:, -1] = lo[-1] + rng.random(len(c)) * (hi[-1] - lo[-1])
    h[:, -1] = np.radians(np.exp(rng.uniform(np.log(0.005), np.log(25.0), len(c))))
    h[: RUN * 4] *= 0.01  # a few runs of near poses: bounds close to exact
    group = np.repeat(rng.integers(0, 3, runs), RUN)
    for r in range(2, runs, 3):  # the group changes inside every third run
        group[r * RUN + RUN // 2 : (r + 1) * RUN] = (group[r * RUN] + 1) % 3
    return c, h, group.astype(np.int64)


@nb.njit(cache=True)
def _with_and_without(centres, halves, group, bounded, arm, geo, ub, uc, enough):
    """Per cell, in order, (buf, who where buf holds a value, work, lo/hi/status, near)
    through one memo and scratch as a pass keeps them, and on a fresh scratch without
    it: two tuples of (n, ...) arrays."""
    n, n_joints = centres.shape
    n_beams = geo[4]
    n_pieces = arm[0].shape[0]
    scratch = envelope._scratch(n_beams, n_pieces, n_joints)
    memo = envelope._memo(n_beams, n_joints)
    never = np.full(n_beams, -np.inf)  # no floor (tests/core/test_kernel_floor.py has it)
    res = []
    for use in (True, False):
        bufs = np.empty((n, n_beams))
        whos = np.full((n, n_beams), -1, dtype=np.int64)
        works = np.empty((n, n_pieces, n_joints))
        ints = np.empty((n, 3), dtype=np.int64)
        near = np.empty(n)
        for k in range(n):
            if use:
                sc = scratch
                lo, hi, st, nr = envelope._requirements(centres[k], halves[k], bounded, arm,
                                                        geo, ub, uc, sc, enough[group[k]],
                                                        never, True, memo, group[k])  # fmt: skip
            else:
                sc = envelope._scratch(n_beams, n_pieces, n_joints)
                lo, hi, st, nr = envelope._cell_requirements(centres[k], halves[k], bounded,
                                                             arm, geo, ub, uc, sc,
                                                             enough[group[k]], True)  # fmt: skip
            buf, who = sc[0], sc[1]
            bufs[k] = buf
            for i in range(n_beams):
                if buf[i] > envelope.NONE:
                    whos[k, i] = who[i]
            works[k] = sc[2]
            ints[k, 0], ints[k, 1], ints[k, 2] = lo, hi, st
            near[k] = nr
            for i in range(lo, hi + 1):
                buf[i] = envelope.NONE
        res.append((bufs, whos, works, ints, near))
    return res[0], res[1]


@pytest.mark.parametrize("which", range(4))
def test_the_memo_changes_no_cell_and_no_pass(which):
    name, kernel, ranges = setups()[which]
    c, h, group = runs_of_cells(ranges, 100 + which)
    arm, geo, ub, uc = kernel.arm, kernel.geo, kernel.ub, kernel.uc
    n_beams = kernel.beams.n
    zero = np.zeros_like(h)
    lower, _, _, _ = kernel.exact(np.degrees(c), group, 3)
    never = np.full((3, n_beams), -np.inf)
    # enough per group: never the capsule alone, always, and where it passes lower + tol
    mixed = np.ascontiguousarray(np.stack([never[0], np.full(n_beams, np.inf), lower[2] + 0.02]))
    for cc, hh, bounded, enough in ((c, zero, False, never), (c, h, True, never),
                                    (c, h, True, np.ascontiguousarray(lower + 0.02)),
                                    (c, h, True, mixed)):  # fmt: skip
        with_memo, without = _with_and_without(cc, hh, group, bounded, arm, geo, ub, uc, enough)
        for a, b in zip(with_memo, without, strict=True):
            np.testing.assert_array_equal(a, b, err_msg=name)
    # the passes: in runs (the memo taken) and shuffled (no two neighbours alike)
    c, h, group = runs_of_cells(ranges, 200 + which, PASS_RUNS)
    lower, _, _, _ = kernel.exact(np.degrees(c), group, 3)
    perm = np.random.default_rng(which).permutation(len(c))
    cd, hd = np.degrees(c), np.degrees(h)
    first = kernel.exact(cd, group, 3)
    again = kernel.exact(cd[perm], group[perm], 3)
    np.testing.assert_array_equal(first[0], again[0])
    for a, b in zip(first[1:], again[1:], strict=True):
        np.testing.assert_array_equal(a[perm], b)
    np.testing.assert_array_equal(kernel.reached_beams(cd), kernel.reached_beams(cd[perm]))
    for r in range(0, PASS_RUNS, 97):  # a run in one chunk: the union of its poses' own
        run = np.ascontiguousarray(c[r * RUN : (r + 1) * RUN])
        alone = np.zeros(n_beams, dtype=bool)
        for p in run:
            alone |= envelope._reached(p[None], arm, geo, 1)
        np.testing.assert_array_equal(envelope._reached(run, arm, geo, 1), alone)
    cells, st = kernel.exact_cells_status(cd)
    cells2, st2 = kernel.exact_cells_status(cd[perm])
    np.testing.assert_array_equal(cells[perm], cells2)
    np.testing.assert_array_equal(st[perm], st2)
    col_of = np.arange(n_beams)
    mm, mm2 = (np.empty((len(c), n_beams), dtype=np.uint16) for _ in range(2))
    assert kernel.exact_mm_into(c, col_of, 0.03, 60000, mm) == kernel.exact_mm_into(
        np.ascontiguousarray(c[perm]), col_of, 0.03, 60000, mm2
    )
    np.testing.assert_array_equal(mm[perm], mm2)
    for tol, accept in ((0.02, False), (0.0, False), (0.02, True)):
        one = kernel.bounded(cd, hd, group, lower, tol, accept)
        two = kernel.bounded(cd[perm], hd[perm], group[perm], lower, tol, accept)
        np.testing.assert_array_equal(one[0], two[0])
        for a, b in zip(one[1:], two[1:], strict=True):
            np.testing.assert_array_equal(a[perm], b)
    # the runs exercise what the memo treats apart: rejected and accepted cells (the
    # other two scanners see most cells leave their view or hold them)
    if name in ("thor", "rays"):
        reject = kernel.bounded(cd, hd, group, lower, 0.02, False)[1]
        assert reject.any() and not reject.all()
