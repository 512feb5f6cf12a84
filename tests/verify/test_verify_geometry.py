"""verify's geometry against independent references: shapely brute force for the exact
pose evaluator and the slack routines, random poses for the motion bounds and the
enclosures, sampled points for the regions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from verifyhelpers import GENERATED, REPO

from fieldc.machine import check_machine_text, load_machine
from fieldc.verify.arm import beam_geometry, beams_of, chain_of, motion_bound_m, pieces_of, to_plane
from fieldc.verify.exact import pose_requirements_m
from fieldc.verify.region import make_regions
from fieldc.verify.swept import (
    disk_slack_m,
    polygon_slack_m,
    tangent_quads_m,
    tapered_capsules_m,
)
from fieldc.verify.zonotope import (
    first_order_hulls,
    remainder_m,
    rounded_polygons,
    rounded_slack_m,
)

QUAD_SEGS = 128  # shapely buffers are inscribed: at most r (1 - cos(pi / 512)) inside


def machine(name: str, **replace):
    text = GENERATED[name]
    for a, b in replace.items():
        text = text.replace(a, b)
    return check_machine_text(text, f"{name}.yaml")


RAY = "margin: 0.2\n  footprint: ray"  # in place of "margin: 0.2": single-ray footprints


def small_beams(wedge: bool):
    """Beams of the small machine, with wedge footprints or single rays."""
    return beams_of(machine("small", **({} if wedge else {"margin: 0.2": RAY})))


def random_regions(beams, rng, n_fields: int, near_m: float, far_m: float, blank=slice(0)):
    """Regions (measurement error 0.06 m) of n_fields random fields, each beam near_m to
    far_m (whole mm) but the beams blank (no field)."""
    dist = rng.uniform(near_m, far_m, (n_fields, beams.n)).round(3) * 1000
    dist[:, blank] = 0
    return make_regions(dist.astype(np.int64), beams, 0.06)


def plane_units(beams, xy: np.ndarray) -> np.ndarray:
    """Beam units of points, written out again for the reference (no wrap handling: the
    test arms stay in front of the scanner)."""
    d = xy - beams.position_m
    plane = np.degrees(np.arctan2(d[..., 1], d[..., 0]))
    device = beams.mirror * (plane - beams.rotation_deg)
    device = (device - beams.centre_device_deg + 180.0) % 360.0 - 180.0 + beams.centre_device_deg
    return (device - beams.start_deg) / beams.resolution_deg


def footprints(beams) -> np.ndarray:
    """Each beam's footprint as shapely geometry: a thin triangle 60 m long (wedge), or
    the ray as a segment: (n_beams,)."""
    p = beams.position_m
    if beams.wedge:
        a = beams.plane_rad(np.arange(beams.n)[:, None] + np.array([-0.5, 0.5])[None, :])
        far = p + 60 * np.stack([np.cos(a), np.sin(a)], axis=-1)  # (n, 2, 2)
        ring = np.concatenate([np.broadcast_to(p, (beams.n, 1, 2)), far], axis=1)
        return shapely.polygons(ring)
    a = beams.plane_rad(np.arange(beams.n))
    far = p + 60 * np.stack([np.cos(a), np.sin(a)], axis=-1)
    return shapely.linestrings(np.stack([np.broadcast_to(p, far.shape), far], axis=1))


def reference_requirements(beams, shape, feet=None) -> np.ndarray:
    """Per beam the farthest distance of a shapely shape inside the beam's footprint,
    -1 where nothing: (n_beams,)."""
    feet = footprints(beams) if feet is None else feet
    parts = shapely.intersection(shape, feet)
    xy, idx = shapely.get_coordinates(parts, return_index=True)
    out = np.full(beams.n, -1.0)
    np.maximum.at(out, idx, np.hypot(*(xy - beams.position_m).T))
    return out


@pytest.mark.parametrize(
    "name,replace",
    [
        ("small", {}),
        ("outline_mirrored", {}),
        ("ray", {}),
        ("small", {"rotation: -90": "rotation: -80"}),
    ],
)
def test_exact_requirements_match_shapely(name, replace):
    m = machine(name, **replace)
    chain, (pieces, _), beams = chain_of(m), pieces_of(m), beams_of(m)
    rng = np.random.default_rng(3)
    lo = np.array([j.min_deg for j in m.arm.joints])
    hi = np.array([j.max_deg for j in m.arm.joints])
    poses = lo + (hi - lo) * rng.random((3, len(lo)))
    joints, phi = chain.frames(poses)
    a = to_plane(joints, phi, pieces.link, pieces.va_m)
    b = to_plane(joints, phi, pieces.link, pieces.vb_m)
    req, over = pose_requirements_m(np.concatenate([a, b], axis=-1), pieces.radius_m, beams)
    assert (over == 0).all()
    for q in range(len(poses)):
        arm = shapely.union_all(
            [
                shapely.LineString([a[q, s], b[q, s]]).buffer(
                    pieces.radius_m[s], quad_segs=QUAD_SEGS
                )
                for s in range(len(pieces.link))
            ]
        )
        ref = reference_requirements(beams, arm)
        seen = ref >= 0
        r = pieces.radius_m.max()
        inscribed = r * (1 - math.cos(math.pi / (4 * QUAD_SEGS)))
        # a ray that grazes a circle leaves it up to sqrt(2 r eps) later than it leaves
        # the inscribed polygon
        grazing = math.sqrt(2 * r * inscribed)
        # the exact evaluator sees every beam shapely sees, never nearer, and farther by
        # no more than the buffer's inscription error
        got = req[q]
        assert (got[seen] >= ref[seen] - 1e-9).all()
        assert (got[seen] <= ref[seen] + grazing + inscribed + 1e-9).all()
        assert seen.sum() >= (got >= 0).sum() - 2


def _random_cells(m, rng, n, scale):
    lo = np.array([j.min_deg for j in m.arm.joints])
    hi = np.array([j.max_deg for j in m.arm.joints])
    c = lo + (hi - lo) * rng.random((n, len(lo)))
    h = scale * rng.random((n, len(lo))) * np.array([j.step_deg for j in m.arm.joints])
    return c, h


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([0.05, 0.5, 2.0]))
def test_enclosures_hold_every_pose_of_a_cell(seed, scale):
    """Random cells, random poses inside, points along every piece: each point lies in
    the tapered capsule of the motion bound and in the first-order hull dilated by its
    remainder; and the circumscribed polygons contain both."""
    m = machine("outline_mirrored")
    chain, (pieces, _) = chain_of(m), pieces_of(m)
    rng = np.random.default_rng(seed)
    c, h = _random_cells(m, rng, 4, scale)
    h_rad = np.radians(h)
    joints, phi = chain.frames(c)
    a = to_plane(joints, phi, pieces.link, pieces.va_m)
    b = to_plane(joints, phi, pieces.link, pieces.vb_m)
    da = motion_bound_m(a, joints, pieces.link, h_rad)
    db = motion_bound_m(b, joints, pieces.link, h_rad)
    s_along = np.linspace(0, 1, 9)
    for k in range(len(c)):
        q = c[k] + h[k] * (2 * rng.random((20, len(c[k]))) - 1)
        qj, qphi = chain.frames(q)
        for p in range(len(pieces.link)):
            m_link = int(pieces.link[p])
            local = (1 - s_along)[:, None] * pieces.va_m[p] + s_along[:, None] * pieces.vb_m[p]
            pts = to_plane(qj, qphi, np.full(len(local), m_link), local).reshape(-1, 2)
            ak, bk = a[k : k + 1, p], b[k : k + 1, p]
            ra, rb = np.maximum(da[k : k + 1, p], 1e-9), np.maximum(db[k : k + 1, p], 1e-9)
            caps = shapely.Polygon(tapered_capsules_m(ak, ra, bk, rb)[0])
            e = max(
                remainder_m(
                    chain.lengths_m, m_link, float(np.hypot(*pieces.va_m[p])), h_rad[k : k + 1]
                )[0],
                remainder_m(
                    chain.lengths_m, m_link, float(np.hypot(*pieces.vb_m[p])), h_rad[k : k + 1]
                )[0],
            )
            hull, count = first_order_hulls(
                np.stack([ak, bk], axis=1), joints[k : k + 1], m_link + 1, h_rad[k : k + 1]
            )
            hull_poly = shapely.MultiPoint(hull[0, : count[0]]).convex_hull
            assert (shapely.distance(hull_poly, shapely.points(pts)) <= e + 1e-12).all()
            rounded = shapely.Polygon(rounded_polygons(hull, count, np.array([e + 1e-9]), 64)[0])
            assert rounded.is_valid
            assert rounded.covers(hull_poly.buffer(e, quad_segs=64))
            assert caps.is_valid
            assert caps.covers(shapely.Point(bk[0]).buffer(rb[0], quad_segs=64))
            # every point stays within the motion bound, interpolated along the piece
            bound = (1 - s_along)[None, :] * ra[0] + s_along[None, :] * rb[0]
            centre = (1 - s_along)[:, None] * ak[0] + s_along[:, None] * bk[0]
            moved = np.hypot(*(pts.reshape(-1, len(s_along), 2) - centre[None]).transpose(2, 0, 1))
            assert (moved <= bound + 1e-12).all()
            assert caps.covers(shapely.MultiPoint(pts))


def test_tangent_quads_and_disks_make_the_hull():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(40, 2))
    b = a + rng.normal(size=(40, 2))
    ra, rb = rng.uniform(0.05, 0.8, 40), rng.uniform(0.05, 0.8, 40)
    quad, nested = tangent_quads_m(a, ra, b, rb)
    for k in range(40):
        da = shapely.Point(a[k]).buffer(ra[k], quad_segs=256)
        db = shapely.Point(b[k]).buffer(rb[k], quad_segs=256)
        hull = shapely.union(da, db).convex_hull
        parts = [da, db] if nested[k] else [da, db, shapely.Polygon(quad[k])]
        union = shapely.union_all(parts)
        assert abs(union.area - hull.area) <= 1e-3 * hull.area


@pytest.mark.parametrize("wedge", [True, False])
def test_slack_routines_match_shapely(wedge):
    beams = small_beams(wedge)
    rng = np.random.default_rng(11)
    regions = random_regions(beams, rng, 2, 1.0, 4.0, blank=slice(100))
    geo = beam_geometry(beams)
    px, py = beams.position_m
    centres = beams.position_m + rng.uniform(0.8, 2.5, (12, 1)) * np.stack(
        [np.cos(t := rng.uniform(-1.2, 0.9, 12)), np.sin(t)], axis=1
    )
    r = rng.uniform(0.02, 0.3, 12)
    field = rng.integers(0, 2, 12)
    got_disk = disk_slack_m(centres, r, field, regions.radius_m, px, py, geo, wedge)
    tri = centres[:, None, :] + rng.normal(scale=0.3, size=(12, 3, 2))
    got_poly = polygon_slack_m(tri, field, regions.radius_m, px, py, geo, wedge)
    for k in range(12):
        rho = regions.radius_m[field[k]]
        for shape, got in (
            (shapely.Point(centres[k]).buffer(r[k], quad_segs=256), got_disk[k]),
            (shapely.Polygon(tri[k]), got_poly[k]),
        ):
            req = reference_requirements(beams, shape)
            u = plane_units(beams, shapely.get_coordinates(shape))
            lo, hi = beams.fov_units
            if (u < lo).any() or (u > hi).any():
                assert got == -np.inf
                continue
            seen = req >= 0
            want = np.min(rho[seen] - req[seen]) if seen.any() else np.inf
            assert got <= want + 1e-9  # never more slack than shapely finds
            assert got >= want - 2e-4 * (1 + r[k])  # and no less than a buffer's error


def test_rounded_slack_is_the_minimum_over_its_parts():
    beams = small_beams(wedge=True)
    rng = np.random.default_rng(2)
    regions = random_regions(beams, rng, 1, 2.0, 3.0)
    geo = beam_geometry(beams)
    px, py = beams.position_m
    pts = beams.position_m + np.array([1.2, -0.6]) + rng.normal(scale=0.2, size=(20, 6, 2))
    hulls = np.zeros((20, 9, 2))
    counts = np.zeros(20, dtype=np.int64)
    for k in range(20):
        h = np.array(shapely.MultiPoint(pts[k]).convex_hull.exterior.coords)[:-1][::-1]
        if shapely.LinearRing(h).is_ccw is False:
            h = h[::-1]
        hulls[k, : len(h)] = h
        hulls[k, len(h) :] = h[-1]
        counts[k] = len(h)
    rho = rng.uniform(0.05, 0.3, 20)
    got = rounded_slack_m(
        hulls, counts, rho, np.zeros(20, dtype=np.int64), regions.radius_m, px, py, geo, True
    )
    for k in range(20):
        shape = shapely.Polygon(hulls[k, : counts[k]]).buffer(rho[k], quad_segs=256)
        req = reference_requirements(beams, shape)
        seen = req >= 0
        want = np.min(regions.radius_m[0][seen] - req[seen])
        assert want - 2e-4 <= got[k] <= want + 1e-9


def _rounded_slack_every_term(hull, count, rho, field, radius_m, px, py, geo, wedge):
    """The rounded hull's slack with every term of its inner polygon (corners, offset
    edges and chords: polygon_slack_m), besides its corners' disks."""
    out = np.empty(len(count))
    for q, k in enumerate(count):
        corners = hull[q, :k]
        disks = disk_slack_m(
            corners, np.full(k, rho[q]), np.full(k, field[q]), radius_m, px, py, geo, wedge
        )
        out[q] = disks.min()
        if k >= 2 and out[q] > -np.inf:
            e = np.roll(corners, -1, axis=0) - corners
            n = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.hypot(e[:, 0], e[:, 1])[:, None]
            ring = np.stack([corners + rho[q] * n, np.roll(corners, -1, axis=0) + rho[q] * n], 1)
            poly = polygon_slack_m(
                ring.reshape(1, 2 * k, 2), field[q : q + 1], radius_m, px, py, geo, wedge
            )
            out[q] = min(out[q], poly[0])
    return out


