"""The permitted slew speed (fieldc.kernel.slewspeed) against a time-stepped simulation:
the superstructure slews at the cell's speed, an obstacle crosses the scan plane (the
field fires), the machine reacts, brakes and stands, while the arm moves at up to its
joints' top speeds; no obstacle may meet the body. At 1.1 times the speed, the worst case
of some cell does meet it. The blind zone against the definition at sampled poses."""

from __future__ import annotations

import math

import numpy as np
from slewbrute import plane_points
from test_slew_kernel import machine_of

from fieldc.kernel.slew import slew_geometry
from fieldc.kernel.slewspeed import SpeedModel, blind_links, permitted_speeds

LINKS = {"ranges": [(0.0, 40.0), (-80.0, -20.0)], "lengths": [2.6, 2.0], "widths": [0.5, 0.4]}
DT_S = 0.002


def machine():
    m = machine_of(LINKS, 0.2, (-1.2, 2.0), -90.0, 1.1, (-0.4, 0.0), [(-0.3, 0.3), (-0.4, 0.4)])
    import dataclasses

    joints = tuple(
        dataclasses.replace(j, max_speed_deg_s=s)
        for j, s in zip(m.arm.joints, (15.0, 25.0), strict=True)
    )
    return dataclasses.replace(m, arm=dataclasses.replace(m.arm, joints=joints))


def cells(m):
    """A few cells of the grid (centres, halves), degrees."""
    rng = np.random.default_rng(7)
    lo = np.array([j.min_deg for j in m.arm.joints])
    hi = np.array([j.max_deg for j in m.arm.joints])
    steps = np.array([4.0, 6.0])
    c = lo + steps / 2 + np.floor(rng.random((12, 2)) * (hi - lo) / steps) * steps
    return c, np.tile(steps / 2, (len(c), 1))


def body_at(m, g, pose):
    """Plane points and their link's lateral interval in u: (x, y, ulo, uhi)."""
    x, y, link = plane_points(m, pose, n_line=24, n_circle=24)
    return x, y, g.u_lo_m[link], g.u_hi_m[link]


def least_turn(m, g, pose):
    """d_theta's least value over the protected body points at the pose (radians), and
    that point's (rho, y): brute force."""
    x, y, _, uhi = body_at(m, g, pose)
    r = x - g.axis_x_m
    rho = np.hypot(r, uhi)
    ok = (r > 0) & (rho >= g.rmin_m)
    if not ok.any():
        return math.inf, None
    d = np.arcsin(g.e_m / rho[ok]) - np.arctan2(uhi[ok], r[ok])
    k = int(np.argmin(d))
    return float(d[k]), (float(rho[ok][k]), float(y[ok][k]))


def simulate(m, g, omega, start, velocity, obstacle):
    """Slew at omega (deg/s) towards the plane; the obstacle (rho, y) starts just outside
    the plane; the arm starts at `start` moving at `velocity` (deg/s per joint, held at
    the joint ranges). Returns True when the obstacle meets the body before the machine
    stands. The obstacle is detected where it crosses the plane."""
    slew = m.slew
    T = m.scanner.response_time_s + slew.reaction_s
    lo = np.array([j.min_deg for j in m.arm.joints])
    hi = np.array([j.max_deg for j in m.arm.joints])
    rho, oy = obstacle
    theta_c = math.asin(g.e_m / rho)
    theta = theta_c + 1e-9  # in the superstructure's frame; slewing turns it clockwise
    w, t, detected = omega, 0.0, None
    margin = m.fields.margin_m
    while w > 0.0:
        pose = np.clip(start + velocity * t, lo, hi)
        ox = g.axis_x_m + rho * math.cos(theta)
        ou = rho * math.sin(theta)
        if _inside(m, pose, ox, oy, ou, g, margin):
            return True
        if detected is None and theta <= theta_c:
            detected = t
        if detected is not None and t >= detected + T:
            w -= slew.deceleration_deg_s2 * DT_S
        theta -= math.radians(max(w, 0.0)) * DT_S
        t += DT_S
    return False


def _inside(m, pose, x, y, u, g, margin):
    """Is (x, y, u) inside the product body of some link at the pose?"""
    phi = np.cumsum(np.radians(pose))
    joint = np.zeros(2)
    for k, j in enumerate(m.arm.joints):
        c, s = math.cos(phi[k]), math.sin(phi[k])
        end = joint + j.link.length_m * np.array([c, s])
        if g.u_lo_m[k] <= u <= g.u_hi_m[k]:
            d = end - joint
            tq = np.clip(np.dot([x, y] - joint, d) / np.dot(d, d), 0.0, 1.0)
            if math.hypot(*(np.array([x, y]) - joint - tq * d)) <= 0.5 * j.link.width_m + margin:
                return True
        joint = end
    return False


