"""Stage 3: the lookup grid. Each joint range is cut into cells of width `step` (the last
may be narrower); a cell is a box of joint angles with centre c and half-widths h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fieldc.machine import Arm


def cells_per_joint(min_deg: float, max_deg: float, step_deg: float) -> int:
    """ceil((max - min) / step), at least 1; a remainder below 1e-9 step is no cell."""
    if max_deg <= min_deg:
        return 1
    return max(1, math.ceil((max_deg - min_deg) / step_deg - 1e-9))


@dataclass(frozen=True)
class Grid:
    """The lookup cells, C order (first joint slowest).

    counts: (n_joints,) cells per joint
    centres_deg: (n_cells, n_joints) float64, degrees
    halves_deg: (n_cells, n_joints) float64, degrees (half-widths)
    """

    counts: tuple[int, ...]
    centres_deg: np.ndarray
    halves_deg: np.ndarray

    @property
    def n_cells(self) -> int:
        return int(self.centres_deg.shape[0])


def joint_edges_deg(min_deg: float, max_deg: float, step_deg: float) -> np.ndarray:
    """Cell edges of one joint: (cells + 1,) degrees, the last edge exactly max."""
    n = cells_per_joint(min_deg, max_deg, step_deg)
    edges = min_deg + step_deg * np.arange(n + 1, dtype=np.float64)
    edges[-1] = max_deg
    return edges


def make_grid(arm: Arm) -> Grid:
    per_joint_c, per_joint_h = [], []
    for j in arm.joints:
        e = joint_edges_deg(j.min_deg, j.max_deg, j.step_deg)
        per_joint_c.append(0.5 * (e[:-1] + e[1:]))
        per_joint_h.append(0.5 * (e[1:] - e[:-1]))
    mesh_c = np.meshgrid(*per_joint_c, indexing="ij")
    mesh_h = np.meshgrid(*per_joint_h, indexing="ij")
    centres = np.stack([m.ravel() for m in mesh_c], axis=1)
    halves = np.stack([m.ravel() for m in mesh_h], axis=1)
    return Grid(tuple(len(c) for c in per_joint_c), centres, halves)


def proved_halves(machine, halves_deg: np.ndarray) -> np.ndarray:
    """The cells as the fields are proved for them: each joint's half-width widened by its
    max_speed times the switching latency (with slew, latency + slew.window: the
    controller keeps a cell's field and speed that long, the arm may move meanwhile)."""
    during = machine.switching.latency_s + (
        machine.slew.window_s if machine.slew is not None else 0.0
    )
    if during <= 0:
        return halves_deg
    widen = np.array([(j.max_speed_deg_s or 0.0) * during for j in machine.arm.joints])
    return halves_deg + widen[None, :]
