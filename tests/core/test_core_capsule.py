"""The tapered-capsule kernel against an independent brute force (dense outline points
binned by beam; bisection along rays on a convex gap function)."""

from __future__ import annotations

import math

import numpy as np
from corehelpers import (
    binned_max,
    capsule_gap,
    capsule_outline,
    in_view,
    make_beams,
    ray_far_brute,
)
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from fieldc.kernel import capsule

coord = st.floats(-6.0, 6.0, allow_nan=False)
radius = st.floats(0.0, 1.5, allow_nan=False)
MM = 1e-3
SPACING_M = 2e-4  # capsule_outline's sample spacing


def scanner_setups():
    return st.tuples(
        st.tuples(coord, coord),  # position
        st.floats(-180.0, 180.0),  # rotation: fields of view that wrap past +-180
        st.booleans(),  # mirrored
        st.sampled_from(
            [(-45.0, 225.0, 0.5), (-45.0, 225.0, 0.25), (0.0, 90.0, 1.0), (-5.0, 185.0, 1 / 3)]
        ),  # fmt: skip
    )


@settings(max_examples=60, deadline=None)
@given(st.tuples(coord, coord), radius, st.tuples(coord, coord), radius, scanner_setups())
@example((2.0, 0.0), 0.3, (4.0, 1.0), 0.1, ((0.0, 0.0), 170.0, False, (-45.0, 225.0, 0.5)))
@example((1.0, 1.0), 0.5, (3.0, 1.0), 0.5, ((1.5, 1.0), -90.0, True, (-45.0, 225.0, 0.5)))
@example((1.0, 0.0), 0.0, (-1.0, 0.0), 0.0, ((0.0, 1.0), 0.0, False, (-45.0, 225.0, 0.5)))
# a zero-radius capsule pointing at the scanner: a quadrilateral of no area on P's line
@example((0.0, 0.0), 0.0, (0.0, -1.0), 0.0, ((0.0, 1.0), 0.0, False, (-45.0, 225.0, 0.5)))
# a zero-radius capsule 4 mm from the scanner: there a wedge is 0.03 mm wide, finer than
# the samples, so some wedges it crosses hold none (found by an unseeded run)
@example((0.0, 0.00390625), 0.0, (1.0, 0.0), 0.0, ((0.0, 0.0), 0.0, False, (-45.0, 225.0, 0.5)))
def test_wedge_never_below_and_at_most_1mm_above_brute_force(a, ra, b, rb, setup):
    pos, rot, mirrored, (start, end, res) = setup
    beams = make_beams(pos, rot, mirrored, start, end, res, wedge=True)
    got, inside, view = capsule.requirements(a, ra, b, rb, beams)
    gap_p = capsule_gap(np.array([pos]), a, ra, b, rb)[0]
    if inside:
        assert gap_p <= 1e-9
        return
    assert gap_p > -1e-9
    pts = capsule_outline(a, ra, b, rb)  # 0.2 mm apart
    brute = binned_max(pts, beams)
    # the view: every outline point within the first and last wedge iff in view
    assert view == bool(in_view(pts, beams).all()) or abs(gap_p) < 1e-6
    if not view:
        return  # a piece out of view is an error (or a cell to split): no field needed
    seen = brute > -1
    # never lower than any point of the capsule in the beam's wedge
    assert np.all(got[seen] >= brute[seen] - 1e-9)
    # at most 1 mm higher than the densest sample (spacing well under 1 mm)
    assert np.all(got[seen] <= brute[seen] + MM)
    # beams the kernel says are touched but no sample fell in: only slivers at a wedge
    # edge, bounded by the neighbouring wedges' samples
    # (where the samples resolve the wedges: a wedge at distance d is d * resolution wide,
    # the samples SPACING_M apart; nearer the scanner a wedge can hold no sample at all)
    extra = np.flatnonzero((got > -1) & ~seen)
    for i in extra:
        if got[i] * np.radians(res) < 2.0 * SPACING_M:
            continue
        nb = brute[max(0, i - 1) : i + 2]
        assert got[i] <= nb.max() + MM


