"""verify's fast paths against the plain routes they replace: the same numbers, bit for
bit (the proof's counts and slacks must not move when only the speed changes)."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import shapely

from fieldc.verify.polygons import from_closed_rings, from_flat_rings, polygons
from fieldc.verify.swept import tapered_capsules_m
from fieldc.verify.zonotope import (
    first_order_hulls,
    rounded_polygons,
    rounded_rings,
    rounded_rings_flat,
)


def _hulls(rng, n: int, n_pts: int, ng: int):
    pts = rng.normal(size=(n, n_pts, 2))
    joints = rng.normal(size=(n, ng + 1, 2))
    h = rng.uniform(0.0, 0.05, size=(n, ng))
    h[: n // 4] = 0.0  # every zonotope a point: hulls of coinciding or collinear corners
    pts[: n // 8, 1:] = pts[: n // 8, :1]
    return first_order_hulls(pts, joints, ng, h)


def test_ragged_polygons_are_shapelys_polygons():
    rng = np.random.default_rng(3)
    hull, count = _hulls(rng, 400, 4, 4)
    rho = rng.uniform(1e-6, 0.3, size=len(count))
    corners = rounded_polygons(hull, count, rho, 64)
    want = shapely.to_wkb(shapely.polygons(corners))
    assert (shapely.to_wkb(polygons(corners)) == want).all()
    assert (shapely.to_wkb(from_closed_rings(rounded_rings(hull, count, rho, 64))) == want).all()
    a, b = rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    ra, rb = rng.uniform(0.01, 1.0, 50), rng.uniform(0.01, 1.0, 50)
    caps = tapered_capsules_m(a, ra, b, rb)
    assert (shapely.to_wkb(polygons(caps)) == shapely.to_wkb(shapely.polygons(caps))).all()
    assert len(polygons(np.empty((0, 5, 2)))) == 0


def _ring_by_directions(hull, count, rho, q, segments):
    """The rounded ring of hull q with every corner's direction taken by its own cosine
    and sine (the plain route the rotated directions replace)."""
    k, guard, slots = int(count[q]), 1e-12, segments + hull.shape[1]
    if k == 1:
        r = rho[q] / np.cos(np.pi / slots) * (1.0 + guard) + guard
        a = 2.0 * np.pi * (np.arange(slots) + 0.5) / slots
        return hull[q, 0] + r * np.stack([np.cos(a), np.sin(a)], axis=1)
    out = []
    for v in range(k):
        p, c, n = hull[q, (v - 1) % k], hull[q, v], hull[q, (v + 1) % k]
        a0 = np.arctan2(-(c[0] - p[0]), c[1] - p[1])
        a1 = np.arctan2(-(n[0] - c[0]), n[1] - c[1])
        theta = (a1 - a0) % (2.0 * np.pi)
        m = max(1, int(np.ceil(segments * theta / (2.0 * np.pi))))
        step = theta / m
        r = rho[q] / np.cos(0.5 * step) * (1.0 + guard) + guard
        a = a0 + (np.arange(m) + 0.5) * step
        out.append(c + r * np.stack([np.cos(a), np.sin(a)], axis=1))
    return np.concatenate(out)


@pytest.mark.parametrize("segments", [8, 64])
def test_rotated_ring_directions_stay_outside_the_rounded_hull(segments):
    """The rings' directions are rotated step by step along each arc: the corners are
    those of the plain route to 1e-13, and every edge of the polygon stays at least rho
    from the hull (the polygon contains the hull dilated by rho)."""
    rng = np.random.default_rng(11)
    hull, count = _hulls(rng, 300, 4, 4)
    rho = rng.uniform(1e-6, 0.3, size=len(count))
    rho[:10] = 1e-6  # MIN_RADIUS_M: the tightest guard
    flat = np.empty((len(count) * (segments + hull.shape[1] + 1), 2))
    offsets = np.empty(len(count) + 1, dtype=np.int64)
    rounded_rings_flat(hull, count, rho, np.arange(len(count)), segments, flat, offsets)
    for q in range(len(count)):
        ring = flat[offsets[q] : offsets[q + 1]]
        want = _ring_by_directions(hull, count, rho, q, segments)
        assert len(ring) == len(want) + 1 and np.array_equal(ring[-1], ring[0])
        assert np.abs(ring[:-1] - want).max() <= 1e-13 * max(1.0, np.abs(want).max())
        body = shapely.convex_hull(shapely.multipoints(hull[q, : count[q]]))
        edges = shapely.linestrings(np.stack([ring[:-1], ring[1:]], axis=1))
        assert (shapely.distance(edges, body) >= rho[q]).all()


def test_flat_rings_are_the_padded_rings_without_their_padding():
    rng = np.random.default_rng(4)
    hull, count = _hulls(rng, 300, 4, 4)
    rho = rng.uniform(1e-6, 0.3, size=len(count))
    padded = rounded_rings(hull, count, rho, 64)
    rows = np.flatnonzero(rng.random(len(count)) < 0.7)
    flat = np.empty((len(rows) * padded.shape[1], 2))
    offsets = np.empty(len(rows) + 1, dtype=np.int64)
    rounded_rings_flat(hull, count, rho, rows, 64, flat, offsets)
    for i, q in enumerate(rows):
        ring = flat[offsets[i] : offsets[i + 1]]
        w = len(ring) - 1
        assert np.array_equal(ring[:w], padded[q, :w]) and np.array_equal(ring[w], padded[q, 0])
        assert (padded[q, w:-1] == padded[q, w - 1]).all()  # what was left out: repeats
    got = from_flat_rings(flat, offsets)
    want = shapely.polygons(np.stack([padded[q] for q in rows]))
    assert shapely.equals(got, want).all()


def _synthetic_setup(name: str, seed: int, **replace):
    """A Setup of a generated machine with random fields: some far too small, some beams
    without a field, so the exact evaluator finds excesses, misses and fov overshoots."""
    from verifyhelpers import GENERATED

    from fieldc.machine import check_machine_text
    from fieldc.outdir.agreement import grid_counts
    from fieldc.verify.integrity import Build
    from fieldc.verify.setup import make_setup

    text = textwrap.dedent(GENERATED[name])
    for a, b in replace.items():
        text = text.replace(a, b)
    m = check_machine_text(text, f"{name}.yaml")
    rng = np.random.default_rng(seed)
    counts = grid_counts(m)
    n_fields = 4
    dist = rng.integers(300, 6000, size=(n_fields, m.scanner.beams))
    dist[rng.random(dist.shape) < 0.05] = 0
    dist[0] = 15000  # one field covers every pose
    build = Build(
        machine=m,
        distances_mm=dist.astype(np.int64),
        counts=tuple(counts),
        field_of_cell=rng.integers(0, n_fields, size=int(np.prod(counts))).astype(np.int64),
        fallback=None,
        widen_deg=np.zeros(len(counts)),
        method="fieldc",
        proved_claim=True,
    )
    return make_setup(build)


def _reference_corner_tests(setup):
    """The plain numpy route: every cell's fields around every grid point, sorted."""
    import itertools

    counts = setup.build.counts
    grid_shape = tuple(c + 1 for c in counts)
    padded = np.pad(setup.build.field_of_cell.reshape(counts), 1, constant_values=-1)
    around = np.stack(
        [
            padded[
                tuple(slice(1 - o, 1 - o + n) for o, n in zip(off, grid_shape, strict=True))
            ].ravel()
            for off in itertools.product((0, 1), repeat=len(counts))
        ],
        axis=1,
    )
    around.sort(axis=1)
    fresh = np.ones(around.shape, dtype=bool)
    fresh[:, 1:] = around[:, 1:] != around[:, :-1]
    point, slot = np.nonzero(fresh & (around >= 0))
    return point, around[point, slot]


