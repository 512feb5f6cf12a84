"""`fieldc build`: the pipeline from a machine file to an output folder.

The stages run in the order of STAGES (or PAPER_STAGES for `--method paper`); each takes
the build state and returns it with its own results added. Only `load` and `emit` touch
the outside world. Each stage's work is a module of this package, in the order they run:

    load       fieldc.machine (the file), budget (what the grid may cost), memory, preload
    grid       cells, workload (the lookup's cells)
    geometry   fieldc.kernel.geometry (the arm and the beams as arrays), slewing (its kernel)
    cluster    cluster/ (the cells into at most `fields.count` groups)
    envelope   fieldc.kernel.envelope (each group's exact lower bound)
    refine     refine (bounded requirements, cells split to the tolerance)
    fields     fields (whole millimetres, rounded up)
    speeds     slewing (each cell's permitted slew speed, the blind zone)
    selfcheck  selfcheck (the fields against verify's exact evaluator), crossing (slewing)
    emit       documents (the files as bytes), emit (the folder, atomically)
    paper      paper (`--method paper` instead of envelope and refine)

A machine with a `scanners:` list or a `slew:` section (fieldc.fields/2) runs SCANNERS_STAGES:
its `scanners` stage runs SCANNER_STAGES once per scanner, on the machine as that scanner
alone sees it, and documents_v2 writes the /2 files from their results.

commands holds the click command.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fieldc.errors import CoverageError, InputError, Problem
from fieldc.machine import Machine
from fieldc.progress import QUIET, Progress


@dataclass(frozen=True)
class State:
    """What the stages have found so far; a field is None until its stage has run, so
    stage outputs are typed Any here and documented by comment."""

    machine_path: str
    method: str
    out_dir: Path | None
    source_bytes: bytes = b""
    machine: Any = None  # fieldc.machine.Machine
    grid: Any = None  # fieldc.build.cells.Grid
    group: Any = None  # (n_cells,) int64: the field of each lookup cell
    n_groups: int = 0
    kernel: Any = None  # fieldc.kernel.envelope.Kernel
    lower_m: Any = None  # (n_groups, n_beams) float64: exact, sampled poses
    refined: Any = None  # fieldc.build.refine.Refined
    requirements_m: Any = None  # (n_fields, n_beams) float64: bounded
    distances_mm: Any = None  # (n_fields, n_beams) int64
    fallback: int | None = None  # index of the field reserved for outside poses
    near_m: float = math.inf  # closest approach of the arm to the scanner (sampled)
    near_pose: Any = None  # (n_joints,) degrees
    slew_geometry: Any = None  # the slewing kernel's geometry of this scanner (slew only)
    speeds_dps: Any = None  # (n_cells,) float64: each cell's permitted slew speed (slew only)
    blind_links: tuple[str, ...] = ()  # links that enter the blind zone (slew only)
    scanners: tuple = ()  # /2: each scanner's finished State, in file order
    warnings: tuple[str, ...] = ()
    files: dict = field(default_factory=dict)


def describe_pose(machine: Machine, angles_deg) -> str:
    return ", ".join(
        f"{j.name} {a:.6g} deg" for j, a in zip(machine.arm.joints, angles_deg, strict=True)
    )


# ---- the stages -------------------------------------------------------------------


def load(state: State, progress: Progress) -> State:
    from fieldc.build.memory import keep_freed_memory
    from fieldc.machine import load_machine

    keep_freed_memory()  # the stages' temporaries reuse freed memory (fieldc.build.memory)

    machine = load_machine(state.machine_path)
    data = Path(state.machine_path).read_bytes()
    from fieldc.build.preload import start as preload

    preload()  # k-means and emit's matplotlib, imported while the numeric stages run
    return dataclasses.replace(state, machine=machine, source_bytes=data)


def grid(state: State, progress: Progress) -> State:
    """The lookup grid, after the memory the build will need is known to fit."""
    from fieldc.build.budget import check_budget
    from fieldc.build.cells import cells_per_joint, make_grid

    arm = state.machine.arm
    counts = tuple(cells_per_joint(j.min_deg, j.max_deg, j.step_deg) for j in arm.joints)
    for scanner in state.machine.all_scanners():  # the scanners are built one after another
        check_budget(dataclasses.replace(state.machine, scanner=scanner, scanners=()), counts)
    return dataclasses.replace(state, grid=make_grid(arm))


def geometry(state: State, progress: Progress) -> State:
    """The arm's pieces and the scanner's beams, bound into the kernel: the envelope kernel
    (the paper's model: the arm's side view in the scan plane), or with slew the slewing
    kernel (the crossing points of the dilated 3-D body). The one place a kernel is made."""
    from fieldc.kernel.envelope import Kernel
    from fieldc.kernel.geometry import make_beams, make_pieces

    m = state.machine
    parts = (
        make_pieces(m),
        make_beams(m),
        np.array([j.link.length_m for j in m.arm.joints]),
        m.arm.base_m,
    )
    if m.slew is None:
        return dataclasses.replace(state, kernel=Kernel(*parts))
    from fieldc.build.slewing import SlewKernel, slew_geometry

    geo = slew_geometry(m, m.scanner)
    return dataclasses.replace(state, kernel=SlewKernel(*parts, geo), slew_geometry=geo)


def cluster(state: State, progress: Progress) -> State:
    from fieldc.build.cluster import group_cells, method_of

    m = state.machine
    count = m.fields.count - (1 if m.outside == "fallback" else 0)
    how = method_of(m, state.method)
    with progress.stage("cluster", total=1.0) as advance:
        group = group_cells(m, state.grid.centres_deg, count, state.kernel, advance, how)
    return dataclasses.replace(state, group=group, n_groups=int(group.max()) + 1)


def envelope(state: State, progress: Progress) -> State:
    """Exact requirements at the cell centres: the fields' lower bounds; physical checks."""
    from fieldc.build.refine import fov_error
    from fieldc.kernel.envelope import FOV_OUT, NONE

    m = state.machine
    kernel = state.kernel
    centres = state.grid.centres_deg
    with progress.stage("envelope") as advance:
        floor = np.full((state.n_groups, kernel.beams.n), NONE)  # gated: maxima only
        lower, status, near, _ = kernel.exact(centres, state.group, state.n_groups, floor)
        advance(1)
    out = np.flatnonzero(status & FOV_OUT)
    if len(out):
        raise fov_error(
            centres[out], status[out], lambda p: describe_pose(m, p), f"{m.source_path}: "
        )
    k = int(np.argmin(near))
    return dataclasses.replace(state, lower_m=lower, near_m=float(near[k]), near_pose=centres[k])