@settings(max_examples=15, deadline=None)
@given(st.tuples(coord, coord), radius, st.tuples(coord, coord), radius, scanner_setups())
def test_ray_footprint_matches_bisection(a, ra, b, rb, setup):
    pos, rot, mirrored, (start, end, res) = setup
    beams = make_beams(pos, rot, mirrored, start, end, res, wedge=False)
    got, inside, _ = capsule.requirements(a, ra, b, rb, beams)
    assume(not inside)
    brute = ray_far_brute(beams, lambda x: capsule_gap(x, a, ra, b, rb))
    both = (got > -1) & (brute > -1)
    assert np.all(np.abs(got[both] - brute[both]) <= 1e-6)
    # hits only one method sees are grazing rays (tangent within a micrometre)
    for i in np.flatnonzero((got > -1) != (brute > -1))[:3]:
        u = beams.centre_dirs()[i]
        lo, hi = 0.0, 60.0
        for _ in range(90):  # the gap is convex along the ray: golden section
            m1, m2 = hi - 0.618 * (hi - lo), lo + 0.618 * (hi - lo)
            g1, g2 = (capsule_gap(np.asarray(pos)[None] + m * u[None], a, ra, b, rb)[0]
                      for m in (m1, m2))  # fmt: skip
            lo, hi = (lo, m2) if g1 < g2 else (m1, hi)
        t = 0.5 * (lo + hi)
        assert capsule_gap(np.asarray(pos)[None] + t * u[None], a, ra, b, rb)[0] <= 1e-6


def test_scanner_inside_is_reported():
    beams = make_beams((1.0, 0.0))
    _, inside, view = capsule.requirements((0.0, 0.0), 0.2, (3.0, 0.0), 0.2, beams)
    assert inside and not view


def test_far_point_of_disk_inside_a_wedge_counts():
    # a small disk straight ahead: its farthest point lies strictly inside one wedge,
    # beyond both of that wedge's edge rays
    beams = make_beams((0.0, 0.0), rotation_deg=-90.0, resolution_deg=1.0)
    got, _, _ = capsule.requirements((5.0, 0.0), 0.01, (5.0, 0.0), 0.01, beams)
    i = int(np.argmax(got))
    assert math.isclose(got[i], 5.01, abs_tol=1e-12)


def _far_bound(a, ra, b, rb, pos) -> float:
    """capsule.far_bound of the capsule seen from pos, as the envelope kernel takes it."""
    tx = np.zeros(8)
    tang, _, _ = capsule.setup(a[0], a[1], ra, b[0], b[1], rb, pos[0], pos[1], tx)
    fa = math.hypot(a[0] - pos[0], a[1] - pos[1]) + ra
    fb = math.hypot(b[0] - pos[0], b[1] - pos[1]) + rb
    return capsule.far_bound(fa, fb, tang, tx, pos[0], pos[1])


@settings(max_examples=150, deadline=None)
@given(st.tuples(coord, coord), radius, st.tuples(coord, coord), radius, scanner_setups(),
       st.booleans(), st.booleans(), st.floats(1.05, 3.0))  # fmt: skip
# P on the line of a tangent segment, beyond its end (rays along it meet it at noisy t)
@example((1.0, 0.0), 0.0, (3.0, 0.0), 0.0, ((0.0, 0.0), 0.0, False, (-45.0, 225.0, 0.5)),
         True, True, 1.5)  # fmt: skip
@example((1.0, 0.3), 0.3, (4.0, 0.1), 0.1, ((0.0, 0.0), 0.0, False, (-45.0, 225.0, 0.5)),
         True, False, 1.5)  # fmt: skip
def test_far_bound_is_above_every_beam_value(a, ra, b, rb, setup, wedge, on_line, beyond):
    """No beam's value (wedge or ray, as beams_into computes it) exceeds far_bound: the
    kernel skips a beam on that promise. Half the cases put P on the line of a tangent
    segment, beyond its end, where far_bound must give up (inf) or still hold."""
    pos, rot, mirrored, (start, end, res) = setup
    if on_line:
        tx = np.zeros(8)
        tang, _, _ = capsule.setup(a[0], a[1], ra, b[0], b[1], rb, 1e3, 1e3, tx)
        assume(tang)
        pos = (tx[0] + beyond * (tx[2] - tx[0]), tx[1] + beyond * (tx[3] - tx[1]))
    beams = make_beams(pos, rot, mirrored, start, end, res, wedge=wedge)
    got, inside, _ = capsule.requirements(a, ra, b, rb, beams)
    assume(not inside)
    bound = _far_bound(a, ra, b, rb, pos)
    assert np.all(got <= bound)
    exact_far = max(math.dist(a, pos) + ra, math.dist(b, pos) + rb)
    assert bound == math.inf or bound <= exact_far * (1 + 2e-6)
    if on_line:  # exactly on the line: no bound is claimed
        assert bound == math.inf or got.max() <= exact_far
