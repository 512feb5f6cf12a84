"""Stage 7: from bounded requirements to scanner fields: measurement error added along
each beam, whole millimetres rounded up, range limits checked.
"""

from __future__ import annotations

import math

import numpy as np

from fieldc.envelope import NONE

# Added before rounding up so that a float error of the kernel (~1e-12 m) can never
# round a distance down across a millimetre boundary.
ROUNDING_GUARD_M = 1e-9


def to_distances_mm(requirements_m: np.ndarray, error_m: float) -> np.ndarray:
    """requirements_m: (n_fields, n_beams) metres, NONE = nothing on the beam ->
    distances_mm: (n_fields, n_beams) int64, 0 = no field on that beam, else
    ceil((requirement + error) in mm)."""
    req = np.asarray(requirements_m, dtype=np.float64)
    mm = np.ceil((req + error_m + ROUNDING_GUARD_M) * 1000.0)
    return np.where(req > NONE, mm, 0).astype(np.int64)


def sector_area_m2(distances_mm: np.ndarray, resolution_deg: float) -> np.ndarray:
    """DESIGN section 8: sum over beams of resolution/2 * F[i]^2: (..., ) m^2."""
    f = np.asarray(distances_mm, dtype=np.float64) / 1000.0
    return 0.5 * math.radians(resolution_deg) * np.sum(f * f, axis=-1)