def refine(state: State, progress: Progress) -> State:
    from fieldc.build.cells import proved_halves
    from fieldc.build.refine import refine as run

    m = state.machine
    # the fields switch within latency; with slew the controller keeps a cell's speed for
    # the window as well: the arm may be that far outside the cell meanwhile
    halves = proved_halves(m, state.grid.halves_deg)
    with progress.stage("refine") as advance:
        refined = run(
            state.kernel,
            state.grid.centres_deg,
            halves,
            state.group,
            state.n_groups,
            m.fields.tolerance_m,
            state.lower_m,
            lambda p: describe_pose(m, p),
            advance,
        )
    return dataclasses.replace(state, refined=refined, requirements_m=refined.fields_m)


def paper(state: State, progress: Progress) -> State:
    """The paper's section 4 in place of envelope + refine: sampled poses, single rays,
    bare centre lines, the margin added along the ray. Proves nothing."""
    from fieldc.build.paper import paper_requirements

    with progress.stage("paper rays") as advance:
        req = paper_requirements(state.machine, state.grid.centres_deg, state.group, state.n_groups)
        advance(1)
    req = np.where(req > 0, req, -1.0)
    return dataclasses.replace(state, requirements_m=req, lower_m=req)


def fields(state: State, progress: Progress) -> State:
    from fieldc.build.fields import to_distances_mm

    m = state.machine
    error = 0.0 if state.method == "paper" else m.fields.measurement_error_m
    req = state.requirements_m
    fallback = None
    if m.outside == "fallback":
        # the per-beam maximum of all fields covers every cell of the box
        req = np.vstack([req, req.max(axis=0, keepdims=True)])
        fallback = len(req) - 1
    mm = to_distances_mm(req, error)
    if (mm > m.scanner.model.field_range_m * 1000.0).any():
        from fieldc.build.fields import range_error

        raise range_error(m, mm, state.kernel, state.grid.centres_deg, state.group, describe_pose)
    warnings = list(state.warnings)
    rmin = m.scanner.model.range_min_m
    if state.near_m < rmin:
        warnings.append(
            f"the arm comes within {state.near_m:.3f} m of the scanner (at "
            f"{describe_pose(m, state.near_pose)}), closer than the {m.scanner.model.name}'s "
            f"minimum range of {rmin:g} m: objects there may not be measured reliably"
        )
    return dataclasses.replace(state, distances_mm=mm, fallback=fallback, warnings=tuple(warnings))


