"""The passes' floor (Kernel.exact and Kernel.bounded with `floor`, the slewing kernel's
likewise) changes no result that refinement keeps.

With a floor a pass leaves out pieces (and, bounded, beams) whose far bound stays below
what the result already holds: the exact pass's group maxima with the floor, the bounded
pass below min(floor - KEEP_SLACK_M, lower + tol). Here every pass with a floor is held
to the same pass without one, computed in full, bit for bit where the contract says so;
and refinement with its floors to refinement with every piece computed, on a real build.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_kernel_memo import PASS_RUNS, runs_of_cells
from test_kernel_recorded import setups

from fieldc.build.cells import proved_halves
from fieldc.build.pipeline import State, cluster, envelope, geometry, grid, load
from fieldc.build.refine import refine
from fieldc.kernel.envelope import KEEP_SLACK_M, NONE
from fieldc.kernel.geometry import make_beams, make_pieces
from fieldc.kernel.slew import SlewKernel, slew_geometry
from fieldc.machine import load_machine
from fieldc.progress import QUIET

ROOT = Path(__file__).resolve().parents[2]
SLEW_RUNS = 150  # runs of cells for the slewing kernel (each cell costs more)


def floors(lower: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Floors to try: nothing known, the lower bound itself, just below it (where a
    piece left out by mistake would show), and a mix of beams below, at and far above it
    (above lower + tol the bounded pass must not leave out what would reject a cell)."""
    rng = np.random.default_rng(seed)
    near = lower - np.exp(rng.uniform(np.log(1e-5), np.log(0.1), lower.shape))
    mix = np.where(
        rng.random(lower.shape) < 0.5, lower, lower + rng.uniform(-1.0, 3.0, lower.shape)
    )
    return {"none": np.full_like(lower, NONE), "lower": lower.copy(), "near": near, "mix": mix}


def slewing_setup():
    """thor-slewing's kernel (the crossing points) and joint ranges."""
    m = load_machine(ROOT / "machines" / "thor-slewing.yaml")
    lengths = [j.link.length_m for j in m.arm.joints]
    geo = slew_geometry(m, m.scanner)
    kernel = SlewKernel(make_pieces(m), make_beams(m), lengths, m.arm.base_m, geo)
    return "thor-slewing", kernel, np.array([(j.min_deg, j.max_deg) for j in m.arm.joints])


@pytest.mark.parametrize("which", range(5))
def test_a_floor_changes_no_maximum_and_no_decision(which):
    name, kernel, ranges = setups()[which] if which < 4 else slewing_setup()
    c, h, group = runs_of_cells(ranges, 300 + which, PASS_RUNS if which < 4 else SLEW_RUNS)
    cd, hd = np.degrees(c), np.degrees(h)
    plain = kernel.exact(cd, group, 3)
    lower = plain[0]
    left_out = 0
    for tag, floor in floors(lower, which).items():
        gated = kernel.exact(cd, group, 3, floor)
        np.testing.assert_array_equal(gated[0], np.maximum(plain[0], floor), err_msg=tag)
        np.testing.assert_array_equal(gated[1], plain[1], err_msg=tag)  # status
        np.testing.assert_array_equal(gated[2], plain[2], err_msg=tag)  # near
        for tol, accept in ((0.02, False), (0.0, False), (0.02, True)):
            full = kernel.bounded(cd, hd, group, lower, tol, accept)
            part = kernel.bounded(cd, hd, group, lower, tol, accept, floor)
            for a, b in zip(full[1:], part[1:], strict=True):  # reject, split, status
                np.testing.assert_array_equal(a, b, err_msg=f"{name} {tag} {tol} {accept}")
            keep = floor - KEEP_SLACK_M
            if not accept:
                keep = np.minimum(keep, lower + tol)
            differ = full[0] != part[0]
            assert not (differ & (full[0] >= keep)).any(), (name, tag, tol, accept)
            assert (part[0] <= full[0]).all()
            left_out += int(differ.sum())
    if name.startswith("thor"):  # the floors do leave something out (else this proves nothing)
        assert left_out > 0


@pytest.fixture(scope="module")
def thor_coarse(tmp_path_factory):
    """thor's arm on a coarse grid (every step x4), up to refinement."""
    import yaml

    doc = yaml.safe_load((ROOT / "machines" / "thor.yaml").read_text())
    for joint in doc["arm"]["joints"]:
        joint["step"] = 4 * joint["step"]
    path = tmp_path_factory.mktemp("coarse") / "thor-coarse.yaml"
    path.write_text(yaml.safe_dump(doc))
    state = State(machine_path=str(path), method="fieldc", out_dir=None)
    for stage in (load, grid, geometry, cluster, envelope):
        state = stage(state, QUIET)
    return state


class Unfloored:
    """A kernel whose passes drop the floor: every piece computed."""

    def __init__(self, kernel):
        self.kernel = kernel

    def exact(self, centres, group, n_groups, floor=None):
        res = self.kernel.exact(centres, group, n_groups)
        return (res[0] if floor is None else np.maximum(res[0], floor), *res[1:])

    def bounded(self, centres, halves, group, lower, tol, accept_all=False, floor=None):
        return self.kernel.bounded(centres, halves, group, lower, tol, accept_all)


def test_refinement_with_floors_is_refinement_in_full(thor_coarse):
    s = thor_coarse
    halves = proved_halves(s.machine, s.grid.halves_deg)

    def run(kernel):
        return refine(kernel, s.grid.centres_deg, halves, s.group, s.n_groups,
                      s.machine.fields.tolerance_m, s.lower_m, str)  # fmt: skip

    fast, full = run(s.kernel), run(Unfloored(s.kernel))
    for f in dataclasses.fields(fast):
        np.testing.assert_array_equal(getattr(fast, f.name), getattr(full, f.name), f.name)
    assert fast.rounds > 2 and fast.leaves.sum() > len(s.grid.centres_deg)
    # the envelope stage's gated pass: the same lower bound as the full one
    full_lower = s.kernel.exact(s.grid.centres_deg, s.group, s.n_groups)[0]
    np.testing.assert_array_equal(s.lower_m, full_lower)
