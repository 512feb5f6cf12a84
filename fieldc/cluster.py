"""Stage 5: group the lookup cells into at most `count` fields.

`kmeans`: the paper's reference, k-means on each cell centre's centre of mass (eq. 2).

`refine`: minimises the measure of DESIGN section 8 directly. A group's field is the
per-beam maximum of its cells' requirements, so the objective is

    J = sum over cells c of w(c) * area(field of group(c)),
    area(F) = sum over beams of resolution/2 * F[i]^2,

with w = 1 (uniform over the joint box) or the workload histogram (fieldc.workload). A
cell's requirement is taken at its box's corners (exact, measurement error added, whole
mm rounded up, uint16): that predicts the proved field of the build within its
tolerance, where the centre alone under-estimates it.

The search starts from k-means on blocks of neighbouring cells (at most COARSE_BLOCKS)
and alternates two moves, first on the blocks, then on every cell:
- single moves: an item goes to the group where J shrinks most; per group and beam the
  maximum, its multiplicity and the next value below it make a removal's effect exact
  and cheap. Moves are proposed in parallel and applied one by one in item order.
- shaves: a field often rests on a few items on one beam, and moving any one of them
  alone gains nothing; a shave moves a group's s largest items on a beam out together
  (each to the group where it costs least), s chosen from SHAVE_DEPTH by the predicted
  gain, and is kept only when J, recomputed exactly, went down.
J never increases; the result depends on the seed only, not on the thread count.

The per-cell profiles take n_cells x n_beams x 2 bytes (thor: 0.8 GB before the unused
beams are dropped). Where that exceeds PROFILE_BUDGET_BYTES, the search ends at the
finest level of blocks whose profiles fit: they are reduced from the corner planes as
they are computed, and every block's cells share a group.

Groups are numbered by their centroid of centres of mass (x, then y) so that field
numbers are stable.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from sklearn.cluster import KMeans

from fieldc.cells import cells_per_joint, joint_edges_deg
from fieldc.kinematics import centre_of_mass_m
from fieldc.machine import Arm

METHODS = ("kmeans", "refine")

COARSE_BLOCKS = 65536  # the local search starts on at most about this many blocks of cells
MAX_SWEEPS = 60  # sweeps over all cells per level
STOP_GAIN = 1e-5  # a level ends when a sweep gains less than this fraction of J
MM_LIMIT = 65535  # profiles are uint16 millimetres
SHAVE_DEPTH = 128  # items per group and beam a shave may move
SHAVE_ROUNDS = 40  # shave rounds per level at most
SHAVE_MAX_ITEMS = 65536  # levels with more items get FINE_SWEEPS and FINE_SHAVE_ROUNDS
FINE_SHAVE_ROUNDS = 3
FINE_SWEEPS = 2  # sweeps at most over levels with more items (each costs n * beams)
SHAVE_STOP_GAIN = 5e-4  # shaving ends when a round gains less than this fraction of J
PROFILE_BUDGET_BYTES = 2 << 30  # the search works on blocks whose profiles fit in this


def group_cells(
    machine, centres_deg: np.ndarray, count: int, kernel, advance=None, method: str | None = None
) -> np.ndarray:
    """The group (field) of every lookup cell by `method` (default: the machine's
    clustering method): (n_cells,) int64, groups 0..k-1 all non-empty, k <= count. kernel
    (fieldc.envelope.Kernel) gives exact per-pose requirements to methods that need them."""
    step = advance if advance is not None else (lambda n=1, note="": None)
    c = machine.clustering
    method = c.method if method is None else method
    if method == "kmeans":
        group = kmeans_groups(machine.arm, centres_deg, count, c.seed)
    elif method == "refine":
        weights = None
        if c.workload is not None:
            from fieldc.workload import load_weights

            weights = load_weights(c.workload, machine.arm, centres_deg)
        group = refine_groups(machine, centres_deg, count, kernel, weights, step)
    else:  # check.py accepts only METHODS
        raise ValueError(f"unknown clustering method {method!r}")
    step(1)
    return group


def kmeans_groups(arm: Arm, centres_deg: np.ndarray, count: int, seed: int) -> np.ndarray:
    """centres_deg: (n_cells, n_joints) degrees -> group of each cell: (n_cells,) int64,
    every group in [0, k) non-empty, k = min(count, distinct centres of mass)."""
    com = centre_of_mass_m(arm, centres_deg)
    distinct = len(np.unique(np.round(com, 9), axis=0))
    k = max(1, min(count, distinct))
    if k == 1:
        return np.zeros(len(com), dtype=np.int64)
    km = KMeans(n_clusters=k, n_init=4, random_state=seed, max_iter=300, tol=1e-6)
    labels = km.fit_predict(com)
    return renumber(labels, com)


def renumber(labels: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Relabel groups 0..k-1 by their mean point (x, then y); drop empty labels."""
    used = np.unique(labels)
    means = np.array([points[labels == u].mean(axis=0) for u in used])
    order = np.lexsort((means[:, 1], means[:, 0]))
    new = np.empty(labels.max() + 1, dtype=np.int64)
    new[used[order]] = np.arange(len(used))
    return new[labels]


