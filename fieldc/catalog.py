"""Built-in scanner catalog (facts from shared/reference/scanners.md).

Resolutions are stored exactly (1/3 deg, not 0.3333) so that beam counts are the model's
real ones: a TiM781 over -45..225 deg at 1/3 deg has 811 beams.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction


@dataclass(frozen=True)
class ScannerModel:
    name: str
    angle_min_deg: float  # device angles the model scans
    angle_max_deg: float
    resolutions_deg: tuple[Fraction, ...]  # exact
    range_min_m: float
    range_max_m: float
    # how many fields can be selected at run time, per selection mode (absent = not offered)
    fields_by_selection: tuple[tuple[str, int], ...]
    field_variables: int  # field variables fieldNNN the device exposes
    distance_scale: float  # raw distance unit in mm (field variable)
    angle_offset_deg: float  # device angle of index 0 in the field variable
    error_m: float  # default measurement error: systematic max + statistical max
    notes: str = ""

    def max_fields(self, selection: str) -> int | None:
        return dict(self.fields_by_selection).get(selection)

    @property
    def selections(self) -> tuple[str, ...]:
        return tuple(s for s, _ in self.fields_by_selection)

    def match_resolution(self, value_deg: float) -> Fraction | None:
        """The model's exact resolution that value_deg names (0.3333 names 1/3), or None."""
        for r in self.resolutions_deg:
            if abs(float(r) - value_deg) <= 1e-3 * float(r):
                return r
        return None


def _res(*values: str) -> tuple[Fraction, ...]:
    return tuple(Fraction(v) for v in values)


MODELS: dict[str, ScannerModel] = {
    m.name: m
    for m in (
        ScannerModel(
            name="LMS111",
            angle_min_deg=-45.0,
            angle_max_deg=225.0,
            resolutions_deg=_res("1/4", "1/2"),
            range_min_m=0.5,
            range_max_m=20.0,
            fields_by_selection=(("host", 10), ("inputs", 4)),
            field_variables=30,
            distance_scale=1.0,
            angle_offset_deg=-45.0,
            error_m=0.060,
        ),
        ScannerModel(
            name="LMS151",
            angle_min_deg=-45.0,
            angle_max_deg=225.0,
            resolutions_deg=_res("1/4", "1/2"),
            range_min_m=0.5,
            range_max_m=50.0,  # 18 m at 10 % remission
            fields_by_selection=(("host", 10), ("inputs", 4)),
            field_variables=30,
            distance_scale=1.0,
            angle_offset_deg=-45.0,
            error_m=0.060,
        ),
        ScannerModel(
            name="LMS511",
            angle_min_deg=-5.0,
            angle_max_deg=185.0,
            resolutions_deg=_res("1/6", "1/4", "1/3", "1/2", "2/3", "1"),
            range_min_m=0.0,  # not stated in the catalog
            range_max_m=80.0,
            # PRO: 10 evaluation cases, 4 inputs (16 combinations, capped by the 10 cases)
            fields_by_selection=(("host", 10), ("inputs", 10)),
            field_variables=30,
            distance_scale=2.0,
            angle_offset_deg=-5.0,
            error_m=0.064,
            notes="Lite variant: 4 evaluation cases",
        ),
        ScannerModel(
            name="TiM781",
            angle_min_deg=-45.0,
            angle_max_deg=225.0,
            resolutions_deg=_res("1/3"),
            range_min_m=0.05,
            range_max_m=25.0,
            # 16 field sets of 3 fields, switched by 4 inputs or by telegram (ActiveFieldSet)
            fields_by_selection=(("inputs", 16), ("telegram", 16)),
            field_variables=48,
            distance_scale=1.0,
            angle_offset_deg=-45.0,
            error_m=0.060,  # (?) unconfirmed figure in the catalog
            notes="measurement error 60 mm is unconfirmed (?)",
        ),
    )
}


def angle_scale(resolution_deg: Fraction) -> int:
    """Field-variable angle scale: the resolution in 1/10000 degree, as devices write it
    (0.5 deg = 5000, 1/6 deg = 1667, 1/3 deg = 3333)."""
    return int(round(float(resolution_deg) * 10000))