@pytest.mark.parametrize("wedge", [True, False])
def test_rounded_slack_skips_only_terms_its_disks_dominate(wedge):
    """rounded_slack_m looks only at the inner polygon's offset edges: the same slack as
    with its corners and chords too, on hulls near and across the field's edges, the
    field of view's edges and the scanner."""
    beams = small_beams(wedge)
    rng = np.random.default_rng(5)
    regions = random_regions(beams, rng, 2, 1.0, 3.0, blank=slice(60))
    geo = beam_geometry(beams)
    px, py = beams.position_m
    n = 400
    where = beams.position_m + rng.uniform(0.0, 3.5, (n, 1)) * np.stack(
        [np.cos(t := rng.uniform(-np.pi, np.pi, n)), np.sin(t)], axis=1
    )
    pts = where[:, None, :] + rng.normal(scale=rng.uniform(0.01, 0.6, (n, 1, 1)), size=(n, 4, 2))
    joints = where[:, None, :] + rng.normal(size=(n, 4, 2))
    h = rng.uniform(0.0, 0.1, (n, 3))
    h[:20] = 0.0  # points and segments
    pts[:10, 1:] = pts[:10, :1]
    hull, count = first_order_hulls(np.ascontiguousarray(pts), joints, 3, h)
    rho = rng.uniform(1e-6, 0.4, n)
    field = rng.integers(0, 2, n)
    args = (hull, count, rho, field, regions.radius_m, px, py, geo, wedge)
    got = rounded_slack_m(*args)
    want = _rounded_slack_every_term(*args)
    assert np.isfinite(want).sum() > n // 3 and (want == -np.inf).sum() > 10
    assert (np.isinf(got) == np.isinf(want)).all()
    fin = np.isfinite(want)
    assert np.allclose(got[fin], want[fin], rtol=0.0, atol=1e-12)
    assert (got[~fin] == want[~fin]).all()