def test_random_obstacles_never_meet_the_body_at_the_permitted_speed():
    m = machine()
    g = slew_geometry(m, m.scanner)
    c, h = cells(m)
    speeds = permitted_speeds(m, g, c, h)
    assert (speeds > 0).all() and (speeds <= m.slew.max_speed_deg_s).all()
    rng = np.random.default_rng(11)
    vmax = np.array([j.max_speed_deg_s for j in m.arm.joints])
    for k in range(len(c)):
        for _ in range(4):
            start = c[k] + h[k] * rng.uniform(-1, 1, 2)
            velocity = vmax * rng.choice([-1.0, 0.0, 1.0], 2)
            _, point = least_turn(m, g, np.clip(start + velocity, c[k] - 30, c[k] + 30))
            if point is None:
                continue
            rho, y = point
            rho -= rng.uniform(0.005, 0.3)  # through the body, not grazing it
            if rho < g.rmin_m:
                continue
            assert not simulate(m, g, speeds[k], start, velocity, (rho, y)), (k, speeds[k])


def test_the_worst_case_meets_the_body_at_1_1_times_the_speed():
    m = machine()
    g = slew_geometry(m, m.scanner)
    c, h = cells(m)
    speeds = permitted_speeds(m, g, c, h)
    model = SpeedModel(m, g)
    hit = 0
    for k in range(len(c)):
        fast = 1.1 * speeds[k]
        if fast > m.slew.max_speed_deg_s:
            continue
        # the pose of the widened cell (for the fast speed) with the least turn, the arm
        # moving to it from the cell at its top speeds, the obstacle at its critical point
        wc, wh = model.widened(c[k : k + 1], h[k : k + 1], np.array([fast]))
        grid = np.array(np.meshgrid(*[np.linspace(-1, 1, 9)] * 2, indexing="ij")).reshape(2, -1).T
        best, best_q, best_pt = math.inf, None, None
        for frac in grid:
            q = wc[0] + wh[0] * frac
            d, pt = least_turn(m, g, q)
            if d < best:
                best, best_q, best_pt = d, q, pt
        if best_pt is None:
            continue
        start = np.clip(best_q, c[k] - h[k], c[k] + h[k])
        vmax = np.array([j.max_speed_deg_s for j in m.arm.joints])
        velocity = np.sign(best_q - start) * vmax
        # the arm stops at best_q: simulate with velocity until it arrives, then still
        arrive = np.max(np.abs(best_q - start) / vmax)
        if arrive > 0:
            velocity = (best_q - start) / arrive
        rho, y = best_pt
        if simulate(m, g, fast, start, velocity, (rho - 0.01, y)):  # through it, not grazing
            hit += 1
    assert hit >= 1


def test_the_blind_zone_is_the_definition_at_the_poses():
    m = machine()
    g = slew_geometry(m, m.scanner)
    c, _ = cells(m)
    got = blind_links(m, g, c)
    for k in range(len(c)):
        x, _, link = plane_points(m, c[k], n_line=40, n_circle=48)
        near = g.w_near_m[link]
        r = x - g.axis_x_m
        blind = (r <= 0) | (np.hypot(r, near) < g.rmin_m)
        want = np.zeros(len(m.arm.joints), dtype=bool)
        np.logical_or.at(want, link, blind)
        # the sampled body can only miss blind points, never invent them
        assert (got[k] | ~want).all()