# the small arm with its scanner where the boom sweeps: inside the arm, or seeing it leave
# the field of view
SCANNER_IN_THE_WAY = {"position: [-0.6, 0.9]": "position: [0.9, 0.2]"}


@pytest.mark.parametrize(
    ("name", "replace"),
    [
        ("small", {}),
        ("small", SCANNER_IN_THE_WAY),
        ("outline_mirrored", {}),
        ("ray", {}),
        ("ray", SCANNER_IN_THE_WAY),
    ],
)
def test_grid_corners_and_their_excess_match_the_plain_route(name, replace, monkeypatch):
    from fieldc.verify.exact import INSIDE, grid_excess_m, pose_excess_at, pose_excess_m
    from fieldc.verify.falsify import corner_pairs, grid_poses

    s = _synthetic_setup(name, 7, **replace)
    point, field = corner_pairs(s)
    want_point, want_field = _reference_corner_tests(s)
    assert np.array_equal(point, want_point) and np.array_equal(field, want_field)
    poses = grid_poses(s, point)
    want = pose_excess_m(
        s.segments_m(poses), s.pieces.radius_m, s.beams, s.error_m, s.fields_m, field
    )
    assert (want[0] > 1e-9).any() and (want[0] < 0).any()  # the test sees failures too
    if replace:  # the scanner inside the arm at some poses, the arm out of view at others
        assert (want[2] >= INSIDE).any() and ((want[2] > 0) & (want[2] < INSIDE)).any()
    for got in (
        grid_excess_m(s.chain, s.pieces, s.edges_deg, point, s.beams, s.error_m, s.fields_m, field),
        pose_excess_at(s.chain, s.pieces, poses, s.beams, s.error_m, s.fields_m, field),
    ):
        for g, w in zip(got, want, strict=True):
            assert np.array_equal(g, w)
    # on the thread pool too, in stretches (each keeps its own first links)
    from fieldc.verify import exact

    monkeypatch.setattr(exact, "PARALLEL_MIN", 1)
    got = grid_excess_m(
        s.chain, s.pieces, s.edges_deg, point, s.beams, s.error_m, s.fields_m, field
    )
    for g, w in zip(got, want, strict=True):
        assert np.array_equal(g, w)
    # any stretch of grid points (a batch), not only all of them from the first
    a, b = len(point) // 3, len(point) // 3 + 101
    part = grid_excess_m(
        s.chain, s.pieces, s.edges_deg, point[a:b], s.beams, s.error_m, s.fields_m, field[a:b]
    )
    for g, w in zip(part, want, strict=True):
        assert np.array_equal(g, w[a:b])


