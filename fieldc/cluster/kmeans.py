"""The paper's grouping (eq. 2): k-means on each cell centre's centre of mass; and the
numbering of groups by their centroid (x, then y), so that field numbers are stable.

Up to EXACT_MAX_POINTS points, scikit-learn's k-means on every point. Above it (grids of
millions of cells) the same objective is minimised in two steps: scikit-learn's k-means
(the same settings) on the points binned into at most COARSE_BINS^2 squares (each bin its
points' mean, weighted by their number), then Lloyd's iterations on every point from
those centres until no point changes group: a local minimum of the same sum of squared
distances. On the paper-3link grid with every step / 4 (1.1 M cells) it ends within
0.01 % of scikit-learn's sum on every point (tests/test_cluster.py checks 0.1 % on a
smaller grid).
"""

from __future__ import annotations

import numba as nb
import numpy as np
from sklearn.cluster import KMeans
from threadpoolctl import threadpool_limits

from fieldc.kinematics import centre_of_mass_m
from fieldc.machine import Arm


def kmeans_groups(arm: Arm, centres_deg: np.ndarray, count: int, seed: int) -> np.ndarray:
    """centres_deg: (n_cells, n_joints) degrees -> group of each cell: (n_cells,) int64,
    every group in [0, k) non-empty, k = min(count, distinct centres of mass)."""
    com = centre_of_mass_m(arm, centres_deg)
    k = max(1, min(count, _distinct_up_to(np.round(com, 9), count)))
    if k == 1:
        return np.zeros(len(com), dtype=np.int64)
    if len(com) <= EXACT_MAX_POINTS:
        km = KMeans(n_clusters=k, n_init=4, random_state=seed, max_iter=300, tol=1e-6)
        labels = km.fit_predict(com)
    else:
        labels = binned_kmeans(com, k, seed)
    return renumber(labels, com)


EXACT_MAX_POINTS = 1_000_000  # above: k-means on binned points, then Lloyd on all
COARSE_BINS = 256  # bins per axis of the binned start
LLOYD_MAX_ITER = 300


def _distinct_up_to(points: np.ndarray, count: int) -> int:
    """min(count, number of distinct rows of points (n, d)), without sorting all rows
    when the first few thousand already hold count distinct ones."""
    head = len(np.unique(points[: 4096 * count], axis=0))
    if head >= count or 4096 * count >= len(points):
        return min(count, head)
    return min(count, len(np.unique(points, axis=0)))


def binned_kmeans(points: np.ndarray, k: int, seed: int) -> np.ndarray:
    """k-means on points (n, 2) metres by the binned start and Lloyd's iterations on all
    points (module docstring): labels (n,) int64 in [0, k)."""
    lo = points.min(axis=0)
    span = float(np.ptp(points, axis=0).max()) or 1.0
    q = np.clip(((points - lo) / span * COARSE_BINS).astype(np.int64), 0, COARSE_BINS - 1)
    _, inv = np.unique(q[:, 0] * COARSE_BINS + q[:, 1], return_inverse=True)
    inv = inv.ravel()
    w = np.bincount(inv).astype(np.float64)
    means = np.stack([np.bincount(inv, weights=points[:, d]) / w for d in (0, 1)], axis=1)
    km = KMeans(n_clusters=min(k, len(means)), n_init=4, random_state=seed, max_iter=300,
                tol=1e-6)  # fmt: skip
    with threadpool_limits(1):  # a few thousand points: threads only add overhead
        km.fit(means, sample_weight=w)
    centres = np.ascontiguousarray(km.cluster_centers_, dtype=np.float64)
    labels = np.full(len(points), -1, dtype=np.int64)
    pts = np.ascontiguousarray(points, dtype=np.float64)
    # scikit-learn's stopping rule: the centres' total squared shift below tol times the
    # mean variance of the coordinates; then the labels of the final centres
    tol = 1e-6 * float(np.mean(np.var(pts, axis=0)))
    for _ in range(LLOYD_MAX_ITER):
        changed, shift = _lloyd_step(pts, centres, labels, N_CHUNKS)
        if not changed or shift <= tol:
            break
    final = centres.copy()
    _lloyd_step(pts, final, labels, N_CHUNKS)
    return labels


N_CHUNKS = 16  # fixed: the sums, and so the result, do not depend on the thread count


@nb.njit(cache=True, parallel=True)
def _lloyd_step(points, centres, labels, n_chunks):
    """Each point to its nearest centre (ties: the lower index), then every non-empty
    group's centre to its mean; labels and centres updated in place. Returns (whether a
    label changed, the sum of the centres' squared shifts)."""
    n = points.shape[0]
    k = centres.shape[0]
    sums = np.zeros((n_chunks, k, 3))
    changed = np.zeros(n_chunks, dtype=np.bool_)
    for t in nb.prange(n_chunks):
        for p in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            x, y = points[p, 0], points[p, 1]
            best = np.inf
            b = 0
            for a in range(k):
                d = (x - centres[a, 0]) ** 2 + (y - centres[a, 1]) ** 2
                if d < best:
                    best = d
                    b = a
            if labels[p] != b:
                labels[p] = b
                changed[t] = True
            sums[t, b, 0] += x
            sums[t, b, 1] += y
            sums[t, b, 2] += 1.0
    shift = 0.0
    for a in range(k):
        sx, sy, c = 0.0, 0.0, 0.0
        for t in range(n_chunks):  # a fixed order: the same sums for any thread count
            sx += sums[t, a, 0]
            sy += sums[t, a, 1]
            c += sums[t, a, 2]
        if c > 0:
            nx, ny = sx / c, sy / c
            shift += (nx - centres[a, 0]) ** 2 + (ny - centres[a, 1]) ** 2
            centres[a, 0] = nx
            centres[a, 1] = ny
    return changed.any(), shift


def renumber(labels: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Relabel groups 0..k-1 by their mean point (x, then y); drop empty labels."""
    used = np.unique(labels)
    means = np.array([points[labels == u].mean(axis=0) for u in used])
    order = np.lexsort((means[:, 1], means[:, 0]))
    new = np.empty(labels.max() + 1, dtype=np.int64)
    new[used[order]] = np.arange(len(used))
    return new[labels]
