"""Whether `fieldc build` would accept a candidate, with its reason and deciding pose.

The build refuses a mount when the arm leaves the field of view, the dilated arm reaches
the scanner (both at an exact pose: the envelope stage's cell centres, or the corners and
halves of the cells the refine stage splits), or a field needs a distance beyond the
model's range (the fields stage). Poses inside the minimum range are flagged, not refused.

Deciding that without the whole build, and exactly as the build would:

1. the exact requirements of every lookup cell's centre (what the envelope stage
   computes; its status does not depend on the groups). A centre outside the field of
   view fails the build there, with the message the envelope stage gives;
2. the bounded requirements of every whole cell, widened for switching as the refine
   stage widens them. When no cell's bound leaves the view or contains the scanner, no
   pose of any cell can (the bound holds for the closed box): refine's exact checks pass;
3. then the range: the build's fields lie between the centres' exact requirement (their
   lower bounds) and the cells' bound plus the tolerance (refine stops within it). Above
   the range at the first: refused; within it at the second: accepted.

Where 2 or 3 cannot decide, the build's own stages (cluster, envelope, refine, fields)
decide, so the answer is the build's in every case.

With slew (docs/slewing.md) the same steps run on the searched scanner's slewing kernel
(the build's geometry stage makes it), the cells widened by latency + slew.window as the
build's refine widens them. A scan plane that the dilated arm reaches, or that holds the
slew axis, is refused by the machine check (reasons plane and side); a plane moved to the
other side of the axis would protect the other slew direction (side).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from fieldc.build import pipeline as build
from fieldc.build.cells import proved_halves
from fieldc.build.fields import to_distances_mm
from fieldc.build.refine import fov_error
from fieldc.errors import CoverageError, InputError
from fieldc.kernel.envelope import FOV_OUT, NONE
from fieldc.progress import QUIET

FEASIBLE = "ok"
FOV = "fov"  # the arm leaves the field of view
SCANNER = "scanner"  # the dilated arm reaches the scanner
RANGE = "range"  # a distance beyond the model's range
NOT_PROVED = "not-proved"  # refine reached its depth limit
INPUT = "input"  # the candidate is not a valid machine (e.g. a resolution the model lacks)
ERROR = "error"  # the evaluation raised: a bug, or a worker lost
PLANE = "plane"  # slew: the dilated arm reaches the scan plane
SIDE = "side"  # slew: the plane holds the slew axis, or is on the other side of it
REASONS = (FEASIBLE, FOV, SCANNER, RANGE, NOT_PROVED, INPUT, ERROR, PLANE, SIDE)


@dataclass(frozen=True)
class Feasibility:
    """reason: one of REASONS; message: the build's message (or ours for the range);
    pose: the deciding pose as the build names it ("" when feasible and not flagged);
    near_m: the arm's closest approach to the scanner at the cell centres; flagged: it
    comes inside the model's minimum range there (a warning of the build, not a refusal);
    by_build: the build's stages had to decide."""

    reason: str
    message: str = ""
    pose: str = ""
    near_m: float = float("inf")
    flagged: bool = False
    by_build: bool = False

    @property
    def feasible(self) -> bool:
        return self.reason == FEASIBLE


def classify(exc: Exception) -> str:
    """The reason of a build's refusal, from its error."""
    if isinstance(exc, CoverageError):
        return NOT_PROVED
    text = str(exc)
    if "reaches the scanner" in text:
        return SCANNER
    if "field of view" in text:
        return FOV
    if "range of" in text:
        return RANGE
    return INPUT


def input_reason(exc: InputError) -> str:
    """The reason of the machine check's refusal of a candidate: plane or side (the scan
    plane's offset, docs/slewing.md), else input."""
    text = str(exc)
    if "reaches the scan plane" in text:
        return PLANE
    if "holds the slew axis" in text:
        return SIDE
    return INPUT


def decide(state: build.State, whole=None) -> Feasibility:
    """state: after the build's grid and geometry stages. The message is located as
    `fieldc build` locates it (file:line:col of the key it names). whole: the machine
    with its `scanners:` list when state.machine is one scanner's view of it: the
    message's scanner.KEY is then that scanner's scanners[k].KEY, as the build says."""
    from dataclasses import replace

    from fieldc.machine.locate import locate_message

    found = _decide(state)
    if not found.message:
        return found
    message, machine = found.message, state.machine
    if whole is not None and whole.scanners:
        k = whole.scanners.index(state.machine.scanner)
        prefix = f"{whole.source_path}: " if whole.source_path else ""
        body = message[len(prefix) :] if prefix and message.startswith(prefix) else message
        if body.startswith("scanner."):
            message = f"{prefix}scanners[{k}].{body[len('scanner.') :]}"
        machine = whole
    return replace(found, message=locate_message(machine, message))


