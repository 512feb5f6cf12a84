"""What a worker does with one candidate: pure functions of text and plain data.

Workers get the machine file's text and the candidate, never a path (a worker on another
machine could not read it): the machine is checked from the text, the build's stages run
on it in memory, and a full build is returned as its files' bytes. Every evaluation runs
numba on one thread under a per-process lock, so a worker with several threads never
calls the compiled kernels concurrently and the results do not depend on the worker count.
"""

from __future__ import annotations

import contextlib
import functools
import tempfile
import threading
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from fieldc.build import pipeline as build
from fieldc.errors import InputError
from fieldc.machine.values import fmt
from fieldc.mounts.candidates import Candidate, machine_text, scanner_view, searched_scanner
from fieldc.mounts.estimate import Quality, build_quality, estimate
from fieldc.mounts.feasibility import (
    ERROR,
    SIDE,
    Feasibility,
    decide,
    input_reason,
    run_stages,
    start_state,
)

_LOCK = threading.Lock()


@dataclass(frozen=True)
class Outcome:
    """One candidate's result: feasibility always, quality when feasible."""

    candidate: Candidate
    feasibility: Feasibility
    quality: Quality | None = None


@dataclass(frozen=True)
class Built:
    """A full build of a candidate: its output folder's files, its quality, and
    `fieldc verify`'s verdict on it (ok, tightness, the first problem)."""

    candidate: Candidate
    files: dict[str, bytes]
    quality: Quality
    verified: bool
    tightness: float
    problem: str


@contextlib.contextmanager
def _single_thread() -> Iterator[None]:
    """numba on one thread here (numba's setting is per thread), restored after."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _machine(text: str, path: str, candidate: Candidate):
    from fieldc.machine import check_machine_text

    edited = machine_text(text, candidate)
    return check_machine_text(edited, path), edited


@functools.lru_cache(maxsize=4)
def _own_side(text: str, path: str, scanner: str) -> bool:
    """Whether the searched scanner's own plane (in the machine file) is on the left of
    the slew axis."""
    from fieldc.machine import check_machine_text

    machine = check_machine_text(text, path)
    own = machine.all_scanners()[searched_scanner(machine, scanner or None)]
    return float(own.offset_m) > float(machine.slew.axis_m[1])  # type: ignore[arg-type, union-attr]


def _side_switched(text: str, path: str, machine, candidate: Candidate) -> Feasibility | None:
    """A plane moved across the slew axis protects the other direction: not this search's
    scanner (the machine check refuses a plane on the axis itself)."""
    from fieldc.machine.locate import locate_message

    if machine.slew is None or candidate.offset_m is None:
        return None
    left = _own_side(text, path, candidate.scanner)
    if (candidate.offset_m > machine.slew.axis_m[1]) == left:
        return None
    own, other = ("left", "right") if left else ("right", "left")
    k = searched_scanner(machine, candidate.scanner or None)
    key = f"scanners[{k}].offset" if machine.scanners else "scanner.offset"
    message = locate_message(
        machine,
        f"{machine.source_path}: {key}: the scan plane at offset {fmt(candidate.offset_m)} m "
        f"is on the {other} of the slew axis (w {fmt(machine.slew.axis_m[1])} m) and would "
        f"protect slewing to the {other}; the scanner's own plane is on the {own}: search "
        "offsets on its side",
    )
    return Feasibility(SIDE, message)


def evaluate_candidate(text: str, path: str, candidate: Candidate, coarsen: float) -> Outcome:
    """Feasibility and estimated quality of one candidate; never raises for a candidate
    (a failure is its outcome, reason 'error' with the traceback's last line). With a
    `scanners:` list, the searched scanner's view of the machine is checked and estimated
    (fieldc.mounts.candidates.scanner_view), as the build's scanners stage builds it."""
    with _LOCK, _single_thread():
        try:
            try:
                machine, edited = _machine(text, path, candidate)
            except InputError as exc:
                return Outcome(candidate, Feasibility(input_reason(exc), str(exc)))
            switched = _side_switched(text, path, machine, candidate)
            if switched is not None:
                return Outcome(candidate, switched)
            view = scanner_view(machine, candidate.scanner)
            state = run_stages(start_state(view, edited), (build.grid, build.geometry))
            feasibility = decide(state, machine)
            if not feasibility.feasible:
                return Outcome(candidate, feasibility)
            return Outcome(candidate, feasibility, estimate(view, edited, coarsen))
        except Exception as exc:  # a bug: reported as the candidate's outcome
            last = traceback.format_exception_only(exc)[-1].strip()
            return Outcome(candidate, Feasibility(ERROR, f"evaluation raised {last}"))


def _built_state(text: str, path: str, candidate: Candidate) -> build.State:
    """The build's stages but load (the text is checked here) and emit (no folder): with
    a `scanners:` list or slew, its scanners stages (every scanner of the machine)."""
    machine, edited = _machine(text, path, candidate)
    every = build.SCANNERS_STAGES if machine.formats_v2 else build.STAGES
    stages = tuple(s for s in every if s not in (build.load, build.emit))
    return run_stages(start_state(machine, edited), stages)


def _quality(state: build.State, candidate: Candidate) -> Quality:
    """The searched scanner's quality of a full build."""
    return build_quality(state, searched_scanner(state.machine, candidate.scanner or None))


def full_quality(text: str, path: str, candidate: Candidate) -> Quality:
    """The quality of the candidate's full proved build (the estimate's reference)."""
    with _LOCK, _single_thread():
        return _quality(_built_state(text, path, candidate), candidate)


def build_candidate(text: str, path: str, candidate: Candidate, samples: int) -> Built:
    """The full proved build of a candidate through the build's stages, verified by
    `fieldc verify`'s checks in a scratch folder of the worker. Raises the build's
    InputError / CoverageError."""
    from fieldc.build.documents import build_documents
    from fieldc.build.documents_v2 import build_documents_v2
    from fieldc.build.emit import write_folder
    from fieldc.verify import verify_build

    with _LOCK, _single_thread():
        state = _built_state(text, path, candidate)
        v2 = state.machine.formats_v2
        files = build_documents_v2(state) if v2 else build_documents(state)
        with tempfile.TemporaryDirectory(prefix="fieldc-mounts-") as tmp:
            folder = Path(tmp) / "build"
            write_folder(folder, files)
            result = verify_build(folder, samples=samples)
        problem = result.problems[0] if result.problems else ""
        return Built(
            candidate, files, _quality(state, candidate), result.ok, float(result.tightness),
            problem,
        )  # fmt: skip


__all__ = ["Built", "Outcome", "build_candidate", "evaluate_candidate", "full_quality"]