def speeds(state: State, progress: Progress) -> State:
    """With slew: each cell's permitted slew speed and the links in the blind zone."""
    m = state.machine
    if m.slew is None:
        return state
    from fieldc.build.cells import proved_halves
    from fieldc.build.slewing import blind_links, blind_zone, speed_table

    geo = state.slew_geometry
    with progress.stage("slew speeds") as advance:
        table = speed_table(
            m, geo, state.grid.centres_deg, state.grid.halves_deg, state.grid.counts
        )
        # anywhere in the cell, as widened for the fields (verify samples the cells)
        blind = blind_links(m, geo, state.grid.centres_deg, proved_halves(m, state.grid.halves_deg))
        advance(1)
    links, warning = blind_zone(
        m, blind, state.grid.centres_deg, float(geo.rmin_m), lambda p: describe_pose(m, p)
    )
    warnings = state.warnings + ((warning,) if warning else ())
    return dataclasses.replace(state, speeds_dps=table, blind_links=links, warnings=warnings)


def selfcheck(state: State, progress: Progress) -> State:
    """Sampled poses against the final fields by verify's independent evaluator (with
    slew: fieldc.build.crossing's crossing points), before anything is certified: a
    build never claims what its own model got wrong."""
    from fieldc.build.selfcheck import self_check

    m = state.machine
    if m.slew is not None:
        from fieldc.build.crossing import check_crossings, sides_of

        with progress.stage("self-check") as advance:
            check_crossings(
                m,
                sides_of(m, m.scanner),
                state.grid.centres_deg,
                state.grid.halves_deg,
                state.group,
                state.distances_mm,
                lambda p: describe_pose(m, p),
                m.scanner.name,
            )
            advance(1)
        return state
    with progress.stage("self-check") as advance:
        self_check(
            m,
            state.grid.centres_deg,
            state.grid.halves_deg,
            state.group,
            state.distances_mm,
            lambda p: describe_pose(m, p),
        )
        advance(1)
    return state


def emit(state: State, progress: Progress) -> State:
    from fieldc.build.documents import build_documents
    from fieldc.build.documents_v2 import build_documents_v2
    from fieldc.build.emit import write_folder

    files = build_documents_v2(state) if state.machine.formats_v2 else build_documents(state)
    target = state.out_dir or Path("out") / state.machine.name
    write_folder(target, files)
    return dataclasses.replace(state, files=files, out_dir=Path(target))