@pytest.mark.parametrize("value", [True, 1.0, "1", None])
def test_lookup_value_that_is_no_field_index(small, value):
    """The lookup's values are checked by type once per type, not once per value: a
    single odd value among the integers still fails integrity."""
    from verifyhelpers import load, rewrite, run_verify

    lookup = load(small, "lookup.json")
    lookup["field_of_cell"][5] = value
    rewrite(small, "lookup.json", lookup, rehash=True)
    code, _, err = run_verify(small)
    assert code == 3
    assert "integrity: lookup.json: field_of_cell holds values that are not field indices" in err


def test_distinct_is_numpy_unique():
    from fieldc.verify.proof import distinct

    rng = np.random.default_rng(2)
    for key in (
        rng.integers(0, 50, 1000),
        rng.integers(0, 10**9, 1000),  # sparse: numpy's route
        np.sort(rng.integers(0, 5000, 3000)),
        np.array([7]),
    ):
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        got_first, got_inverse = distinct(key)
        assert np.array_equal(got_first, first) and np.array_equal(got_inverse, inverse.ravel())


def test_one_thread_and_many_give_the_same_numbers(monkeypatch):
    """Small batches run on one thread (a parallel launch costs milliseconds): the
    serial and parallel kernels agree bit for bit, whichever side of the limit."""
    from fieldc.verify import arm, exact
    from fieldc.verify.falsify import random_poses

    s = _synthetic_setup("small", 9, **SCANNER_IN_THE_WAY)
    poses = random_poses(s, 3000, np.random.default_rng(1))
    field = s.field_of_pose(poses)
    args = (s.chain, s.pieces, poses, s.beams, s.error_m, s.fields_m, field)
    serial_ex, serial_seg = exact.pose_excess_at(*args), s.segments_m(poses)
    monkeypatch.setattr(exact, "PARALLEL_MIN", 1)
    monkeypatch.setattr(arm, "SERIAL_BELOW", 1)
    for a, b in zip(serial_ex, exact.pose_excess_at(*args), strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(serial_seg, s.segments_m(poses))


@pytest.mark.parametrize(
    ("name", "replace"), [("small", {}), ("ray", {}), ("small", SCANNER_IN_THE_WAY)]
)
def test_bounded_rounded_slack_is_the_plain_slack(name, replace):
    """rounded_slack_bounded_m skips the disks whose bound says they cannot lower the
    slack: the same numbers as rounded_slack_m, bit for bit, with radii down to
    MIN_RADIUS_M, fields with beams that protect nothing, shapes that hold the scanner or
    leave the field of view, and point hulls."""
    from fieldc.verify.arm import beam_geometry
    from fieldc.verify.zonotope import range_min_table, rounded_slack_bounded_m, rounded_slack_m

    s = _synthetic_setup(name, 5, **replace)
    rng = np.random.default_rng(8)
    n = 3000
    p = s.beams.position_m
    pts = p + rng.uniform(-3.0, 3.0, size=(n, 4, 2))
    joints = p + rng.uniform(-4.0, 4.0, size=(n, 5, 2))
    h = rng.uniform(0.0, 0.03, size=(n, 4))
    h[: n // 10] = 0.0
    pts[: n // 20, 1:] = pts[: n // 20, :1]
    hull, count = first_order_hulls(pts, joints, 4, h)
    rho = rng.uniform(1e-6, 0.5, size=n)
    rho[rng.random(n) < 0.1] = 1e-6
    radius = s.regions.radius_m.copy()
    field = rng.integers(0, len(radius), size=n)
    geo = beam_geometry(s.beams)
    args = (field, radius, float(p[0]), float(p[1]), geo, s.beams.wedge)
    want = rounded_slack_m(hull, count, rho, *args)
    got = rounded_slack_bounded_m(
        hull, count, rho, *args, range_min_table(radius), np.empty((hull.shape[1], 5))
    )
    assert np.array_equal(got, want)
    assert (want == -np.inf).any() and (want < 0).any() and (want > 0).any()
    assert (count == 1).any()
    # the table: every run's minimum
    table = range_min_table(radius)
    from fieldc.verify.zonotope import _range_min

    for f, a, b in zip(
        rng.integers(0, len(radius), 200),
        rng.integers(0, radius.shape[1], 200),
        rng.integers(0, radius.shape[1], 200),
        strict=True,
    ):
        a, b = min(a, b), max(a, b)
        assert _range_min(table, f, a, b) == radius[f, a : b + 1].min()