# ---- refine: the local search on the field-area objective ---------------------------


def refine_groups(
    machine,
    centres_deg: np.ndarray,
    count: int,
    kernel,
    weights: np.ndarray | None = None,
    advance=lambda n=1, note="": None,
) -> np.ndarray:
    """Groups minimising the weighted mean field area (module docstring).

    centres_deg: (n_cells, n_joints) degrees, the lookup grid's centres in C order (other
    poses are clustered on their centre requirements alone, without blocks); weights:
    (n_cells,) > 0 or None for uniform. Returns (n_cells,) int64, groups 0..k-1 all
    non-empty, k = min(count, n_cells)."""
    n = len(centres_deg)
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    counts = grid_counts(machine.arm, centres_deg)
    levels = block_levels(counts) if counts is not None else [np.arange(n)]
    # the finest level whose profiles fit the budget is computed; coarser ones from it
    row_bytes = 2 * kernel.beams.n
    while len(levels) > 1 and (int(levels[-1].max()) + 1) * row_bytes > PROFILE_BUDGET_BYTES:
        levels.pop()
    finest = levels[-1]
    n_finest = int(finest.max()) + 1
    profiles_mm = _beams_in_use(
        cell_profiles_mm(machine, kernel, centres_deg, counts, finest, n_finest)
    )
    advance(0, "requirements")
    k = max(1, min(count, n))
    com = centre_of_mass_m(machine.arm, centres_deg)
    group = None
    for depth, block in enumerate(levels):
        n_blocks = int(block.max()) + 1
        bw = np.bincount(block, weights=w, minlength=n_blocks)
        prof = _block_max(profiles_mm, _coarser(finest, n_finest, block), n_blocks)
        if group is None:
            start = _start_groups(com, w, block, n_blocks, k, machine.clustering.seed)
        else:
            start = _majority(group, block, n_blocks, k)
        bg, _ = local_search(prof, bw, start, k)
        group = bg[block]
        advance(0, f"level {depth + 1}/{len(levels)}: {n_blocks} blocks")
    assert group is not None
    return renumber(group, com)


def grid_counts(arm: Arm, centres_deg: np.ndarray) -> tuple[int, ...] | None:
    """Cells per joint when centres_deg is the arm's lookup grid in C order, else None."""
    counts = tuple(cells_per_joint(j.min_deg, j.max_deg, j.step_deg) for j in arm.joints)
    if centres_deg.shape != (math.prod(counts), len(counts)):
        return None
    mids = [0.5 * (e[:-1] + e[1:]) for e in _edges(arm)]
    mesh = np.meshgrid(*mids, indexing="ij")
    grid = np.stack([m.ravel() for m in mesh], axis=1)
    return counts if np.allclose(grid, centres_deg, rtol=0, atol=1e-9) else None


def _edges(arm: Arm) -> list[np.ndarray]:
    return [joint_edges_deg(j.min_deg, j.max_deg, j.step_deg) for j in arm.joints]


def _to_mm(requirements_m: np.ndarray, error_m: float) -> np.ndarray:
    """(n, n_beams) metres, NONE = -1 -> uint16 mm of requirement + error rounded up,
    0 = nothing."""
    return _to_mm_nb(requirements_m, float(error_m), MM_LIMIT)


