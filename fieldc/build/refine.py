"""Stage 6: fields sound by construction, tight by refinement (docs/proof.md).

A group's lower bound is the exact requirement of its sampled poses (cell centres, no
bound). A cell is split (halving the joint that contributes most to the bound of the
piece that exceeds) while its bounded requirement exceeds the lower bound by more than
the tolerance on some beam; cells that never reach the field's maximum are never split.
The field is the maximum of the accepted cells' bounded requirements: at least the exact
envelope of every continuous pose (sound), at most `tolerance` above the lower bound
(tight) wherever the depth limit was not reached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from fieldc.errors import CoverageError, InputError
from fieldc.kernel.envelope import FOV_OUT, INSIDE, NONE, Kernel

MAX_DEPTH = 40  # splits below a lookup cell; each halves one joint


@dataclass(frozen=True)
class Refined:
    """fields_m: (n_groups, n_beams) bounded requirement, metres, NONE = no arm
    lower_m: (n_groups, n_beams) exact requirement of the sampled poses, metres
    leaves: (n_groups,) accepted cells per group
    depth_limited: cells accepted at MAX_DEPTH without meeting the tolerance
    rounds: refinement rounds run
    """

    fields_m: np.ndarray
    lower_m: np.ndarray
    leaves: np.ndarray
    depth_limited: int
    rounds: int

    @property
    def tolerance_reached_m(self) -> float:
        """Largest excess of a field over its lower bound, on beams in use."""
        used = self.fields_m > NONE
        if not used.any():
            return 0.0
        low = np.where(self.lower_m > NONE, self.lower_m, 0.0)
        return float(np.max((self.fields_m - low)[used]))


def refine(
    kernel: Kernel,
    centres_deg: np.ndarray,
    halves_deg: np.ndarray,
    group: np.ndarray,
    n_groups: int,
    tolerance_m: float,
    lower_m: np.ndarray,
    describe_pose,
    progress_advance=lambda n=1, note="": None,
) -> Refined:
    """centres_deg, halves_deg: (n_cells, n_joints) degrees (halves already widened for
    switching); group: (n_cells,) int; lower_m: (n_groups, n_beams) the exact pass over
    the same centres. describe_pose(angles_deg) -> str names a pose in messages."""
    fields = np.full_like(lower_m, NONE)
    lower = lower_m.copy()
    leaves = np.zeros(n_groups, dtype=np.int64)
    c, h, g = centres_deg, halves_deg, group
    depth = 0
    depth_limited = 0
    while len(c):
        last = depth >= MAX_DEPTH
        # the leaves cover every pose lower was taken at, so the fields reach it: the
        # pass may leave out what stays below it (the same fields in the end)
        part, reject, split, status = kernel.bounded(c, h, g, lower, tolerance_m, last, lower)
        np.maximum(fields, part, out=fields)
        leaves += np.bincount(g[~reject], minlength=n_groups)
        if last:
            bad = np.flatnonzero(reject)
            if len(bad):
                k = bad[0]
                why = "the scanner" if status[k] & INSIDE else "the field of view"
                raise CoverageError(
                    f"cannot prove that the arm stays clear of {why} near "
                    f"{describe_pose(c[k])} (cell half-widths "
                    f"{', '.join(f'{x:.3g}' for x in h[k])} deg after {depth} splits)"
                )
            depth_limited = int(len(c))
            break
        idx = np.flatnonzero(reject)
        progress_advance(1, f"round {depth + 1}: {len(c)} cells, {len(idx)} split")
        if not len(idx):
            break
        # the corners of a rejected cell are poses of its group too: where a beam is
        # reached only at the edge of the box (a joint limit), no centre ever sees it
        corners = _corners(c[idx], h[idx])
        corner_groups = np.repeat(g[idx], len(corners) // len(idx))
        c, h, g = _split(c[idx], h[idx], g[idx], split[idx])
        # the children in runs that share their group and every joint but the last (the
        # kernel's memo; the order changes no result)
        run = in_runs(g, c[:, :-1], h[:, :-1])
        c, h, g = c[run], h[run], g[run]
        for poses, groups, shared in (
            (corners, corner_groups, True),
            (c, g, False),
        ):
            # neighbouring cells share corners: each (pose, group) once, the same maxima
            # (children's centres are all distinct)
            once = distinct_rows(poses, groups) if shared else np.arange(len(poses))
            if shared:
                once = once[in_runs(groups[once], poses[once, :-1])]
            # lower as floor: pieces that cannot raise it are not computed
            part_low, st, _, _ = kernel.exact(poses[once], groups[once], n_groups, lower)
            if (st & FOV_OUT).any():
                # the message names the poses as the whole array has them
                _, st, _, _ = kernel.exact(poses, groups, n_groups)
                out = np.flatnonzero(st & FOV_OUT)
                raise fov_error(poses[out], st[out], describe_pose)
            np.maximum(lower, part_low, out=lower)
        depth += 1
    return Refined(fields, lower, leaves, depth_limited, depth + 1)


def distinct_rows(poses: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Indices (ascending) of the first of every distinct (pose, group) row: poses (n,
    n_joints) float64, groups (n,) int64. Rows are equal when their bits are: the kept
    rows' per-group maxima are exactly those of all rows."""
    if len(poses) < 2:
        return np.arange(len(poses))
    bits, g = _key_bits(poses, groups)
    return _key_ids(bits, g)[1]


