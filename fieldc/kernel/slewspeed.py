"""The permitted slew speed of each lookup cell, and the links that enter a scanner's blind
zone (the docs' Slewing page).

An obstacle at radius rho from the slew axis crosses the scan plane at the angle
asin(e / rho) from the forward direction and meets a body point (r, u) at atan2(u, r); the
superstructure turns by d_theta = asin(e / rho) - atan2(u, r) between detection and
contact. d_theta falls as r grows at any fixed u < e, so over a link's body at a pose its
least value is at the body's largest r and one of a few lateral positions
(SpeedModel.least_turn_deg); a link with no protected point sets no limit. D(cell) is the
least over the cell's poses and links: computed here from an upper bound of each link's
largest x over the cell (_reach: the tighter of first order with its remainder and
intervals, at each piece end), which gives a lower bound of D.

Slewing at omega, the machine turns omega T + omega^2 / (2 dec) before it stands, T the
scanner's response time plus the reaction, so omega is permitted while that is at most
D: Omega(D) = dec (sqrt(T^2 + 2 D / dec) - T). The joints keep moving until the machine
stands: the cell's poses are those the joints reach at their max_speed within latency +
window + T + omega / dec. omega is valid when omega <=
Omega(D(cell widened for omega)); the valid speeds are an interval [0, omega*] (the left
side grows, the right side falls with omega). The table holds a certified valid speed, at
most slew.max_speed, rounded down to 0.01 deg/s: a lower bound of omega*.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.kernel.envelope import _n_chunks
from fieldc.kernel.geometry import make_pieces

TWO_PI = 2.0 * math.pi
GUARD = 1e-12  # relative, outward: what a bound's float rounding may have taken off

ROUNDS = 6  # tries to raise each cell's certified speed towards omega*
SPLIT_JOINTS = 3  # the widened cell's widest joints, each cut into SPLIT_PARTS
SPLIT_PARTS = 2


@nb.njit(cache=True, inline="always")
def _cos_top(lo, hi) -> float:
    """The largest cos over [lo, hi] (radians, lo <= hi)."""
    if math.ceil(lo / TWO_PI) * TWO_PI <= hi:
        return 1.0
    return max(math.cos(lo), math.cos(hi))


@nb.njit(cache=True, parallel=True, nogil=True)
def _reach(centres, halves, link, va, vb, r0, polar, lengths, base, n_links, n_chunks):
    """(n, n_links): an upper bound of the largest x of each link's dilated body over each
    cell (radians), the least x of it at the cell's centre (exact at the pose), and a
    lower bound of that least x over the cell. polar: (S, 4) |va|, arg va, |vb|, arg vb.

    At every pose a piece's x is affine along it, so its extremes are at its ends; each
    end's x over the cell is bounded two ways and the tighter taken: to first order
    (x(c) +- sum_j h_j |y(c) - J_j,y(c)|, the x extent of its zonotope, plus the
    remainder sum_k |w_k| H_k^2 / 2 of fieldc.kernel.sweep) and by intervals (x = base x +
    sum_{k<m} l_k cos(phi_k) + |v| cos(phi_m + arg v), each term at its extreme over its
    absolute angle's interval)."""
    n, n_joints = centres.shape
    top = np.full((n, n_links), -np.inf)
    low = np.full((n, n_links), np.inf)
    floor = np.full((n, n_links), np.inf)
    for t in nb.prange(n_chunks):
        jx = np.empty(n_joints + 1)
        jy = np.empty(n_joints + 1)
        cs = np.empty(n_joints)
        sn = np.empty(n_joints)
        phi_lo = np.empty(n_joints)
        phi_hi = np.empty(n_joints)
        big_h = np.empty(n_joints)
        before_hi = np.empty(n_joints + 1)  # sum_{k<m} l_k max cos(phi_k), and min
        before_lo = np.empty(n_joints + 1)
        rest = np.empty(n_joints + 1)  # sum_{k<m} l_k H_k^2 / 2
        for k in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            c, h = centres[k], halves[k]
            jx[0], jy[0] = base[0], base[1]
            acc = hacc = 0.0
            before_hi[0] = before_lo[0] = rest[0] = 0.0
            for m in range(n_joints):
                acc += c[m]
                hacc += h[m]
                cs[m], sn[m] = math.cos(acc), math.sin(acc)
                jx[m + 1] = jx[m] + lengths[m] * cs[m]
                jy[m + 1] = jy[m] + lengths[m] * sn[m]
                phi_lo[m], phi_hi[m], big_h[m] = acc - hacc, acc + hacc, hacc
                before_hi[m + 1] = before_hi[m] + lengths[m] * _cos_top(acc - hacc, acc + hacc)
                before_lo[m + 1] = before_lo[m] - lengths[m] * _cos_top(
                    acc - hacc + math.pi, acc + hacc + math.pi
                )
                rest[m + 1] = rest[m] + lengths[m] * hacc * hacc * 0.5
            for s in range(link.shape[0]):
                m = link[s]
                for e in range(2):
                    v = va[s] if e == 0 else vb[s]
                    x = jx[m] + cs[m] * v[0] - sn[m] * v[1]
                    y = jy[m] + sn[m] * v[0] + cs[m] * v[1]
                    low[k, m] = min(low[k, m], x - r0[s])
                    lin = 0.0
                    for j in range(m + 1):
                        lin += h[j] * abs(y - jy[j])
                    norm, arg = polar[s, 2 * e], polar[s, 2 * e + 1]
                    rem = rest[m] + norm * big_h[m] * big_h[m] * 0.5
                    lo_t, hi_t = phi_lo[m] + arg, phi_hi[m] + arg
                    x_hi = min(x + lin + rem, base[0] + before_hi[m] + norm * _cos_top(lo_t, hi_t))
                    x_lo = max(
                        x - lin - rem,
                        base[0] + before_lo[m] - norm * _cos_top(lo_t + math.pi, hi_t + math.pi),
                    )
                    # outward by a rounding guard: cos and the sums round either way
                    top[k, m] = max(top[k, m], x_hi + r0[s] + GUARD * (1.0 + abs(x_hi)))
                    floor[k, m] = min(floor[k, m], x_lo - r0[s] - GUARD * (1.0 + abs(x_lo)))
    return top, low, floor


@nb.njit(cache=True, parallel=True, nogil=True)
def _least_turn_deg(top_x, axis_x, e, rmin, u_lo, u_hi, n_chunks):
    """SpeedModel.least_turn_deg: (n,) degrees."""
    n, n_links = top_x.shape
    out = np.full(n, np.inf)
    for t in nb.prange(n_chunks):
        for k in range(t * n // n_chunks, (t + 1) * n // n_chunks):
            best = np.inf
            for m in range(n_links):
                r = top_x[k, m] - axis_x
                if not r > 0.0:
                    continue
                edge = math.sqrt(max(rmin * rmin - r * r, 0.0))
                lo, hi = u_lo[m], u_hi[m]
                for q in range(4):
                    u = hi if q == 0 else lo if q == 1 else edge if q == 2 else -edge
                    rho = math.hypot(r, u)
                    if u >= lo and u <= hi and rho >= rmin * (1.0 - 1e-12):
                        d = math.asin(min(1.0, e / rho)) - math.atan2(u, r)
                        best = min(best, d)
            out[k] = math.degrees(best) if best < np.inf else np.inf
    return out


class SpeedModel:
    """One scanner's slew-speed table and blind zone for one machine (a per-scanner view:
    machine.scanner is the scanner) and its SlewGeometry."""

    def __init__(self, machine, geometry):
        self.machine = machine
        self.geometry = geometry
        slew = machine.slew
        sc = machine.scanner
        self.T_s = float(sc.response_time_s or 0.0) + float(slew.reaction_s)
        self.dec = float(slew.deceleration_deg_s2)
        self.vmax = float(slew.max_speed_deg_s)
        self.t0_s = float(machine.switching.latency_s) + float(slew.window_s)
        self.speeds = np.array([j.max_speed_deg_s or 0.0 for j in machine.arm.joints])
        self.lo = np.array([j.min_deg for j in machine.arm.joints])
        self.hi = np.array([j.max_deg for j in machine.arm.joints])
        p = make_pieces(machine)
        polar = np.stack(
            [np.hypot(*p.va_m.T), np.arctan2(p.va_m[:, 1], p.va_m[:, 0]),
             np.hypot(*p.vb_m.T), np.arctan2(p.vb_m[:, 1], p.vb_m[:, 0])], axis=1,
        )  # fmt: skip
        self.pieces = (p.link, p.va_m, p.vb_m, p.r0_m, np.ascontiguousarray(polar))
        self.lengths = np.array([j.link.length_m for j in machine.arm.joints])
        self.base = np.asarray(machine.arm.base_m, dtype=np.float64)

    def reach(self, centres_deg, halves_deg):
        """(top, low, floor): (n, n_links) an upper bound of each link's largest x over
        each cell, each link's least x at the cell's centre, and a lower bound of that
        least x over the cell, metres."""
        c = np.ascontiguousarray(np.radians(centres_deg), dtype=np.float64)
        h = np.ascontiguousarray(np.radians(halves_deg), dtype=np.float64)
        link, va, vb, r0, polar = self.pieces
        return _reach(c, h, link, va, vb, r0, polar, self.lengths, self.base, len(self.lengths),
                      _n_chunks(len(c)))  # fmt: skip

    def least_turn_deg(self, top_x):
        """D per cell (degrees) from each link's largest x (n, n_links); inf where no link
        has a protected point.

        d falls as r grows at any fixed u < e, so at each u the least d over protected
        points is at the largest r, r*. Along u at r*: on the side towards the plane d
        falls as u grows; on the far side it grows with |u| where r* >= e and falls where
        r* < e. So the least protected value is at one of u_hi, u_lo, or the protected
        radius's edge +-sqrt(rmin^2 - r*^2), whichever lie in the link's interval and are
        protected."""
        g = self.geometry
        return _least_turn_deg(
            np.ascontiguousarray(top_x, dtype=np.float64), float(g.axis_x_m), float(g.e_m),
            float(g.rmin_m), np.ascontiguousarray(g.u_lo_m, dtype=np.float64),
            np.ascontiguousarray(g.u_hi_m, dtype=np.float64), _n_chunks(len(top_x)),
        )  # fmt: skip

    def omega(self, turn_deg):
        """Omega(D): the largest speed whose stopping turn is at most D (deg/s)."""
        T, dec = self.T_s, self.dec
        d = np.maximum(turn_deg, 0.0)
        with np.errstate(invalid="ignore"):
            w = dec * (np.sqrt(T * T + 2.0 * d / dec) - T)
        return np.where(np.isinf(turn_deg), np.inf, w)

    def widened(self, centres_deg, halves_deg, omega):
        """The cells widened by each joint's max_speed over latency + window + the time to
        stand at omega: (centres, halves) degrees. Not held at the joint ranges (as the
        coverage's widening is not): a pose past a range is a superset, so still sound."""
        t = self.t0_s + self.T_s + omega / self.dec
        return centres_deg, halves_deg + self.speeds[None, :] * t[:, None]

    def limit(self, centres_deg, halves_deg, omega):
        """Omega(D(cell widened for omega)), capped at max_speed. D is the least over
        SPLIT_PARTS^k sub-boxes of the widened cell (its k = SPLIT_JOINTS widest joints
        cut into equal parts): the hull's remainder is second order in the box's size."""
        c, h = self.widened(centres_deg, halves_deg, omega)
        n, nj = c.shape
        k = min(SPLIT_JOINTS, nj)
        cut = np.argsort(-h, axis=1)[:, :k]  # (n, k) the widest joints of each cell
        grid = np.array(np.meshgrid(*[np.arange(SPLIT_PARTS)] * k, indexing="ij")).reshape(k, -1).T
        subs_c = np.repeat(c, len(grid), axis=0)
        subs_h = np.repeat(h, len(grid), axis=0)
        rows = np.arange(len(subs_c))
        for q in range(k):
            j = np.repeat(cut[:, q], len(grid))
            part = np.tile(grid[:, q], n)
            hj = subs_h[rows, j] / SPLIT_PARTS
            subs_c[rows, j] = subs_c[rows, j] - subs_h[rows, j] + (2 * part + 1) * hj
            subs_h[rows, j] = hj
        top, _, _ = self.reach(subs_c, subs_h)
        turn = self.least_turn_deg(top).reshape(n, len(grid)).min(axis=1)
        return np.minimum(self.omega(turn), self.vmax)

    def permitted(self, centres_deg, halves_deg) -> np.ndarray:
        """(n,) the certified permitted slew speed of each cell, deg/s (a lower bound of the
        cell's true limit; max_speed where nothing limits it; the build rounds it down)."""
        centres_deg = np.asarray(centres_deg, dtype=np.float64)
        halves_deg = np.asarray(halves_deg, dtype=np.float64)
        top = np.full(len(centres_deg), self.vmax)
        # valid: the speed the joints' longest motion allows (t(omega) <= t(max_speed))
        ok = self.limit(centres_deg, halves_deg, top)
        for _ in range(ROUNDS):
            want = self.limit(centres_deg, halves_deg, ok)  # >= ok; valid only if checked
            raise_ = want > ok + 1e-6
            if not raise_.any():
                break
            try_ = np.where(raise_, want, ok)
            check = self.limit(centres_deg, halves_deg, try_)
            good = raise_ & (check >= try_)
            mid = np.where(raise_ & ~good, 0.5 * (ok + want), ok)
            check_mid = self.limit(centres_deg, halves_deg, mid)
            good_mid = raise_ & ~good & (check_mid >= mid)
            ok = np.where(good, try_, np.where(good_mid, mid, ok))
        return ok

    def permitted_grid(self, centres_deg, halves_deg, shape) -> np.ndarray:
        """permitted() of a C-ordered grid of cells (shape: cells per joint), computed on
        blocks of neighbouring cells: the joints move much farther until the machine
        stands than a cell is wide, so a block's box (the union of its cells', a superset,
        so a lower bound for each) is barely larger than a widened cell. A joint's block
        spans about a quarter of its widening at max_speed, in cells."""
        c = np.asarray(centres_deg, dtype=np.float64).reshape(*shape, -1)
        h = np.asarray(halves_deg, dtype=np.float64).reshape(*shape, -1)
        steps = 2.0 * h.reshape(-1, len(shape)).max(axis=0)
        reach = self.speeds * (self.t0_s + self.T_s + self.vmax / self.dec)
        size = np.maximum(1, np.floor(reach / (4.0 * np.maximum(steps, 1e-12)))).astype(int)
        size = np.minimum(size, np.asarray(shape))
        blocks = [np.arange(0, n, s) for n, s in zip(shape, size, strict=True)]
        idx = np.array(np.meshgrid(*blocks, indexing="ij")).reshape(len(shape), -1).T
        lo = np.empty((len(idx), len(shape)))
        hi = np.empty((len(idx), len(shape)))
        for j in range(len(shape)):
            first = idx[:, j]
            last = np.minimum(first + size[j], shape[j]) - 1
            # the joint's cell edges do not depend on the other joints (a grid)
            centres_j = np.moveaxis(c[..., j], j, 0).reshape(shape[j], -1)[:, 0]
            halves_j = np.moveaxis(h[..., j], j, 0).reshape(shape[j], -1)[:, 0]
            lo[:, j] = centres_j[first] - halves_j[first]
            hi[:, j] = centres_j[last] + halves_j[last]
        speed_b = self.permitted(0.5 * (lo + hi), 0.5 * (hi - lo))
        # every cell takes its block's speed
        out = np.empty(shape)
        which = [np.arange(n) // s for n, s in zip(shape, size, strict=True)]
        nb_ = [len(b) for b in blocks]
        bi = np.ravel_multi_index(np.meshgrid(*which, indexing="ij"), nb_)
        out[...] = speed_b[bi]
        return out.reshape(-1)

    def blind(self, centres_deg, halves_deg=None) -> np.ndarray:
        """(n, n_links) bool: the link has points in the blind zone (behind the axis, or
        nearer it than the protected radius) at the pose, or with halves_deg, may have
        them at some pose of the cell."""
        c = np.asarray(centres_deg, dtype=np.float64)
        h = np.zeros_like(c) if halves_deg is None else np.asarray(halves_deg, dtype=np.float64)
        _, low, floor = self.reach(c, h)
        if halves_deg is not None:
            low = floor
        g = self.geometry
        r = low - g.axis_x_m
        return (r <= 0) | (np.hypot(r, g.w_near_m[None, :]) < g.rmin_m)


def permitted_speeds(machine, geometry, centres_deg, halves_deg, shape=None) -> np.ndarray:
    """(n,) the certified permitted slew speed of each cell, deg/s (machine: the
    per-scanner view; geometry: its SlewGeometry). shape (cells per joint): the cells are
    the whole C-ordered grid, taken in blocks (SpeedModel.permitted_grid)."""
    model = SpeedModel(machine, geometry)
    if shape is not None:
        return model.permitted_grid(centres_deg, halves_deg, tuple(shape))
    return model.permitted(centres_deg, halves_deg)


def blind_links(machine, geometry, centres_deg, halves_deg=None) -> np.ndarray:
    """(n, n_links) bool: the link enters the blind zone at the pose (or may, somewhere
    in the cell of halves_deg)."""
    return SpeedModel(machine, geometry).blind(centres_deg, halves_deg)
