"""Slewing builds (docs/slewing.md): the slewing kernel, each cell's permitted slew speed,
the blind zone, and their summary.

The kernel and its companions are imported here and nowhere else in the pipeline:
fieldc.build.pipeline's geometry and speeds stages take them from this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fieldc.kernel.slew import SlewKernel, slew_geometry
from fieldc.kernel.slewspeed import blind_links, permitted_speeds

__all__ = [
    "NOT_SEEN",
    "SlewKernel",
    "SpeedSummary",
    "blind_links",
    "blind_zone",
    "permitted_speeds",
    "slew_geometry",
    "speed_summary",
    "speed_table",
]

# What no side scanner can see; the certificate, the report and the docs say it so.
NOT_SEEN = (
    "An obstacle already between the scan plane and the arm when the slew begins never "
    "crosses the plane; the space must be clear before the slew starts."
)


@dataclass(frozen=True)
class SpeedSummary:
    """Per scanner: the slowest and the median permitted speed over the cells (deg/s),
    the share of cells where slew.max_speed is permitted, the protected radius (m)."""

    slowest_dps: float
    median_dps: float
    share_at_max: float
    protected_radius_m: float

    def as_dict(self) -> dict:
        return {
            "slowest_dps": self.slowest_dps,
            "median_dps": self.median_dps,
            "share_at_max": self.share_at_max,
            "protected_radius_m": self.protected_radius_m,
        }


def speed_table(
    machine, geometry, centres_deg: np.ndarray, halves_deg: np.ndarray, shape=None
) -> np.ndarray:
    """The permitted slew speed of every cell: (n_cells,) float64 deg/s, the kernel's
    certified lower bound, at most slew.max_speed and at least 0, rounded down to 0.01.

    centres_deg, halves_deg: (n_cells, n_joints) the lookup cells (the kernel widens them
    for the time the joints move on until the superstructure stands); shape: cells per
    joint when they are the whole grid (the kernel then takes them in blocks)."""
    raw = permitted_speeds(machine, geometry, centres_deg, halves_deg, shape)
    raw = np.asarray(raw, dtype=np.float64)
    if raw.shape != (len(centres_deg),) or np.isnan(raw).any():
        raise AssertionError("the slewing kernel's speed table has the wrong shape or NaN")
    capped = np.clip(raw, 0.0, float(machine.slew.max_speed_deg_s))
    return np.floor(capped * 100.0) / 100.0


def speed_summary(speeds_dps: np.ndarray, max_speed_dps: float, radius_m: float) -> SpeedSummary:
    """speeds_dps: (n_cells,) the table as stored."""
    s = np.asarray(speeds_dps, dtype=np.float64)
    return SpeedSummary(
        slowest_dps=float(s.min()),
        median_dps=float(np.floor(float(np.median(s)) * 100.0) / 100.0),
        share_at_max=round(float(np.mean(s >= max_speed_dps)), 6),
        protected_radius_m=round(float(radius_m), 6),
    )


def blind_zone(
    machine, blind: np.ndarray, centres_deg: np.ndarray, radius_m: float, describe_pose
) -> tuple[tuple[str, ...], str | None]:
    """(the links that enter the blind zone, in arm order; the warning naming them with
    the first cell centre where each does, None when none does).

    blind: (n_cells, n_links) bool, the kernel's blind_links over the cells."""
    hit = np.asarray(blind, dtype=bool)
    names = tuple(j.name for m, j in enumerate(machine.arm.joints) if hit[:, m].any())
    if not names:
        return (), None
    where = []
    for m, joint in enumerate(machine.arm.joints):
        cells = np.flatnonzero(hit[:, m])
        if len(cells):
            share = len(cells) / len(hit)
            where.append(
                f"{joint.name} in {_percent(share)} of the cells, e.g. at "
                f"{describe_pose(centres_deg[cells[0]])}"
            )
    return names, (
        f"the {', '.join(names)} enter{'s' if len(names) == 1 else ''} the blind zone "
        f"(behind the slew axis or within the protected radius {radius_m:.3f} m of it), "
        f"where no obstacle crosses the scan plane before it reaches them: {'; '.join(where)}"
    )


def _percent(share: float) -> str:
    pct = 100.0 * share
    return f"{pct:.1f} %" if pct >= 0.1 or pct == 0 else f"{math.ceil(pct * 1000) / 1000:g} %"