def in_runs(groups: np.ndarray, *columns: np.ndarray) -> np.ndarray:
    """An order of the rows (a permutation of range(n)) in which the rows whose group and
    columns ((n, k) float64 each) agree bit for bit come one after another: the keys in
    the order they first appear, the rows of a key in their own order. The kernel's
    passes take the pieces of every link but the last from the row before when the
    joints before the last agree (fieldc.kernel.envelope._requirements), and every pass's
    result is the same in any order."""
    if len(groups) < 2:
        return np.arange(len(groups))
    key = np.hstack([np.ascontiguousarray(c, dtype=np.float64) for c in columns])
    bits, g = _key_bits(key, groups)
    ids, first = _key_ids(bits, g)
    return _by_id(ids, len(first))


def _key_bits(rows: np.ndarray, groups: np.ndarray):
    bits = np.ascontiguousarray(rows, dtype=np.float64).view(np.uint64)
    return bits, np.ascontiguousarray(groups, dtype=np.int64).view(np.uint64)


@nb.njit(cache=True)
def _key_ids(bits, g):
    """The key of every row (its group and its columns' bits), numbered in
    the order the keys first appear: ids (n,) int64, and the row where each key first
    appears (n_keys,) int64, ascending. One pass through an open-addressing table of row
    indices (a hash only picks the slot; rows are compared bit by bit, so a collision
    costs a probe and never merges two keys)."""
    n = bits.shape[0]
    size = 1
    while size < 2 * n:
        size *= 2
    mask = np.uint64(size - 1)
    table = np.full(size, -1, dtype=np.int64)
    ids = np.empty(n, dtype=np.int64)
    first = np.empty(n, dtype=np.int64)
    n_keys = 0
    for r in range(n):
        h = np.uint64(0x9E3779B97F4A7C15) ^ g[r]
        for j in range(bits.shape[1]):
            h ^= bits[r, j]
            h *= np.uint64(0xBF58476D1CE4E5B9)
            h ^= h >> np.uint64(31)
        slot = h & mask
        while True:
            q = table[slot]
            if q < 0:
                table[slot] = r
                ids[r] = n_keys
                first[n_keys] = r
                n_keys += 1
                break
            same = g[q] == g[r]
            if same:
                for j in range(bits.shape[1]):
                    if bits[q, j] != bits[r, j]:
                        same = False
                        break
            if same:
                ids[r] = ids[q]
                break
            slot = (slot + np.uint64(1)) & mask
    return ids, first[:n_keys].copy()


@nb.njit(cache=True)
def _by_id(ids, n_ids):
    """The rows ordered by id, each id's rows in their order (a counting sort)."""
    start = np.zeros(n_ids + 1, dtype=np.int64)
    for r in range(ids.shape[0]):
        start[ids[r] + 1] += 1
    for i in range(n_ids):
        start[i + 1] += start[i]
    order = np.empty(ids.shape[0], dtype=np.int64)
    for r in range(ids.shape[0]):
        order[start[ids[r]]] = r
        start[ids[r]] += 1
    return order


def _corners(c: np.ndarray, h: np.ndarray) -> np.ndarray:
    """All 2^n_joints corners of each cell, cell-major: (n * 2^n_joints, n_joints)."""
    n_joints = c.shape[1]
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * n_joints, indexing="ij")).reshape(n_joints, -1).T
    return (c[:, None, :] + signs[None, :, :] * h[:, None, :]).reshape(-1, n_joints)


def _split(c: np.ndarray, h: np.ndarray, g: np.ndarray, joint: np.ndarray):
    """Halve each cell along its joint: 2n children (centres, halves, groups)."""
    n = len(c)
    rows = np.arange(n)
    h2 = h.copy()
    h2[rows, joint] *= 0.5
    lo = c.copy()
    hi = c.copy()
    lo[rows, joint] -= h2[rows, joint]
    hi[rows, joint] += h2[rows, joint]
    return np.concatenate([lo, hi]), np.concatenate([h2, h2]), np.concatenate([g, g])


def fov_error(poses: np.ndarray, status: np.ndarray, describe_pose, where: str = "") -> InputError:
    """The physical impossibility of exact poses that leave the field of view."""
    shown = "; ".join(describe_pose(p) for p in poses[:3])
    more = f" (and {len(poses) - 3} more poses)" if len(poses) > 3 else ""
    if (status & INSIDE).any():
        return InputError(
            f"{where}scanner.position: the dilated arm reaches the scanner itself at "
            f"{shown}{more}: no field can protect that pose; move the scanner or reduce "
            "the margin"
        )
    return InputError(
        f"{where}scanner.fov: the arm leaves the scanner's field of view at {shown}{more}: "
        "widen fov or move the scanner"
    )
