"""The paper's method (THOR, section 4), for `fieldc build --method paper`.

Exactly what the paper does, no more: the sampled poses only (here the cell centres), the
arm as its bare centre lines (joint to joint, paper eq. 1: no width, no outline), one ray
per beam from the scanner (eq. 3), and per beam the farthest intersection of the ray with
any segment of any pose of the group, plus the safety margin added along the ray. Beams
whose ray meets no segment get no field (0).

It proves nothing: poses between the samples, the points between the rays, and every
part of the arm off its centre line are not looked at. `fieldc verify` shows what that
misses.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from fieldc.machine import Machine


@nb.njit(cache=True)
def _units(px, py, x, y, rot, mirror, start, res, centre) -> float:
    plane = math.degrees(math.atan2(y - py, x - px))
    device = mirror * (plane - rot)
    device = (device - centre + 180.0) % 360.0 - 180.0 + centre
    return (device - start) / res


@nb.njit(cache=True, parallel=True)
def _farthest(joints, group, n_groups, px, py, rot, mirror, start, res, n_beams, n_chunks):
    """joints: (n_poses, n_joints + 1, 2) -> (n_groups, n_beams) farthest hit, -1 if none."""
    n_poses = joints.shape[0]
    centre = start + 0.5 * (n_beams - 1) * res
    turn = 360.0 / res
    acc = np.full((n_chunks, n_groups, n_beams), -1.0)
    per = (n_poses + n_chunks - 1) // n_chunks
    for c in nb.prange(n_chunks):
        out = acc[c]
        for q in range(c * per, min(n_poses, (c + 1) * per)):
            g = group[q]
            for s in range(joints.shape[1] - 1):
                ax, ay = joints[q, s, 0] - px, joints[q, s, 1] - py
                bx, by = joints[q, s + 1, 0] - px, joints[q, s + 1, 1] - py
                ex, ey = bx - ax, by - ay
                cross_ab = ax * by - ay * bx
                if cross_ab == 0.0 and ax * bx + ay * by <= 0.0:
                    continue  # the scanner lies on this centre line
                ua = _units(px, py, ax + px, ay + py, rot, mirror, start, res, centre)
                ub = ua + mirror * math.degrees(math.atan2(cross_ab, ax * bx + ay * by)) / res
                lo, hi = min(ua, ub), max(ua, ub)
                for shift in (-turn, 0.0, turn):
                    i0 = max(0, math.ceil(lo - shift))
                    i1 = min(n_beams - 1, math.floor(hi - shift))
                    for i in range(i0, i1 + 1):
                        ang = math.radians(rot + mirror * (start + i * res))
                        dx, dy = math.cos(ang), math.sin(ang)
                        den = dx * ey - dy * ex
                        if den != 0.0:
                            t = (ax * ey - ay * ex) / den
                        else:  # the ray runs along the segment
                            t = max(math.hypot(ax, ay), math.hypot(bx, by))
                        if t > out[g, i]:
                            out[g, i] = t
    res_out = np.full((n_groups, n_beams), -1.0)
    for c in range(n_chunks):
        res_out = np.maximum(res_out, acc[c])
    return res_out


def centre_line_joints_m(machine: Machine, angles_deg: np.ndarray) -> np.ndarray:
    """Paper eq. 1 from the arm's base: (n_poses, n_joints + 1, 2) metres, J_N the tip."""
    phi = np.cumsum(np.radians(np.asarray(angles_deg, dtype=np.float64)), axis=1)
    lengths = np.array([j.link.length_m for j in machine.arm.joints], dtype=np.float64)
    steps = lengths[None, :, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    out = np.empty((phi.shape[0], phi.shape[1] + 1, 2))
    out[:, 0] = machine.arm.base_m
    out[:, 1:] = np.asarray(machine.arm.base_m, dtype=np.float64) + np.cumsum(steps, axis=1)
    return out


def paper_requirements(
    machine: Machine, centres_deg: np.ndarray, group_of_cell: np.ndarray, n_groups: int
) -> np.ndarray:
    """The paper's fields: (n_groups, n_beams) float64 metres, 0 where no ray hits.

    centres_deg: (n_cells, n_joints) degrees, the sampled poses; group_of_cell: (n_cells,)
    the group of each. Beam i's ray has plane angle rotation + a_i (rotation - a_i when
    mirrored), a_i = fov[0] + i * resolution; its requirement is the farthest
    intersection with a centre-line segment of any pose of the group, plus the margin.
    """
    sc = machine.scanner
    n_beams = int(sc.beams)
    group = np.ascontiguousarray(group_of_cell, dtype=np.int64)
    out = np.full((n_groups, n_beams), -1.0)
    batch = 200_000
    n_chunks = max(1, 4 * nb.get_num_threads())
    for a in range(0, len(group), batch):
        joints = centre_line_joints_m(machine, centres_deg[a : a + batch])
        far = _farthest(
            np.ascontiguousarray(joints),
            group[a : a + batch],
            int(n_groups),
            float(sc.position_m[0]),
            float(sc.position_m[1]),
            float(sc.rotation_deg),
            -1.0 if sc.mirrored else 1.0,
            float(sc.fov_deg[0]),
            float(sc.resolution_deg),
            n_beams,
            min(n_chunks, max(1, len(joints))),
        )
        out = np.maximum(out, far)
    return np.where(out >= 0.0, out + float(machine.fields.margin_m), 0.0)