@pytest.mark.parametrize("name", ["small", "outline_mirrored"])
def test_region_lies_inside_the_true_field(name):
    """Points of the shapely region satisfy |x - P| <= rho on every beam whose closed
    wedge holds them; points well inside the true field are in the region."""
    beams = beams_of(machine(name))
    rng = np.random.default_rng(4)
    regions = random_regions(beams, rng, 1, 1.0, 5.0, blank=slice(50, 60))
    rho = regions.radius_m[0]
    ang = beams.plane_rad(rng.uniform(-0.5, beams.n - 0.5, 20000))
    r = rng.uniform(0, 5.2, 20000)
    xy = beams.position_m + r[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    inside = shapely.contains_xy(regions.geoms[0], xy[:, 0], xy[:, 1])
    u = plane_units(beams, xy)
    lo = np.clip(np.ceil(u - 0.5).astype(int), 0, beams.n - 1)
    hi = np.clip(np.floor(u + 0.5).astype(int), 0, beams.n - 1)
    limit = np.minimum(rho[lo], rho[hi])
    assert (r[inside] <= limit[inside] + 1e-12).all()
    well_inside = (r < limit - 1e-3) & (np.abs(u - np.round(u)) < 0.45)
    assert inside[well_inside].all()


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([0.1, 1.0]))
def test_whole_convex_outline_enclosure(seed, scale):
    """thor's bucket (a convex outline) at random poses of a random cell: every point of
    the bucket, inside included, lies in the hull of its corners' zonotopes dilated by
    the remainder of its farthest corner."""
    m = load_machine(REPO / "machines" / "thor.yaml")
    chain, (_, outlines) = chain_of(m), pieces_of(m)
    (bucket,) = outlines
    rng = np.random.default_rng(seed)
    c, h = _random_cells(m, rng, 3, scale)
    h_rad = np.radians(h)
    joints, phi = chain.frames(c)
    k = len(bucket.vertices_m)
    corners = to_plane(joints, phi, np.full(k, bucket.link), bucket.vertices_m)
    far = float(np.hypot(*bucket.vertices_m.T).max())
    e = remainder_m(chain.lengths_m, bucket.link, far, h_rad)
    hull, count = first_order_hulls(np.ascontiguousarray(corners), joints, bucket.link + 1, h_rad)
    w = rng.dirichlet(np.ones(k), 200)  # points inside the outline
    inner = w @ bucket.vertices_m
    for i in range(len(c)):
        q = c[i] + h[i] * (2 * rng.random((20, len(c[i]))) - 1)
        qj, qphi = chain.frames(q)
        pts = to_plane(qj, qphi, np.full(len(inner), bucket.link), inner).reshape(-1, 2)
        poly = shapely.MultiPoint(hull[i, : count[i]]).convex_hull
        assert (shapely.distance(poly, shapely.points(pts)) <= e[i] + 1e-12).all()