@nb.njit(cache=True, parallel=True)
def _to_mm_nb(req, error_m, limit):
    out = np.zeros(req.shape, dtype=np.uint16)
    for c in nb.prange(req.shape[0]):
        for i in range(req.shape[1]):
            r = np.float64(req[c, i])
            if r > -1.0:
                out[c, i] = min(math.ceil((r + error_m) * 1000.0), limit)
    return out


def cell_profiles_mm(
    machine,
    kernel,
    centres_deg: np.ndarray,
    counts,
    block: np.ndarray | None = None,
    n_blocks: int = 0,
) -> np.ndarray:
    """Per-cell per-beam requirement: (n_cells, n_beams) uint16 mm, 0 = nothing; the
    maximum over the cell box's corners when counts (cells per joint) is given, else the
    exact requirement at the centre. Measurement error added, rounded up.

    With block ((n_cells,) int64 in [0, n_blocks), counts given): the maximum over each
    block's cells instead, (n_blocks, n_beams), without the per-cell array."""
    error_m = machine.fields.measurement_error_m
    n_beams = kernel.beams.n
    if block is not None and n_blocks == len(centres_deg):
        if (block == np.arange(n_blocks)).all():
            block = None
    if counts is None:
        out = np.empty((len(centres_deg), n_beams), dtype=np.uint16)
        chunk = 16384
        for s in range(0, len(centres_deg), chunk):
            out[s : s + chunk] = _to_mm(kernel.exact_cells(centres_deg[s : s + chunk]), error_m)
        return out
    # vertex planes of the first joint, two at a time; then the other joints' corners,
    # one joint at a time (the maximum over a box's corners is separable)
    edges = _edges(machine.arm)
    rest = np.meshgrid(*edges[1:], indexing="ij") if len(edges) > 1 else []
    rest_v = np.stack([m.ravel() for m in rest], axis=1) if rest else np.zeros((1, 0))
    vshape = tuple(len(e) for e in edges[1:])
    n_rest = math.prod(counts[1:])

    def plane(a0: float) -> np.ndarray:
        poses = np.hstack([np.full((len(rest_v), 1), a0), rest_v])
        return _to_mm(kernel.exact_cells(poses), error_m).reshape(*vshape, n_beams)

    if block is None:
        out = np.empty((len(centres_deg), n_beams), dtype=np.uint16)
    else:
        out = np.zeros((n_blocks, n_beams), dtype=np.uint16)
    prev = plane(edges[0][0])
    for i in range(counts[0]):
        nxt = plane(edges[0][i + 1])
        slab = np.maximum(prev, nxt)
        for axis in range(len(vshape)):
            lo = [slice(None)] * slab.ndim
            hi = [slice(None)] * slab.ndim
            lo[axis] = slice(0, -1)
            hi[axis] = slice(1, None)
            slab = np.maximum(slab[tuple(lo)], slab[tuple(hi)])
        rows = slice(i * n_rest, (i + 1) * n_rest)
        if block is None:
            out[rows] = slab.reshape(n_rest, n_beams)
        else:
            _max_into(out, block[rows], slab.reshape(n_rest, n_beams))
        prev = nxt
    return out


@nb.njit(cache=True)
def _max_into(out, block, rows):
    for c in range(rows.shape[0]):
        b = block[c]
        for i in range(rows.shape[1]):
            if rows[c, i] > out[b, i]:
                out[b, i] = rows[c, i]


def _beams_in_use(profiles: np.ndarray) -> np.ndarray:
    """The columns of profiles (n, n_beams) that are not 0 for every cell: (n, n_used),
    compacted in place in profiles' own buffer, which is then shrunk (no second copy of
    the largest array of the build)."""
    used = np.flatnonzero(_any_column(profiles))
    if len(used) == profiles.shape[1]:
        return profiles
    n, k = profiles.shape[0], len(used)
    if profiles.base is not None or not profiles.flags.c_contiguous:
        return np.ascontiguousarray(profiles[:, used])
    _compact_columns(profiles.reshape(-1), profiles.shape[1], used)
    profiles.resize(n * k, refcheck=False)  # realloc: the tail goes back to the system
    return profiles.reshape(n, k)