def _decide(state: build.State) -> Feasibility:
    m = state.machine
    kernel = state.kernel
    centres = state.grid.centres_deg
    zeros = np.zeros(len(centres), dtype=np.int64)

    def pose(p) -> str:
        return build.describe_pose(m, p)

    exact, status, near, _ = kernel.exact(centres, zeros, 1)
    k = int(np.argmin(near))
    near_m = float(near[k])
    flagged = near_m < m.scanner.model.range_min_m
    where = pose(centres[k]) if flagged else ""
    out = np.flatnonzero(status & FOV_OUT)
    if len(out):
        err = fov_error(centres[out], status[out], pose, f"{m.source_path}: ")
        return Feasibility(classify(err), str(err), pose(centres[out[0]]), near_m, flagged)

    halves = proved_halves(m, state.grid.halves_deg)
    # lower = +inf: no cell is rejected for its size, and every piece whose capsule stays
    # in view skips the hull (its status cannot change by it); the capsule's larger bound
    # is still a bound
    never = np.full_like(exact, np.inf)
    bound, _, split, bstatus = kernel.bounded(centres, halves, zeros, never, 0.0, False)
    bad = np.flatnonzero(bstatus)
    if len(bad):
        refused, more = _refine_bad(state, centres[bad], halves[bad], split[bad], near_m, flagged)
        if refused is not None:
            return refused
        if more is None:
            return by_build(state, near_m, flagged, where)
        bound = np.maximum(bound, more)

    limit_mm = m.scanner.model.range_max_m * 1000.0
    error = m.fields.measurement_error_m
    low_mm = to_distances_mm(exact, error)[0]
    if (low_mm > limit_mm).any():
        i = int(np.argmax(low_mm))
        far = kernel.exact_cells(centres)[:, i]
        at = pose(centres[int(np.argmax(far))])
        return Feasibility(
            RANGE,
            f"{m.source_path}: scanner.model: the pose {at} needs {low_mm[i] / 1000:.3f} m on "
            f"beam {i}, beyond the {m.scanner.model.name}'s range of "
            f"{m.scanner.model.range_max_m:g} m: move the scanner closer to the arm",
            at,
            near_m,
            flagged,
        )
    high = np.where(bound > NONE, bound + m.fields.tolerance_m, NONE)
    if (to_distances_mm(high, error) > limit_mm).any():
        return by_build(state, near_m, flagged, where)
    return Feasibility(FEASIBLE, "", where, near_m, flagged)


def _refine_bad(state, c, h, split, near_m: float, flagged: bool):
    """Refine's rounds on the cells whose bound leaves the view or holds the scanner, and
    on their halves while they do: the build rejects them whatever the groups (their
    status alone rejects them and picks the joint to split), checks the exact poses of
    their corners, then of their halves, and refuses the first poses out of view with
    this message. The other cells it splits (by the tolerance) have bounds in view: they
    add no such pose. Returns (the refusal, None) or (None, the bound of the clean
    descendants: (1, n_beams) metres), or (None, None) at refine's depth limit (the
    build decides)."""
    from fieldc.build.refine import MAX_DEPTH, _corners, _split

    m = state.machine
    kernel = state.kernel

    def pose(p) -> str:
        return build.describe_pose(m, p)

    bound = np.full((1, kernel.beams.n), NONE)
    depth = 0
    while True:
        corners = _corners(c, h)
        c, h, _ = _split(c, h, np.zeros(len(c), dtype=np.int64), split)
        for poses in (corners, c):
            _, status, _, _ = kernel.exact(poses, np.zeros(len(poses), dtype=np.int64), 1)
            out = np.flatnonzero(status & FOV_OUT)
            if len(out):
                err = fov_error(poses[out], status[out], pose)
                return Feasibility(classify(err), str(err), pose(poses[out[0]]), near_m,
                                   flagged), None  # fmt: skip
        depth += 1
        last = depth >= MAX_DEPTH
        zeros = np.zeros(len(c), dtype=np.int64)
        never = np.full((1, kernel.beams.n), np.inf)
        part, _, split, status = kernel.bounded(c, h, zeros, never, 0.0, last)
        np.maximum(bound, part, out=bound)
        bad = np.flatnonzero(status)
        if not len(bad):
            return None, bound
        if last:
            return None, None
        c, h, split = c[bad], h[bad], split[bad]


def by_build(state: build.State, near_m: float, flagged: bool, where: str) -> Feasibility:
    """The build's own stages decide (cluster, envelope, refine, fields)."""
    try:
        state = run_stages(state, (build.cluster, build.envelope, build.refine))
        run_stages(state, (build.fields,))
    except (InputError, CoverageError) as exc:
        reason, text = classify(exc), str(exc)
        if reason == RANGE:
            # the fields stage names a field and beam: name the pose reaching farthest there
            beam = int(np.argmax(state.requirements_m.max(axis=0)))
            centres = state.grid.centres_deg
            at = build.describe_pose(state.machine, centres[int(np.argmax(
                state.kernel.exact_cells(centres)[:, beam]))])  # fmt: skip
            return Feasibility(reason, f"{text} (farthest on beam {beam} at {at})", at,
                               near_m, flagged, True)  # fmt: skip
        at = text.split(" at ", 1)[1].split(":", 1)[0].split(";", 1)[0] if " at " in text else ""
        return Feasibility(reason, text, at, near_m, flagged, True)
    return Feasibility(FEASIBLE, "", where, near_m, flagged, True)


def run_stages(state: build.State, stages) -> build.State:
    for stage in stages:
        state = stage(state, QUIET)
    return state


def start_state(machine, text: str, method: str = "fieldc") -> build.State:
    """A build state as the load stage leaves it, from a checked machine and its text
    (no file: workers get the machine as text)."""
    state = build.State(machine_path=machine.source_path, method=method, out_dir=None)
    return dataclasses.replace(state, machine=machine, source_bytes=text.encode())
