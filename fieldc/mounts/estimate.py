"""The quality of a feasible candidate, estimated on a coarsened grid.

The machine's lookup grid with every joint's step multiplied by `coarsen` (at most the
joint's range) is grouped by the machine's own clustering (the build's cluster stage), at
the machine's field count. Each group's field is the exact requirement of its cells'
centres and corners (no bound), measurement error added, whole millimetres rounded up:
what the build's fields would be with a refinement that reached a zero tolerance on the
coarse cells' sampled poses. Its error against full builds is measured
(tests/bench/test_mounts.py) and stated in ranking.json.

mean_area_m2 is the mean field area (docs/proof.md, measures): the mean over the joint box
(cells weighted by their volume) of the selected field's area, sum over beams of
resolution/2 * F[i]^2.

With slew (docs/slewing.md) the machine is the searched scanner's view of it, the build's
geometry stage gives the slewing kernel, so the requirements are those of the crossing
points; and slowest_speed_dps is the slowest permitted slew speed over the coarse cells:
the build's speed table (fieldc.build.slewing.speed_table: the certified permitted speed,
at most slew.max_speed, rounded down to 0.01 deg/s) on the coarse grid, its minimum.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from fieldc.build import pipeline as build
from fieldc.build.fields import sector_area_m2, to_distances_mm
from fieldc.mounts.feasibility import run_stages, start_state


@dataclass(frozen=True)
class Quality:
    """mean_area_m2: mean field area over poses; largest_mm: the largest distance of any
    field; beams_in_use: beams with a field in some field; fields: groups used;
    slowest_speed_dps: with slew, the slowest permitted slew speed over the cells (deg/s),
    None without."""

    mean_area_m2: float
    largest_mm: int
    beams_in_use: int
    fields: int
    slowest_speed_dps: float | None = None


def mean_area_m2(
    distances_mm: np.ndarray, group: np.ndarray, halves_deg: np.ndarray, resolution_deg: float
) -> float:
    """distances_mm: (n_fields, n_beams); group: (n_cells,) the field of each cell;
    halves_deg: (n_cells, n_joints) half-widths (a cell's weight is its volume)."""
    area = sector_area_m2(distances_mm, resolution_deg)
    volume = np.prod(2.0 * halves_deg, axis=1)
    return float(np.sum(volume * area[group]) / np.sum(volume))


def quality_of(
    distances_mm: np.ndarray, group: np.ndarray, halves_deg, resolution_deg, speeds_dps=None
) -> Quality:
    """speeds_dps: (n_cells,) the permitted slew speeds (slew only), else None."""
    return Quality(
        mean_area_m2=mean_area_m2(distances_mm, group, halves_deg, resolution_deg),
        largest_mm=int(distances_mm.max()),
        beams_in_use=int((distances_mm > 0).any(axis=0).sum()),
        fields=int(distances_mm.shape[0]),
        slowest_speed_dps=None if speeds_dps is None else float(np.min(speeds_dps)),
    )


def coarse_speeds(machine, state: build.State) -> np.ndarray:
    """The permitted slew speed of every cell of state's grid (after its geometry stage):
    the build's speed table (fieldc.build.slewing.speed_table) for these cells."""
    from fieldc.build.slewing import speed_table

    grid = state.grid
    return speed_table(machine, state.slew_geometry, grid.centres_deg, grid.halves_deg, grid.counts)


def coarsened(machine, factor: float):
    """The machine with every joint's step times factor (at most its range's width)."""
    joints = tuple(
        dataclasses.replace(
            j, step_deg=min(j.step_deg * factor, max(j.max_deg - j.min_deg, j.step_deg))
        )
        for j in machine.arm.joints
    )
    return dataclasses.replace(machine, arm=dataclasses.replace(machine.arm, joints=joints))


def estimate(machine, text: str, factor: float) -> Quality:
    """The estimated quality of a (feasible) machine (with slew: the searched scanner's
    view of it, one scanner): see the module docstring."""
    coarse = coarsened(machine, factor)
    state = run_stages(start_state(coarse, text), (build.grid, build.geometry, build.cluster))
    grid = state.grid
    n = grid.n_cells
    n_joints = grid.centres_deg.shape[1]
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * n_joints, indexing="ij")).reshape(n_joints, -1).T
    corners = (grid.centres_deg[:, None, :] + signs[None] * grid.halves_deg[:, None, :]).reshape(
        -1, n_joints
    )
    poses = np.concatenate([grid.centres_deg, corners])
    groups = np.concatenate([state.group, np.repeat(state.group, len(signs))])
    lower, _, _, _ = state.kernel.exact(poses, groups, state.n_groups)
    mm = to_distances_mm(lower, coarse.fields.measurement_error_m)
    group = state.group
    if coarse.outside == "fallback":
        mm = np.vstack([mm, mm.max(axis=0, keepdims=True)])
    assert len(group) == n
    speeds = None if coarse.slew is None else coarse_speeds(coarse, state)
    return quality_of(mm, group, grid.halves_deg, float(coarse.scanner.resolution_deg), speeds)


def build_quality(state: build.State, scanner: int = 0) -> Quality:
    """The quality of a finished build (after the fields stage; with a `scanners:` list or
    slew, after the scanners stage: of scanners[scanner]'s part), the same measure."""
    if state.scanners:
        state = state.scanners[scanner]
    return quality_of(
        state.distances_mm,
        state.group,
        state.grid.halves_deg,
        float(state.machine.scanner.resolution_deg),
        state.speeds_dps,
    )