@nb.njit(cache=True)
def _any_column(profiles):
    out = np.zeros(profiles.shape[1], dtype=np.bool_)
    for c in range(profiles.shape[0]):
        row = profiles[c]
        for i in range(row.shape[0]):
            if row[i] > 0:
                out[i] = True
    return out


@nb.njit(cache=True)
def _compact_columns(flat, width, used):
    """Row c's used columns to flat[c * len(used):]: every write lands at or before what
    is still to be read (rows in order, columns ascending), so in place is safe."""
    k = len(used)
    for c in range(flat.shape[0] // width):
        src = c * width
        dst = c * k
        for r in range(k):
            flat[dst + r] = flat[src + used[r]]


def block_levels(counts: tuple[int, ...]) -> list[np.ndarray]:
    """Block of every cell per level, coarsest first: [(n_cells,) int64 block ids, ...],
    the last level every cell alone. Each coarser level doubles the block width of every
    joint that still has at least 4 blocks, until at most COARSE_BLOCKS blocks remain."""
    idx = np.indices(counts).reshape(len(counts), -1).T
    factors = [np.ones(len(counts), dtype=np.int64)]
    while True:
        f = factors[-1]
        nblk = -(-np.asarray(counts) // f)
        if np.prod(nblk) <= COARSE_BLOCKS or not (nblk >= 4).any():
            break
        factors.append(np.where(nblk >= 4, 2 * f, f))
    levels = []
    for f in reversed(factors):
        shape = tuple(int(x) for x in -(-np.asarray(counts) // f))
        levels.append(np.ravel_multi_index(tuple((idx // f).T), shape).astype(np.int64))
    return [_compact(b) for b in levels]


def _compact(block: np.ndarray) -> np.ndarray:
    _, inv = np.unique(block, return_inverse=True)
    return inv.astype(np.int64).ravel()


def _coarser(finest: np.ndarray, n_finest: int, block: np.ndarray) -> np.ndarray:
    """The block (of a coarser or the same nested level) of every finest-level block:
    (n_finest,) int64, given both levels' block of every cell."""
    out = np.empty(n_finest, dtype=np.int64)
    out[finest] = block
    return out


def _block_max(profiles: np.ndarray, block: np.ndarray, n_blocks: int) -> np.ndarray:
    if n_blocks == len(block) and (block == np.arange(len(block))).all():
        return profiles
    return _block_max_nb(profiles, block, n_blocks)


@nb.njit(cache=True)
def _block_max_nb(profiles, block, n_blocks):
    out = np.zeros((n_blocks, profiles.shape[1]), dtype=profiles.dtype)
    for c in range(profiles.shape[0]):
        b = block[c]
        for i in range(profiles.shape[1]):
            if profiles[c, i] > out[b, i]:
                out[b, i] = profiles[c, i]
    return out


def _start_groups(com, w, block, n_blocks, k, seed) -> np.ndarray:
    """k-means on the blocks' (weighted) mean centres of mass: (n_blocks,) int64."""
    bw = np.bincount(block, weights=w, minlength=n_blocks)
    pts = np.stack(
        [np.bincount(block, weights=w * com[:, d], minlength=n_blocks) / bw for d in (0, 1)],
        axis=1,
    )
    k = min(k, n_blocks)
    if k == 1:
        return np.zeros(n_blocks, dtype=np.int64)
    km = KMeans(n_clusters=k, n_init=1, random_state=seed, max_iter=300, tol=1e-6)
    labels = km.fit_predict(pts, sample_weight=bw).astype(np.int64)
    return _fill_empty(labels, k)


def _majority(group: np.ndarray, block: np.ndarray, n_blocks: int, k: int) -> np.ndarray:
    """Each block's most common group among its cells: (n_blocks,) int64."""
    votes = np.bincount(block * k + group, minlength=n_blocks * k).reshape(n_blocks, k)
    return _fill_empty(votes.argmax(axis=1).astype(np.int64), k)


def _fill_empty(labels: np.ndarray, k: int) -> np.ndarray:
    """Give every empty label in [0, k) one item from the largest group (deterministic)."""
    labels = labels.copy()
    for g in range(k):
        if not (labels == g).any():
            big = int(np.bincount(labels, minlength=k).argmax())
            labels[np.flatnonzero(labels == big)[-1]] = g
    return labels


def objective(profiles_mm: np.ndarray, weights: np.ndarray, group: np.ndarray, k: int) -> float:
    """J = sum_c w(c) * sum_i F[group(c), i]^2 in mm^2 (times resolution/2 it is the
    weighted total field area): profiles_mm (n, n_beams), weights (n,), group (n,)."""
    fields = np.zeros((k, profiles_mm.shape[1]))
    np.maximum.at(fields, group, profiles_mm.astype(np.float64))
    areas = (fields**2).sum(axis=1)
    return float(np.bincount(group, weights=weights, minlength=k) @ areas)


def local_search(
    profiles_mm: np.ndarray,
    weights: np.ndarray,
    group: np.ndarray,
    k: int,
    shave_rounds: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Move items between groups while J (see `objective`) shrinks: single items to the
    group where J shrinks most, and shaves (a group's SHAVE_DEPTH largest items on one
    beam, as many as pay, moved out together), each shave checked exactly.

    profiles_mm: (n, n_beams) uint16 (beams that are 0 for every item change nothing but
    cost time: drop them); weights: (n,) float64 > 0; group: (n,) int64 in
    [0, k), every group non-empty; shave_rounds: None = SHAVE_ROUNDS when n <=
    SHAVE_MAX_ITEMS, else FINE_SHAVE_ROUNDS. Returns the new groups (n,) int64 (every group still
    non-empty) and J after each step (sweep or shave), starting with J of `group`."""
    prof = np.ascontiguousarray(profiles_mm)
    g = np.ascontiguousarray(group, dtype=np.int64).copy()
    w = np.ascontiguousarray(weights, dtype=np.float64)
    threads = nb.get_num_threads()
    big = len(g) > SHAVE_MAX_ITEMS
    if shave_rounds is None:
        shave_rounds = FINE_SHAVE_ROUNDS if big else SHAVE_ROUNDS
    sweeps = FINE_SWEEPS if big else MAX_SWEEPS
    hist = list(_search(prof, w, g, k, sweeps, STOP_GAIN, threads))
    for _ in range(shave_rounds):
        before = hist[-1]
        total = _shave_round(prof, w, g, k, threads, before)
        if total >= before:
            break
        hist.append(total)
        hist.extend(_search(prof, w, g, k, 1 if big else MAX_SWEEPS, STOP_GAIN, threads)[1:])
        if before - hist[-1] < SHAVE_STOP_GAIN * before:
            break
    return g, np.array(hist)


def _shave_round(prof, w, g, k, threads, total: float) -> float:
    """Try the best shave of every group (most promising first), keeping each that lowers
    J exactly; g is updated in place. Returns J afterwards."""
    if len(g) < 2 or prof.shape[1] == 0:
        return total
    vals, items, lens = _top_lists(prof, g, k, SHAVE_DEPTH, threads)
    m1 = np.ascontiguousarray(np.maximum(vals[:, :, 0], 0))
    wsum = np.bincount(g, weights=w, minlength=k)
    area = (m1.astype(np.float64) ** 2).sum(axis=1)
    count = np.bincount(g, minlength=k).astype(np.int64)
    gain, size = _shave_candidates(prof, w, k, count, vals, items, lens, m1, area, wsum)
    bar = 1e-12 * total
    for a in np.argsort(gain.min(axis=1), kind="stable"):
        i = int(np.argmin(gain[a]))
        if gain[a, i] >= -bar:
            break
        movers = np.ascontiguousarray(items[a, i, : size[a, i]])
        backup = g[movers].copy(), m1.copy(), wsum.copy()
        new_total = _force_moves(prof, w, g, k, movers, m1, wsum)
        if new_total < total - bar:
            total = new_total
        else:
            g[movers], m1[:], wsum[:] = backup
    return total


@nb.njit(cache=True, parallel=True)
def _stats(prof, g, k, m1, n1, m2, chunks):
    """Exact per-group per-beam maximum m1, its multiplicity n1 and the largest value
    below it m2 (0 if none), from scratch; beams in parallel chunks (no shared writes)."""
    n, nb_ = prof.shape
    m1[:] = 0
    n1[:] = 0
    m2[:] = 0
    chunks = max(1, min(nb_, chunks))
    for t in nb.prange(chunks):
        lo = t * nb_ // chunks
        hi = (t + 1) * nb_ // chunks
        for c in range(n):
            a = g[c]
            _insert_row(prof[c], lo, hi, m1[a], n1[a], m2[a])


@nb.njit(cache=True, inline="always")
def _insert_row(p, lo, hi, r1, rn, r2):
    """Insert an item's values p[lo:hi] into a group's rows of m1, n1, m2."""
    for i in range(lo, hi):
        v = np.int64(p[i])
        if v > r1[i]:
            r2[i] = r1[i]
            r1[i] = v
            rn[i] = 1
        elif v == r1[i]:
            rn[i] += 1
        elif v > r2[i]:
            r2[i] = v


@nb.njit(cache=True)
def _rescan(prof, g, a, i, m1, n1, m2):
    """Exact m1, n1, m2 of group a on beam i."""
    m1[a, i] = 0
    n1[a, i] = 0
    m2[a, i] = 0
    r1, rn, r2 = m1[a], n1[a], m2[a]
    for c in range(prof.shape[0]):
        if g[c] == a:
            _insert_row(prof[c], i, i + 1, r1, rn, r2)


@nb.njit(cache=True, inline="always")
def _removal_area(p, r1, rn, r2, area_a):
    """Area (sum of squares) of a group's field (rows r1, rn, r2) without the item of
    values p; r2 may be stale high within a sweep, which only over-estimates it."""
    s = area_a
    for i in range(p.shape[0]):
        if rn[i] == 1 and np.int64(p[i]) == r1[i]:
            s += float(r2[i]) ** 2 - float(r1[i]) ** 2
    return s


@nb.njit(cache=True, inline="always")
def _best_target(prof, w, c, a, k, m1, n1, m2, area, wsum, bar):
    """The group b != a whose move of item c changes J most below -bar: (b, delta), b = -1
    when no move gains more than bar. delta over-estimates the true change, if at all."""
    wc = w[c]
    p = prof[c]
    removed = _removal_area(p, m1[a], n1[a], m2[a], area[a])
    base = (wsum[a] - wc) * removed - wsum[a] * area[a]
    best = -bar
    best_b = -1
    for b in range(k):
        if b == a:
            continue
        # delta = base + wc * area[b] + (wsum[b] + wc) * inc; need delta < best
        limit = (best - base - wc * area[b]) / (wsum[b] + wc)
        if limit <= 0.0:
            continue
        inc = 0.0
        r1 = m1[b]
        for i in range(p.shape[0]):
            v = float(p[i])
            f = float(r1[i])
            if v > f:
                inc += v * v - f * f
                if inc >= limit:
                    break
        if inc < limit:
            best = base + wc * area[b] + (wsum[b] + wc) * inc
            best_b = b
    return best_b, best


@nb.njit(cache=True, parallel=True)
def _propose(prof, w, g, k, m1, n1, m2, area, wsum, count, bar, target):
    for c in nb.prange(prof.shape[0]):
        a = g[c]
        target[c] = -1
        if count[a] > 1:
            b, _ = _best_target(prof, w, c, a, k, m1, n1, m2, area, wsum, bar)
            target[c] = b


@nb.njit(cache=True)
def _areas(m1, wsum, area):
    total = 0.0
    for a in range(m1.shape[0]):
        s = 0.0
        for i in range(m1.shape[1]):
            s += float(m1[a, i]) ** 2
        area[a] = s
        total += wsum[a] * s
    return total


@nb.njit(cache=True)
def _search(prof, w, g, k, max_sweeps, stop_gain, chunks):
    """The local search (see local_search); g is updated in place. Returns J per sweep."""
    n, nb_ = prof.shape
    m1 = np.zeros((k, nb_), dtype=np.int64)
    n1 = np.zeros((k, nb_), dtype=np.int64)
    m2 = np.zeros((k, nb_), dtype=np.int64)
    wsum = np.zeros(k)
    count = np.zeros(k, dtype=np.int64)
    for c in range(n):
        wsum[g[c]] += w[c]
        count[g[c]] += 1
    area = np.zeros(k)
    _stats(prof, g, k, m1, n1, m2, chunks)
    total = _areas(m1, wsum, area)
    hist = [total]
    target = np.empty(n, dtype=np.int64)
    for _ in range(max_sweeps):
        bar = 1e-12 * total
        _propose(prof, w, g, k, m1, n1, m2, area, wsum, count, bar, target)
        moved = 0
        for c in range(n):
            if target[c] < 0:
                continue
            a = g[c]
            if count[a] <= 1:
                continue
            b, _ = _best_target(prof, w, c, a, k, m1, n1, m2, area, wsum, bar)
            if b < 0:
                continue
            g[c] = b
            p = prof[c]
            ra1, ran = m1[a], n1[a]
            for i in range(nb_):
                # out of a: the maximum is exact (rescanned when c held it alone); the
                # second maximum may stay too high until the next sweep's recount
                if np.int64(p[i]) == ra1[i]:
                    if ran[i] > 1:
                        ran[i] -= 1
                    else:
                        _rescan(prof, g, a, i, m1, n1, m2)
            _insert_row(p, 0, nb_, m1[b], n1[b], m2[b])
            wsum[a] -= w[c]
            wsum[b] += w[c]
            count[a] -= 1
            count[b] += 1
            _areas(m1, wsum, area)
            moved += 1
        _stats(prof, g, k, m1, n1, m2, chunks)
        new_total = _areas(m1, wsum, area)
        gain = total - new_total
        total = new_total
        hist.append(total)
        if moved == 0 or gain < stop_gain * total:
            break
    return np.array(hist)


# ---- shave moves: a group's field shrinks on one beam when its top cells all leave ----


@nb.njit(cache=True, parallel=True)
def _top_lists(prof, g, k, depth, chunks):
    """Per group and beam the `depth` largest values and their items, largest first (ties:
    lower item first): vals, items (k, n_beams, depth) int64; lens (k, n_beams)."""
    n, nb_ = prof.shape
    vals = np.full((k, nb_, depth), -1, dtype=np.int64)
    items = np.full((k, nb_, depth), -1, dtype=np.int64)
    lens = np.zeros((k, nb_), dtype=np.int64)
    chunks = max(1, min(nb_, chunks))
    for t in nb.prange(chunks):
        for c in range(n):
            a = g[c]
            for i in range(t * nb_ // chunks, (t + 1) * nb_ // chunks):
                v = np.int64(prof[c, i])
                ln = lens[a, i]
                if ln == depth and v <= vals[a, i, depth - 1]:
                    continue
                r = min(ln, depth - 1)
                while r > 0 and vals[a, i, r - 1] < v:
                    vals[a, i, r] = vals[a, i, r - 1]
                    items[a, i, r] = items[a, i, r - 1]
                    r -= 1
                vals[a, i, r] = v
                items[a, i, r] = c
                if ln < depth:
                    lens[a, i] = ln + 1
    return vals, items, lens


@nb.njit(cache=True, parallel=True)
def _shave_candidates(prof, w, k, count, vals, items, lens, m1, area, wsum):
    """For every group a and beam i: the best number s of a's top items on beam i to move
    out (each to the group where it costs least, fields growing as they arrive) and the
    predicted change of J: gain (k, n_beams) float64 (0 = no gain), size (k, n_beams)."""
    nb_ = prof.shape[1]
    depth = vals.shape[2]
    gain = np.zeros((k, nb_))
    size = np.zeros((k, nb_), dtype=np.int64)
    for t in nb.prange(k * nb_):
        a = t // nb_
        i = t % nb_
        if lens[a, i] < 2 or vals[a, i, 0] <= 0:
            continue
        if i > 0 and lens[a, i - 1] >= 3:
            # neighbouring beams often share their top items: try each start once
            if (
                items[a, i, 0] == items[a, i - 1, 0]
                and items[a, i, 1] == items[a, i - 1, 1]
                and items[a, i, 2] == items[a, i - 1, 2]
            ):
                continue
        grow = m1.copy()
        ab = area.copy()
        wb = wsum.copy()
        ptr = np.zeros(nb_, dtype=np.int64)
        moved = np.empty(depth, dtype=np.int64)
        cur = np.empty(nb_, dtype=np.int64)  # a's field without the moved items
        for j in range(nb_):
            cur[j] = m1[a, j]
        area_a = area[a]
        inserted = 0.0
        w_out = 0.0
        best = 0.0
        best_s = 0
        top = min(lens[a, i] - 1, count[a] - 1)
        for s in range(1, top + 1):
            c = items[a, i, s - 1]
            moved[s - 1] = c
            w_out += w[c]
            p = prof[c]
            # the cheapest other group for c, as fields stand now
            bb = -1
            cost_b = np.inf
            for b in range(k):
                if b == a:
                    continue
                # cost = w[c] * ab[b] + (wb[b] + w[c]) * inc; stop once it cannot win
                limit = (cost_b - w[c] * ab[b]) / (wb[b] + w[c])
                if limit <= 0.0:
                    continue
                inc = 0.0
                rb = grow[b]
                for j in range(nb_):
                    v = float(p[j])
                    f = float(rb[j])
                    if v > f:
                        inc += v * v - f * f
                        if inc >= limit:
                            break
                if inc < limit:
                    cost_b = w[c] * ab[b] + (wb[b] + w[c]) * inc
                    bb = b
            rb = grow[bb]
            for j in range(nb_):
                v = np.int64(p[j])
                if v > rb[j]:
                    ab[bb] += float(v) ** 2 - float(rb[j]) ** 2
                    rb[j] = v
            wb[bb] += w[c]
            inserted += cost_b
            # a's field without the moved items, from its top lists
            for j in range(nb_):
                q = ptr[j]
                if q >= lens[a, j] or items[a, j, q] != c:
                    continue  # the first item not moved before is still there
                q += 1
                while q < lens[a, j] and _contains(moved, s, items[a, j, q]):
                    q += 1
                ptr[j] = q
                # past the list's end the depth-th value bounds the rest from above
                nv = vals[a, j, q] if q < lens[a, j] else vals[a, j, depth - 1]
                nv = max(nv, np.int64(0))
                area_a += float(nv) ** 2 - float(cur[j]) ** 2
                cur[j] = nv
            d = inserted + (wsum[a] - w_out) * area_a - wsum[a] * area[a]
            if d < best:
                best = d
                best_s = s
        gain[a, i] = best
        size[a, i] = best_s
    return gain, size


@nb.njit(cache=True, inline="always")
def _contains(arr, n, x):
    for r in range(n):
        if arr[r] == x:
            return True
    return False


@nb.njit(cache=True)
def _force_moves(prof, w, g, k, movers, m1, wsum):
    """Move the listed items (all of one group a) each to the other group where it costs
    least, fields growing as they arrive. m1 (k, n_beams): the exact fields, wsum (k,):
    group weights, both updated (a's field rescanned). Returns the exact J afterwards."""
    n, nb_ = prof.shape
    area = np.zeros(k)
    _areas(m1, wsum, area)
    a = g[movers[0]]
    for c in movers:
        p = prof[c]
        bb = -1
        cost_b = np.inf
        for b in range(k):
            if b == a:
                continue
            inc = 0.0
            rb = m1[b]
            for j in range(nb_):
                v = float(p[j])
                f = float(rb[j])
                if v > f:
                    inc += v * v - f * f
            cost = (wsum[b] + w[c]) * (area[b] + inc) - wsum[b] * area[b]
            if cost < cost_b:
                cost_b = cost
                bb = b
        g[c] = bb
        rb = m1[bb]
        for j in range(nb_):
            if np.int64(p[j]) > rb[j]:
                area[bb] += float(p[j]) ** 2 - float(rb[j]) ** 2
                rb[j] = np.int64(p[j])
        wsum[a] -= w[c]
        wsum[bb] += w[c]
    ra = m1[a]
    ra[:] = 0
    for c in range(n):
        if g[c] == a:
            p = prof[c]
            for j in range(nb_):
                if np.int64(p[j]) > ra[j]:
                    ra[j] = np.int64(p[j])
    return _areas(m1, wsum, area)