@pytest.mark.parametrize("wedge", [True, False])
def test_grown_region_takes_what_leaves_by_less_than_its_resolution(wedge):
    """A disk grazing the boundary ray between a long beam and a short one: placed by the
    exact check, not by shapely's polygon (it pokes out by the polygon's overshoot),
    within the grown region; pushed across the ray by more than the resolution it is
    not within."""
    beams = small_beams(wedge)
    i = beams.n // 2
    dist = np.full((1, beams.n), 4000, dtype=np.int64)
    dist[0, : i + 1] = 1000  # beams up to i reach 1 m, the rest 4 m
    regions = make_regions(dist, beams, 0.06)
    p = beams.position_m
    edge = float(beams.plane_rad(np.array([i + 0.5]))[0])  # boundary ray of beams i, i + 1
    inward = float(beams.plane_rad(np.array([i + 1.0]))[0]) - edge
    normal = np.sign(inward) * np.array([-math.sin(edge), math.cos(edge)])
    along = np.array([math.cos(edge), math.sin(edge)])
    r = 0.3
    geo = beam_geometry(beams)
    for gap_m, exact_ok, within in ((2e-4, True, True), (-0.02, False, False)):
        centre = p + 2.5 * along + (r + gap_m) * normal
        slack = disk_slack_m(
            centre[None], np.array([r]), np.zeros(1, np.int64), regions.radius_m, *p, geo, wedge
        )[0]
        polygon = shapely.Point(centre).buffer(r / math.cos(math.pi / 64), quad_segs=32)
        field = np.zeros(1, dtype=np.int64)
        assert (slack >= 0) == exact_ok
        assert bool(regions.within(np.array([polygon]), field)[0]) == within
        if wedge and exact_ok:
            assert not regions.holds(np.array([polygon]), field)[0]  # shapely alone cannot