def scanners(state: State, progress: Progress) -> State:
    """/2: SCANNER_STAGES for each scanner, on the machine as that scanner alone sees it
    (dataclasses.replace(machine, scanner=s, scanners=())); their results in `scanners`."""
    m = state.machine
    done: list[State] = []
    for k, scanner in enumerate(m.all_scanners()):
        view = dataclasses.replace(m, scanner=scanner, scanners=())
        twin = _mirror_twin(view, done)
        if twin is not None:  # the same numbers in, the same results out
            label = f"scanner {scanner.name}: the mirror of {twin.machine.scanner.name}"
            with progress.stage(label, 1.0) as advance:
                geo = _slew_geometry(view)
                done.append(dataclasses.replace(twin, machine=view, slew_geometry=geo))
                advance(1.0)
            continue
        sub = dataclasses.replace(state, machine=view, warnings=())
        for stage in SCANNER_STAGES:
            try:
                sub = stage(sub, progress)
            except InputError as exc:
                raise _for_scanner_input(exc, m, k) from None
            except CoverageError as exc:
                raise _for_scanner(exc, m, k) from None
        done.append(sub)
    warnings = list(state.warnings)
    for sub in done:
        named = sub.machine.scanner.name
        warnings += [f"scanner '{named}': {w}" if named else w for w in sub.warnings]
    return dataclasses.replace(state, scanners=tuple(done), warnings=tuple(warnings))


def _slew_geometry(view: Machine):
    from fieldc.build.slewing import slew_geometry

    return slew_geometry(view, view.scanner)


def _mirror_twin(view: Machine, done: list[State]) -> State | None:
    """An earlier scanner's finished state whose stages computed from exactly the numbers
    this scanner's would: the same scanner but for its name and offset, and the same
    slewing geometry but for its side (the plane's distance from the axis, the protected
    radius and every link's lateral interval, measured away from the axis towards the
    plane; SCANNER_STAGES see the side through nothing else). A scanner on the other side
    of a symmetric arm is one."""
    if view.slew is None:
        return None
    mine = _slew_geometry(view)
    bare = dataclasses.replace(view.scanner, name="", offset_m=0.0)
    for sub in done:
        theirs = sub.slew_geometry
        if (
            dataclasses.replace(sub.machine.scanner, name="", offset_m=0.0) == bare
            and (theirs.axis_x_m, theirs.e_m, theirs.rmin_m)
            == (mine.axis_x_m, mine.e_m, mine.rmin_m)
            and np.array_equal(theirs.u_lo_m, mine.u_lo_m)
            and np.array_equal(theirs.u_hi_m, mine.u_hi_m)
        ):
            return sub
    return None


def _for_scanner_input(exc: InputError, machine: Machine, k: int) -> InputError:
    """A per-scanner stage's "path: scanner.key: ..." as "path: scanners[k].key: ..."
    when the file has a scanners: list, so that it is located at that scanner's key."""
    if not machine.scanners:
        return exc
    prefix = f"{machine.source_path}: " if machine.source_path else ""
    renamed: list[Problem | str] = []
    for p in exc.problems:
        if isinstance(p, str):
            body = p[len(prefix) :] if prefix and p.startswith(prefix) else p
            if body.startswith("scanner."):
                p = f"{prefix}scanners[{k}].{body[len('scanner.') :]}"
        renamed.append(p)
    return InputError(renamed)  # type: ignore[arg-type]


def _for_scanner(exc: CoverageError, machine: Machine, k: int) -> CoverageError:
    name = machine.all_scanners()[k].name
    text = str(exc)
    if not name or f"'{name}'" in text:
        return exc
    prefix = f"{machine.source_path}: "
    if machine.source_path and text.startswith(prefix):
        return CoverageError(f"{prefix}scanner '{name}': {text[len(prefix) :]}")
    return CoverageError(f"scanner '{name}': {text}")


