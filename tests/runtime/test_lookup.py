"""select(): cells against an exact rational reference, both ends of every range, cell
boundaries, angles just outside, NaN/inf and wrong counts, outside policies."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from runtimehelpers import SMALL_JOINTS, cell_count, write_folder

from fieldc.errors import InputError
from fieldc.runtime import load


def edges(lo: float, hi: float, step: float) -> list[Fraction]:
    """The documented cell edges: min + step*k in doubles, the last exactly max; as exact
    rationals from here on."""
    n = cell_count(lo, hi, step)
    return [Fraction(lo + step * k) for k in range(n)] + [Fraction(hi)]


def exact_cell(a: float, lo: float, hi: float, step: float) -> int | None:
    """The cell of a by exact rational comparison with the edges (no division), the lower
    one on a shared edge."""
    e = edges(lo, hi, step)
    fa = Fraction(a)
    if not e[0] <= fa <= e[-1]:
        return None
    return next(k for k in range(len(e) - 1) if fa <= e[k + 1])


def cell_contains(a: float, k: int, lo: float, hi: float, step: float) -> bool:
    """Closed cell k holds a, exactly."""
    e = edges(lo, hi, step)
    return e[k] <= Fraction(a) <= e[k + 1]


def flat_index(cells: tuple[int, ...], joints=SMALL_JOINTS) -> int:
    flat = 0
    for k, (_, lo, hi, step) in zip(cells, joints, strict=True):
        flat = flat * cell_count(lo, hi, step) + k
    return flat


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = write_folder(tmp_path_factory.mktemp("rt") / "small")
    rt = load(folder)
    return rt, rt.build.field_of_cell.tolist()


pose = st.tuples(
    *(st.floats(lo, hi, allow_nan=False, allow_infinity=False) for _, lo, hi, _ in SMALL_JOINTS)
)


@settings(max_examples=300, deadline=None)
@given(pose)
@example((-10.0, -130.0, -110.0))  # every minimum
@example((80.0, -20.0, 30.0))  # every maximum (max on a boundary / narrow last cell)
@example((79.99999999999999, -20.000000000000004, 29.999999999999996))
def test_random_pose_gets_its_cells_field(small, angles):
    rt, table = small
    got = rt.cell_of(angles)
    sel = rt.select(angles)
    assert not sel.outside and not sel.stop
    assert sel.field == table[flat_index(got)]
    assert sel.activation.field == sel.field
    for a, k, (_, lo, hi, st_) in zip(angles, got, SMALL_JOINTS, strict=True):
        assert cell_contains(a, k, lo, hi, st_)
        # off an edge the cell is unique; on an edge either neighbour holds the angle
        ref = exact_cell(a, lo, hi, st_)
        assert k == ref or (k == ref + 1 and Fraction(a) == edges(lo, hi, st_)[k])


def boundary_angles(lo: float, hi: float, step: float) -> list[float]:
    """Every cell boundary and both ends, each also one ulp and 1e-9 deg to either side."""
    n = cell_count(lo, hi, step)
    points = [lo + k * step for k in range(n)] + [hi]
    out = []
    for p in points:
        out += [p, math.nextafter(p, -math.inf), math.nextafter(p, math.inf), p - 1e-9, p + 1e-9]
    return out


@pytest.mark.parametrize("j", range(len(SMALL_JOINTS)))
def test_cell_boundaries_and_both_ends(small, j):
    rt, table = small
    name, lo, hi, step = SMALL_JOINTS[j]
    mid = [0.5 * (jlo + jhi) for _, jlo, jhi, _ in SMALL_JOINTS]
    for a in boundary_angles(lo, hi, step):
        angles = list(mid)
        angles[j] = a
        sel = rt.select(angles)
        if lo <= a <= hi:
            cells = rt.cell_of(angles)
            assert cells is not None and not sel.outside
            # the selected cell holds the angle (closed cells: a boundary may go either way)
            assert cell_contains(a, cells[j], lo, hi, step), (name, a, cells[j])
            assert sel.field == table[flat_index(cells)]
        else:
            assert sel.outside and sel.stop and sel.field is None and sel.activation is None
            assert rt.cell_of(angles) is None
            assert name in rt.outside_reason(angles)


def test_ends_select_first_and_last_cell(small):
    rt, _ = small
    lows = [lo for _, lo, _, _ in SMALL_JOINTS]
    highs = [hi for _, _, hi, _ in SMALL_JOINTS]
    assert rt.cell_of(lows) == (0, 0, 0)
    assert rt.cell_of(highs) == tuple(cell_count(lo, hi, s) - 1 for _, lo, hi, s in SMALL_JOINTS)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("j", range(len(SMALL_JOINTS)))
def test_nan_and_inf_are_errors_never_a_field(small, bad, j):
    rt, _ = small
    angles = [0.0, -60.0, 0.0]
    angles[j] = bad
    with pytest.raises(InputError, match="finite"):
        rt.select(angles)
    # also when another joint is outside the box: the broken reading wins
    angles[(j + 1) % 3] = 1e6
    with pytest.raises(InputError, match="finite"):
        rt.select(angles)


@pytest.mark.parametrize("count", [0, 2, 4])
def test_wrong_number_of_angles_is_an_error(small, count):
    rt, _ = small
    with pytest.raises(InputError, match=r"expected 3 joint angles \(boom, arm, tool\)"):
        rt.select([0.0] * count)


def test_numpy_and_integer_angles(small):
    rt, table = small
    assert rt.select(np.array([10.0, -60.0, 0.0])) == rt.select([10, -60, 0])
    assert rt.select((10, -60, 0)).field == table[flat_index((10, 17, 11))]


def test_fallback_policy(tmp_path):
    rt = load(write_folder(tmp_path / "fb", outside="fallback", n_fields=6))
    assert rt.build.fallback_field == 5
    for angles in ([-10.5, -60.0, 0.0], [0.0, -19.0, 0.0], [0.0, -60.0, 31.0], [1e9] * 3):
        sel = rt.select(angles)
        assert sel.outside and not sel.stop
        assert sel.field == 5 and sel.activation.value == 6  # LFErec field 6
    inside = rt.select([0.0, -60.0, 0.0])
    assert not inside.outside and inside.field != 5


def test_one_joint_machine_with_inexact_step(tmp_path):
    """step 0.3 is no double: edges 0.3*k round, and 0.9 lies above the edge 0.3*3."""
    rt = load(write_folder(tmp_path / "one", joints=(("slew", 0.0, 1.0, 0.3),), n_fields=2))
    table = rt.build.field_of_cell.tolist()
    assert len(table) == 4 and rt.edges_deg == ((0.0, 0.3, 0.6, 0.8999999999999999, 1.0),)
    for a, k in [(0.0, 0), (0.15, 0), (0.3, 1), (0.6, 2), (0.9, 3), (1.0, 3), (0.2999999999, 0)]:
        assert rt.cell_of([a]) == (k,)
        assert cell_contains(a, k, 0.0, 1.0, 0.3)
        assert rt.select([a]).field == table[k]
