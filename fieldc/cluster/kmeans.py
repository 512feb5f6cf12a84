"""The paper's grouping (eq. 2): k-means on each cell centre's centre of mass; and the
numbering of groups by their centroid (x, then y), so that field numbers are stable.
"""

from __future__ import annotations

import numpy as np
from sklearn.cluster import KMeans

from fieldc.kinematics import centre_of_mass_m
from fieldc.machine import Arm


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