STAGES = (load, grid, geometry, cluster, envelope, refine, fields, selfcheck, emit)
PAPER_STAGES = (load, grid, geometry, cluster, paper, fields, emit)
# fieldc.fields/2 (a scanners: list, or slew): the stages of STAGES from geometry to
# selfcheck, and speeds, run per scanner by `scanners`
SCANNER_STAGES = (geometry, cluster, envelope, refine, fields, speeds, selfcheck)
SCANNERS_STAGES = (load, grid, scanners, emit)


@dataclass(frozen=True)
class Summary:
    machine: str
    out_dir: str
    method: str
    fields: int
    beams_in_use: int
    beams: int
    largest_mm: int
    tolerance_m: float
    tolerance_reached_m: float | None
    cells: int
    leaves: int
    seconds: float
    warnings: tuple[str, ...]
    selection: str = ""  # how the fields are selected, e.g. "inputs (8 static inputs)"
    # /2: one dict per scanner (summarise_v2); () for /1, whose summary leaves it out
    scanners: tuple = ()

    def text(self) -> str:
        if self.scanners:
            return self._text_v2()
        tol = (
            f"tolerance reached {1000 * self.tolerance_reached_m:.1f} mm "
            f"(asked {1000 * self.tolerance_m:.0f} mm)"
            if self.tolerance_reached_m is not None
            else "no tolerance (the paper's method proves nothing)"
        )
        return (
            f"fieldc: built {self.machine} -> {self.out_dir} ({self.method})\n"
            f"  {self.fields} fields over {self.cells} cells ({self.leaves} proved sub-cells)\n"
            f"  beams in use {self.beams_in_use} of {self.beams}, largest distance "
            f"{self.largest_mm / 1000:.3f} m\n"
            f"  {tol}\n"
            + (f"  selection {self.selection}\n" if self.selection else "")
            + f"  {self.seconds:.1f} s"
        )

    def _text_v2(self) -> str:
        lines = [
            f"fieldc: built {self.machine} -> {self.out_dir} ({self.method}, "
            f"{'slewing' if any(s['side'] for s in self.scanners) else 'paper'} model)",
            f"  {len(self.scanners)} scanner{'s' if len(self.scanners) > 1 else ''}, "
            f"{self.cells} cells ({self.leaves} proved sub-cells)",
        ]
        for s in self.scanners:
            side = f", {s['side']} side, offset {s['offset_m']:g} m" if s["side"] else ""
            lines.append(
                f"  scanner {s['name'] or '(one)'} ({s['model']}{side}): {s['fields']} fields, "
                f"beams in use {s['beams_in_use']} of {s['beams']}, largest distance "
                f"{s['largest_mm'] / 1000:.3f} m, tolerance reached "
                f"{1000 * s['tolerance_reached_m']:.1f} mm, selection {s['selection']}"
            )
            speed = s["slew_speed"]
            if speed is not None:
                lines.append(
                    f"    slew speed: slowest {speed['slowest_dps']:g} deg/s, median "
                    f"{speed['median_dps']:g} deg/s, max_speed permitted in "
                    f"{100 * speed['share_at_max']:.1f} % of cells; protected radius "
                    f"{speed['protected_radius_m']:.3f} m"
                )
        lines.append(f"  tolerance asked {1000 * self.tolerance_m:.0f} mm; {self.seconds:.1f} s")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        out = dataclasses.asdict(self)
        if not self.scanners:
            del out["scanners"]
        return out


def build_machine_file(
    machine_path: str,
    out_dir: str | None = None,
    *,
    method: str = "fieldc",
    progress: Progress = QUIET,
) -> Summary:
    start = time.monotonic()
    state = State(
        machine_path=str(machine_path),
        method=method,
        out_dir=Path(out_dir) if out_dir else None,
    )
    stages: tuple[Callable[[State, Progress], State], ...] = (
        PAPER_STAGES if method == "paper" else STAGES
    )
    k = 0
    while k < len(stages):
        try:
            state = stages[k](state, progress)
        except InputError as exc:
            if state.machine is None:
                raise
            raise located(exc, state.machine) from None
        if stages[k] is load and state.machine.formats_v2:
            if method == "paper":
                raise InputError(
                    f"{state.machine_path}: --method paper compares one scanner in the arm's "
                    "plane with the paper; this machine has a scanners list or a slew section "
                    "(fieldc.fields/2): build it without --method paper"
                )
            stages = SCANNERS_STAGES
        k += 1
    if state.scanners:
        return summarise_v2(state, time.monotonic() - start)
    return summarise(state, time.monotonic() - start)


