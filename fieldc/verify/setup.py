"""Everything the geometric checks share, built once from a Build: verify's own model of
the arm and beams, the fields in metres, their shapely regions, and the lookup grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fieldc.verify.arm import (
    Beams,
    Chain,
    Outline,
    Pieces,
    beams_of,
    chain_of,
    pieces_of,
    segments_m,
)
from fieldc.verify.integrity import Build
from fieldc.verify.region import Regions, make_regions


@dataclass(frozen=True)
class Setup:
    """fields_m: (n_fields, n_beams) metres (0 = no field); edges_deg: per joint (cells + 1,)
    cell edges, the last exactly max; widen_deg: (n_joints,)."""

    build: Build
    chain: Chain
    pieces: Pieces
    outlines: tuple[Outline, ...]
    beams: Beams
    error_m: float
    fields_m: np.ndarray
    regions: Regions
    edges_deg: tuple[np.ndarray, ...]
    widen_deg: np.ndarray

    @property
    def fields_margin_m(self) -> float:
        return float(self.build.machine.fields.margin_m)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.build.machine.arm.joints]

    def segments_m(self, angles_deg: np.ndarray) -> np.ndarray:
        """Plane piece ends at poses angles_deg (n, n_joints): (n, S, 4) ax ay bx by."""
        return segments_m(self.chain, self.pieces, angles_deg)

    def cell_boxes(self, cell: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lookup cells (k,) flat C-order indices -> centres_deg, halves_deg (k, n_joints):
        each cell's box widened by widen_deg (what it must cover; proof.grid_cells)."""
        idx = np.unravel_index(np.asarray(cell, dtype=np.int64), self.build.counts)
        lo = np.stack([e[i] for e, i in zip(self.edges_deg, idx, strict=True)], axis=1)
        hi = np.stack([e[i + 1] for e, i in zip(self.edges_deg, idx, strict=True)], axis=1)
        return 0.5 * (lo + hi), 0.5 * (hi - lo) + self.widen_deg

    def field_of_pose(self, angles_deg: np.ndarray) -> np.ndarray:
        """The lookup's field at poses inside the box: cell floor((a - min) / step) per
        joint, the last cell also taking a == max."""
        idx = []
        for j, (joint, e) in enumerate(
            zip(self.build.machine.arm.joints, self.edges_deg, strict=True)
        ):
            k = np.floor((angles_deg[:, j] - joint.min_deg) / joint.step_deg).astype(np.int64)
            idx.append(np.clip(k, 0, len(e) - 2))
        flat = np.ravel_multi_index(tuple(idx), self.build.counts)
        return self.build.field_of_cell[flat]

    def describe(self, angles_deg) -> str:
        return ", ".join(
            f"{n} {float(a):.4f} deg" for n, a in zip(self.joint_names, angles_deg, strict=True)
        )


def joint_edges_deg(min_deg: float, max_deg: float, step_deg: float, cells: int) -> np.ndarray:
    e = min_deg + step_deg * np.arange(cells + 1, dtype=np.float64)
    e[-1] = max_deg
    return e


def make_setup(build: Build) -> Setup:
    m = build.machine
    pieces, outlines = pieces_of(m)
    beams = beams_of(m)
    error = float(m.fields.measurement_error_m)
    edges = tuple(
        joint_edges_deg(j.min_deg, j.max_deg, j.step_deg, n)
        for j, n in zip(m.arm.joints, build.counts, strict=True)
    )
    return Setup(
        build=build,
        chain=chain_of(m),
        pieces=pieces,
        outlines=outlines,
        beams=beams,
        error_m=error,
        fields_m=build.distances_mm.astype(np.float64) / 1000.0,
        regions=make_regions(build.distances_mm, beams, error),
        edges_deg=edges,
        widen_deg=build.widen_deg,
    )