def test_a_link_that_enters_the_blind_zone_somewhere_in_a_cell_is_named_for_the_cell(tmp_path):
    """With the cells' half-widths the blind zone is a bound over each cell: every pose
    sampled inside a cell where a link is in the blind zone (by the definition, on the
    sampled body) is a cell the build names that link for. The machine: a small arm whose
    stick enters the protected radius at poses inside cells whose centres keep it out."""
    import dataclasses
    from pathlib import Path

    from fieldc.build.cells import make_grid
    from fieldc.machine.check import load_machine

    text = (Path(__file__).parents[1] / "mounts" / "tiny_slewing.yaml").read_text()
    text = text.replace("offset: -1.2", "offset: -1.5").split("mounts:")[0]
    (tmp_path / "m.yaml").write_text(text)
    whole = load_machine(tmp_path / "m.yaml")
    m = dataclasses.replace(whole, scanner=whole.scanners[1], scanners=())
    g = slew_geometry(m, m.scanner)
    grid = make_grid(m.arm)
    c, h = grid.centres_deg, grid.halves_deg
    got = blind_links(m, g, c, h)
    at_centres = blind_links(m, g, c)
    assert (got | ~at_centres).all()  # a cell holds its centre
    rng = np.random.default_rng(3)
    for k in range(len(c)):
        for q in c[k] + h[k] * rng.uniform(-1, 1, (40, len(c[k]))):
            x, _, link = plane_points(m, q, n_line=40, n_circle=48)
            r = x - g.axis_x_m
            blind = (r <= 0) | (np.hypot(r, g.w_near_m[link]) < g.rmin_m)
            want = np.zeros(len(m.arm.joints), dtype=bool)
            np.logical_or.at(want, link, blind)
            assert (got[k] | ~want).all(), f"cell {k}: a pose inside it has a blind link"


def test_reach_bounds_every_pose_of_the_box():
    """SpeedModel.reach over random boxes of thor-slewing's joints, from a cell's width to
    a widened cell's (up to 40 deg half-width per joint), against the links' x extremes at
    the box's corners and random poses in it (brute force: every piece end at the pose,
    the piece's radius added); over a box of zero width both bounds are the pose's own."""
    import dataclasses
    from pathlib import Path

    from fieldc.kernel.geometry import make_pieces
    from fieldc.machine.check import load_machine

    root = Path(__file__).resolve().parents[2]
    m = load_machine(root / "machines" / "thor-slewing.yaml")
    view = dataclasses.replace(m, scanner=m.all_scanners()[0], scanners=())
    model = SpeedModel(view, slew_geometry(view, view.scanner))
    p = make_pieces(view)
    lengths = np.array([j.link.length_m for j in view.arm.joints])
    lo = np.array([j.min_deg for j in view.arm.joints])
    hi = np.array([j.max_deg for j in view.arm.joints])
    nj = len(lo)

    def extremes(poses_deg):
        """(largest x, least x) of each link's dilated body at each pose: (k, nj) each."""
        phi = np.cumsum(np.radians(poses_deg), axis=1)
        joints = np.zeros((len(poses_deg), nj + 1, 2))
        joints[:, 0] = view.arm.base_m
        step = lengths[None, :, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        joints[:, 1:] = joints[:, :1] + np.cumsum(step, axis=1)
        big = np.full((len(poses_deg), nj), -np.inf)
        small = np.full((len(poses_deg), nj), np.inf)
        for s in range(len(p.link)):
            m_ = p.link[s]
            cs, sn = np.cos(phi[:, m_]), np.sin(phi[:, m_])
            for v in (p.va_m[s], p.vb_m[s]):
                x = joints[:, m_, 0] + cs * v[0] - sn * v[1]
                big[:, m_] = np.maximum(big[:, m_], x + p.r0_m[s])
                small[:, m_] = np.minimum(small[:, m_], x - p.r0_m[s])
        return big, small

    rng = np.random.default_rng(3)
    n = 300
    c = rng.uniform(lo, hi, (n, nj))
    h = rng.uniform(0.0, 1.0, (n, nj)) ** 2 * 40.0
    top, low, floor = model.reach(c, h)
    corners = np.array([[1.0 if (o >> j) & 1 else -1.0 for j in range(nj)] for o in range(1 << nj)])
    u = np.vstack([corners, rng.uniform(-1, 1, (200, nj))])
    close = 0
    for k in range(n):
        big, small = extremes(c[k] + u * h[k])
        assert (big.max(axis=0) <= top[k] + 1e-9).all(), k
        assert (small.min(axis=0) >= floor[k] - 1e-9).all(), k
        close += int((top[k] - big.max(axis=0) < 0.05).sum())
    assert close > n  # not vacuous: over a third of the links' bounds within 5 cm
    at_c = extremes(c)
    flat = model.reach(c, np.zeros_like(h))
    assert np.array_equal(flat[1], low)  # the least x at the centre, whatever the box
    for bound, exact in ((flat[0], at_c[0]), (flat[1], at_c[1]), (flat[2], at_c[1])):
        assert np.allclose(bound, exact, rtol=0, atol=1e-9)
