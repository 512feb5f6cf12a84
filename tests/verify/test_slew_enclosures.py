"""The slewing proof's and speed check's enclosures over a box of poses, against brute
force: every body point at every sampled pose of the box lies in each kind of capsules
verify builds for its piece (shapely measures the distances), and no piece end's x
exceeds the speed check's bound."""

from __future__ import annotations

import dataclasses

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from fieldc.verify.arm import Chain, Pieces, segments_m
from fieldc.verify.slewcheck import _enlarged, box_end_x

GUARD_M = 1e-9  # float slack of the containment checks


@dataclasses.dataclass(frozen=True)
class _Arm:
    chain: Chain
    pieces: Pieces

    def segments_m(self, angles_deg):
        return segments_m(self.chain, self.pieces, angles_deg)


@st.composite
def arms_and_boxes(draw):
    n_joints = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    big = draw(st.booleans())
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.5, 3.0, n_joints)
    link = np.sort(rng.integers(0, n_joints, rng.integers(1, 7)))
    va = rng.uniform(-0.5, 3.0, (len(link), 2))
    vb = rng.uniform(-0.5, 3.0, (len(link), 2))
    arm = _Arm(
        Chain(base_m=rng.uniform(-1, 1, 2), lengths_m=lengths),
        Pieces(
            link=link.astype(np.int64), va_m=va, vb_m=vb, radius_m=rng.uniform(0, 0.4, len(link))
        ),
    )
    c = rng.uniform(-180, 180, (3, n_joints))
    h = rng.uniform(0.0, 30.0 if big else 2.0, (3, n_joints))
    return arm, c, h, rng


def _poses(c, h, rng, k=200):
    """Every corner of each box (up to 16) and k random poses in it: (n, m, J)."""
    n, n_joints = c.shape
    corners = np.array(
        [[1.0 if (o >> j) & 1 else -1.0 for j in range(n_joints)] for o in range(1 << n_joints)]
    )
    u = np.vstack([corners, rng.uniform(-1, 1, (k, n_joints))])
    return c[:, None, :] + u[None, :, :] * h[:, None, :]


@settings(max_examples=60, deadline=None)
@given(arms_and_boxes())
def test_every_kind_of_capsules_holds_the_pieces_over_the_box(case):
    arm, c, h, rng = case
    seg, rad, piece, kind, first = _enlarged(arm, c, h)
    assert first[-1] == seg.shape[1]
    poses = _poses(c, h, rng)
    t = np.linspace(0.0, 1.0, 9)
    for row in range(len(c)):
        at = arm.segments_m(poses[row])  # (m, S, 4)
        for p in range(len(arm.pieces.link)):
            pts = (
                at[:, p, None, :2] * (1.0 - t)[None, :, None]
                + at[:, p, None, 2:] * t[None, :, None]
            ).reshape(-1, 2)
            cloud = shapely.points(pts)
            for k in (0, 1, 2):
                sel = np.flatnonzero((piece == p) & (kind == k))
                assert len(sel), (p, k)
                r = rad[row, sel]
                lines = [
                    shapely.LineString([s[:2], s[2:]])
                    if np.any(s[:2] != s[2:])
                    else shapely.Point(s[:2])
                    for s in seg[row, sel]
                ]
                if k == 0:
                    d = shapely.distance(cloud, lines[0]) - r[0]
                else:  # the capsules' boundary holds a convex region: measure to its hull
                    hull = shapely.MultiPoint(seg[row, sel].reshape(-1, 2)).convex_hull
                    d = shapely.distance(cloud, hull) - r.max()
                    assert np.allclose(r, r[0])
                    if hull.geom_type == "Polygon":  # the capsules run along its boundary
                        along = shapely.union_all(lines).buffer(1e-7)
                        assert hull.exterior.difference(along).length < 1e-6, (row, p, k)
                assert d.max() <= GUARD_M, (row, p, k, float(d.max()))


@settings(max_examples=60, deadline=None)
@given(arms_and_boxes())
def test_the_speed_checks_end_bound_is_never_exceeded(case):
    arm, c, h, rng = case
    bound = box_end_x(arm, c, h, arm.segments_m(c))  # (n, 2S)
    poses = _poses(c, h, rng)
    for row in range(len(c)):
        at = arm.segments_m(poses[row])
        x = np.concatenate([at[..., 0], at[..., 2]], axis=1)  # (m, 2S)
        assert (x <= bound[row][None, :] + GUARD_M).all()
