"""The slewing kernel (fieldc.kernel.slew) against the brute-force crossing points of
slewbrute.py: never below them at a pose (sound), at most a stated excess above them; a
cell's bound above every pose of the cell; the limit case (the plane at the axis) equal
to the paper model's kernel; a right scanner the mirror of a left one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from slewbrute import crossing_requirement

from fieldc.catalog import MODELS
from fieldc.kernel.envelope import Kernel
from fieldc.kernel.geometry import make_beams, make_pieces
from fieldc.kernel.slew import SlewGeometry, SlewKernel, slew_geometry
from fieldc.machine import Arm, FieldsSpec, Joint, Link, Machine, Scanner, Slew

# What the kernel may exceed the dense brute force by at a pose: the model's own excess
# (the stadium around a stretched disk, Jensen's gap, the rim polygon, a thin box's
# height) plus the brute force's own gap between samples (it finds points only where it
# samples; slewbrute adds the exact points where the steep s = sqrt(rho^2 - e^2) begins).
# Measured over 120 random machines of this file: median 5 mm, at most 3.6 cm; over the
# suite's runs at most 6.1 cm (a rim part's box may be 1 cm thick, THIN_M).
EXCESS_M = 0.08


def machine_of(links, margin, scanner_xy, rotation, offset, axis, lateral):
    joints = tuple(
        Joint(f"j{k}", lo, hi, 5.0, Link(length_m=ln, width_m=w, lateral_m=lat))
        for k, ((lo, hi), ln, w, lat) in enumerate(zip(links["ranges"], links["lengths"],
                                                      links["widths"], lateral, strict=True))
    )  # fmt: skip
    sc = Scanner(
        model=MODELS["LMS151"], position_m=scanner_xy, rotation_deg=rotation, offset_m=offset,
        response_time_s=0.02,
    )  # fmt: skip
    return Machine(
        name="m",
        arm=Arm(joints),
        scanner=sc,
        fields=FieldsSpec(margin_m=margin),
        slew=Slew(axis_m=axis, max_speed_deg_s=30, deceleration_deg_s2=30, reaction_s=0.18),
    )


@st.composite
def slewing_machines(draw):
    n = draw(st.integers(1, 3))
    lengths = [draw(st.floats(0.8, 3.0)) for _ in range(n)]
    widths = [draw(st.floats(0.1, 0.6)) for _ in range(n)]
    first = draw(st.floats(-30, 60))
    ranges = [(first, first + 20.0)] + [(-60.0, -40.0)] * (n - 1)
    e = draw(st.floats(0.8, 1.6))
    margin = draw(st.floats(0.0, 0.3))
    lateral = []
    for _ in range(n):
        half = draw(st.floats(0.0, max(0.0, e - margin - 0.2)))
        lateral.append((-half, half))
    axis_x = draw(st.floats(-1.0, -0.2))
    m = machine_of({"ranges": ranges, "lengths": lengths, "widths": widths}, margin,
                   (-1.5, 2.5), -90.0, e, (axis_x, 0.0), lateral)  # fmt: skip
    pose = np.array([draw(st.floats(lo, hi)) for lo, hi in ranges])
    return m, pose


def kernel_of(machine, scanner=None):
    g = slew_geometry(machine, scanner or machine.scanner)
    beams = make_beams(machine)
    lengths = [j.link.length_m for j in machine.arm.joints]
    k = SlewKernel(make_pieces(machine), beams, lengths, machine.arm.base_m, g)
    return k, g, beams


def brute(machine, g, beams, pose, slack=0.0, **kw):
    lu = np.stack([g.u_lo_m, g.u_hi_m], axis=1)
    return crossing_requirement(machine, beams, pose, lu, g.axis_x_m, g.e_m, g.rmin_m,
                                slack=slack, **kw)  # fmt: skip


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slewing_machines())
def test_a_pose_is_never_below_the_brute_force_and_at_most_the_stated_excess_above(mp):
    machine, pose = mp
    k, g, beams = kernel_of(machine)
    got = k.cell_requirements(pose, np.zeros_like(pose), bounded=False)
    ref, _ = brute(machine, g, beams, pose, n_line=60, n_circle=48, n_s=12)
    seen = ref > 0
    assert (got[seen] >= ref[seen] - 1e-9).all(), "a crossing point beyond the field"
    # above: against the dense brute force over each beam's wedge widened by two beams
    # (the bound's own excess may touch a neighbouring beam); not where the body is thin
    # (no margin, the links' lateral extent within 2 cm): its crossing points lie near a
    # curve that samples miss however dense (unseeded runs found beams seen only at
    # every other sample there)
    thick = machine.fields.margin_m + min(
        hi - lo for lo, hi in (j.link.lateral_m for j in machine.arm.joints)
    )
    on = got > 0
    if thick < 0.02 or not on.any():
        return
    for dense in (1, 2, 4):  # the samples may fall short: then look again, denser
        wide, _ = brute(machine, g, beams, pose, slack=2.0, n_line=120 * dense,
                        n_circle=96 * dense, n_s=24 * dense)  # fmt: skip
        if (wide[on] > 0).all() and (got[on] - wide[on]).max() <= EXCESS_M:
            break
    # (a 0.56 m wide link edge-on by the view's edge was sampled 9 cm short at dense 1)
    assert (wide[on] > 0).all(), "the kernel reaches a beam no crossing point comes near"
    assert (got[on] - wide[on]).max() <= EXCESS_M


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(slewing_machines(), st.floats(0.05, 3.0), st.integers(0, 2**31 - 1))
def test_a_cell_bound_holds_every_pose_of_the_cell(mp, half, seed):
    machine, centre = mp
    k, g, beams = kernel_of(machine)
    halves = np.full_like(centre, half)
    bound = k.cell_requirements(centre, halves, bounded=True)
    rng = np.random.default_rng(seed)
    for q in centre + halves * rng.uniform(-1, 1, (6, len(centre))):
        ref, _ = brute(machine, g, beams, q, n_line=60, n_circle=48, n_s=12)
        seen = ref > 0
        assert (bound[seen] >= ref[seen] - 1e-9).all()


def test_the_plane_at_the_axis_is_the_paper_model_ahead_of_it():
    """e -> 0, body_radius 0, lateral [0, 0] (and no margin: a margin would put the dilated
    body in a plane at the axis): every crossing point is its body point."""
    links = {"ranges": [(10.0, 30.0), (-60.0, -40.0)], "lengths": [2.5, 1.8],
             "widths": [0.5, 0.4]}  # fmt: skip
    m = machine_of(links, 0.0, (-1.5, 2.5), -90.0, 1e-7, (-0.5, 0.0), [(0.0, 0.0)] * 2)
    m = dataclasses.replace(m, slew=dataclasses.replace(m.slew, body_radius_m=0.0))
    k, _, beams = kernel_of(m)
    plain = Kernel(make_pieces(m), beams, [2.5, 1.8], m.arm.base_m)
    for q in ([20.0, -50.0], [10.0, -60.0], [30.0, -40.0]):
        a = k.cell_requirements(np.array(q), np.zeros(2), bounded=False)
        b = plain.cell_requirements(np.array(q), np.zeros(2), bounded=False)
        assert np.array_equal(a > 0, b > 0)
        assert np.abs(a - b).max() <= 1e-5  # sqrt(r^2 - 1e-14): far below a millimetre


def test_a_right_scanner_is_the_mirror_of_a_left_one():
    links = {"ranges": [(10.0, 30.0), (-60.0, -40.0)], "lengths": [2.5, 1.8],
             "widths": [0.5, 0.4]}  # fmt: skip
    left = machine_of(links, 0.2, (-1.5, 2.5), -90.0, 1.2, (-0.5, 0.1),
                      [(-0.3, 0.5), (-0.1, 0.2)])  # fmt: skip
    # mirrored about the axis's w: offset 0.1 - 1.1, lateral extents mirrored
    right = machine_of(links, 0.2, (-1.5, 2.5), -90.0, 0.1 - 1.1, (-0.5, 0.1),
                       [(0.2 - 0.5, 0.2 + 0.3), (0.2 - 0.2, 0.2 + 0.1)])  # fmt: skip
    gl, gr = slew_geometry(left, left.scanner), slew_geometry(right, right.scanner)
    assert (gl.side, gr.side) == ("left", "right")
    assert gl.e_m == pytest.approx(gr.e_m)
    assert np.allclose(gl.u_lo_m, gr.u_lo_m) and np.allclose(gl.u_hi_m, gr.u_hi_m)
    kl, _, _ = kernel_of(left)
    kr, _, _ = kernel_of(right)
    for q in ([20.0, -50.0], [12.0, -41.0]):
        a = kl.cell_requirements(np.array(q), np.array([1.0, 2.0]), bounded=True)
        b = kr.cell_requirements(np.array(q), np.array([1.0, 2.0]), bounded=True)
        assert np.allclose(a, b, atol=1e-9)


def test_the_brute_force_sees_what_a_wrong_kernel_misses():
    """The soundness check can fail: the kernel built for a plane 0.3 m nearer the axis
    (its crossing points farther out) is not what the brute force finds for the real
    plane, and one built 0.3 m farther falls below it."""
    links = {"ranges": [(10.0, 30.0)], "lengths": [3.0], "widths": [0.4]}
    m = machine_of(links, 0.2, (-1.5, 2.5), -90.0, 1.2, (-0.5, 0.0), [(-0.2, 0.2)])
    k, g, beams = kernel_of(m)
    q = np.array([20.0])
    ref, _ = brute(m, g, beams, q, n_line=60, n_circle=48, n_s=12)
    far = SlewGeometry(g.axis_x_m, g.e_m + 0.3, g.rmin_m + 0.3, g.u_lo_m, g.u_hi_m, g.side)
    wrong = SlewKernel(make_pieces(m), beams, [3.0], m.arm.base_m, far)
    got = wrong.cell_requirements(q, np.zeros(1), bounded=False)
    seen = ref > 0
    assert (got[seen] < ref[seen] - 1e-3).any()
    assert math.isfinite(float(k.cell_requirements(q, np.zeros(1), bounded=False).max()))