def located(exc: InputError, machine: Machine) -> InputError:
    """A later stage's problem "key.path: ..." with the key's file:line:col."""
    from fieldc.machine.locate import locate_message

    problems: list[Problem | str] = [
        locate_message(machine, p) if isinstance(p, str) else p for p in exc.problems
    ]
    return InputError(problems)  # type: ignore[arg-type]


def summarise(state: State, seconds: float) -> Summary:
    mm = state.distances_mm
    refined = state.refined
    return Summary(
        machine=state.machine.name,
        out_dir=str(state.out_dir),
        method=state.method,
        fields=int(mm.shape[0]),
        beams_in_use=int((mm > 0).any(axis=0).sum()),
        beams=int(mm.shape[1]),
        largest_mm=int(mm.max()),
        tolerance_m=state.machine.fields.tolerance_m,
        tolerance_reached_m=None if refined is None else refined.tolerance_reached_m,
        cells=state.grid.n_cells,
        leaves=int(refined.leaves.sum()) if refined is not None else state.grid.n_cells,
        seconds=seconds,
        warnings=state.warnings,
        selection=_selection_text(state.machine.scanner),
    )


def summarise_v2(state: State, seconds: float) -> Summary:
    """/2: the totals over the scanners, and each scanner's own line."""
    from fieldc.build.slewing import speed_summary

    per = []
    for sub in state.scanners:
        mm, sc, refined = sub.distances_mm, sub.machine.scanner, sub.refined
        slew = sub.machine.slew
        speed = None
        if slew is not None:
            radius = float(sub.slew_geometry.rmin_m)
            speed = speed_summary(sub.speeds_dps, slew.max_speed_deg_s, radius).as_dict()
        per.append(
            {
                "name": sc.name,
                "model": sc.model.name,
                "side": None if slew is None else str(sub.slew_geometry.side),
                "offset_m": sc.offset_m,
                "fields": int(mm.shape[0]),
                "beams_in_use": int((mm > 0).any(axis=0).sum()),
                "beams": int(mm.shape[1]),
                "largest_mm": int(mm.max()),
                "tolerance_reached_m": refined.tolerance_reached_m,
                "leaves": int(refined.leaves.sum()),
                "selection": _selection_text(sc),
                "slew_speed": speed,
                "blind_zone": list(sub.blind_links),
            }
        )
    return Summary(
        machine=state.machine.name,
        out_dir=str(state.out_dir),
        method=state.method,
        fields=sum(p["fields"] for p in per),
        beams_in_use=sum(p["beams_in_use"] for p in per),
        beams=sum(p["beams"] for p in per),
        largest_mm=max(p["largest_mm"] for p in per),
        tolerance_m=state.machine.fields.tolerance_m,
        tolerance_reached_m=max(p["tolerance_reached_m"] for p in per),
        cells=state.grid.n_cells,
        leaves=sum(p["leaves"] for p in per),
        seconds=seconds,
        warnings=state.warnings,
        selection=", ".join(p["selection"] for p in per),
        scanners=tuple(per),
    )


def _selection_text(scanner) -> str:
    """The selection mode, and for `inputs` how many inputs it takes."""
    if scanner.selection != "inputs":
        return scanner.selection
    from fieldc.runtime.activation import input_count

    n = input_count(scanner.model)
    coding = ", 4 of 8 on per zone set" if scanner.model.input_coding == "4of8" else ""
    return f"inputs ({n} static inputs{coding})"
