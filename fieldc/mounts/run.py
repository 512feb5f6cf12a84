"""`fieldc mounts`: the search from the machine file to its output folder.

load the machine and the search space (with a `scanners:` list: the scanner it moves,
the first unless `mounts.scanner` names another) -> candidates (plus the current mount when the
search lacks it) -> every candidate's feasibility and estimate on the engine -> ranking
-> full proved and verified builds of the best N (and of the current mount) on the
engine -> the output folder, written atomically.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from fieldc.errors import CoverageError, InputError
from fieldc.mounts import engine
from fieldc.mounts.candidates import candidates, current_mount, machine_text
from fieldc.mounts.folder import check_target, write_search_folder
from fieldc.mounts.page import page
from fieldc.mounts.ranking import Row, build_dict, rank, ranking_csv, ranking_json
from fieldc.mounts.space import load_search
from fieldc.progress import QUIET, Progress

VERIFY_SAMPLES = 2000  # random poses verify falsifies each full build with


@dataclass(frozen=True)
class Result:
    out_dir: str
    candidates: int
    feasible: int
    best: str | None
    current_rank: int | None
    builds: list[dict]
    seconds_start: float  # the cluster's start (or connection)
    seconds_search: float
    seconds_builds: float
    workers: int
    # with slew: the searched scanner's name ("" for `scanner:`) and the best mount's
    # estimated slowest permitted slew speed; left out of as_dict without slew
    scanner: str | None = None
    best_speed_dps: float | None = None

    def text(self) -> str:
        lines = [
            f"fieldc: searched {self.candidates} mounts -> {self.out_dir} ({self.workers} workers)",
            f"  {self.feasible} feasible ({100 * self.feasible / max(self.candidates, 1):.0f} %), "
            f"search {self.seconds_search:.1f} s, builds {self.seconds_builds:.1f} s",
            f"  best: {self.best or 'none'}; current mount rank: {self.current_rank or '-'}",
        ]
        if self.scanner is not None:
            who = f"scanner {self.scanner}" if self.scanner else "the scanner"
            speed = "-" if self.best_speed_dps is None else f"{self.best_speed_dps:g} deg/s"
            lines[0] += f", {who}"
            lines.append(f"  best's slowest permitted slew speed (estimate): {speed}")
        for b in self.builds:
            speed = ""
            if "slowest_speed_dps" in b:
                speed = (
                    f", slowest slew speed {b['slowest_speed_dps']:g} deg/s (estimate "
                    f"{b['estimate_speed_dps']:g})"
                )
            lines.append(
                f"  {b['folder']}: mean field area {b['mean_area_m2']:.3f} m2 (estimate "
                f"{b['estimate_m2']:.3f}, error {100 * b['estimate_error']:+.1f} %){speed}, "
                f"verified {'yes' if b['verified'] else 'NO'}"
            )
        return "\n".join(lines)

    def as_dict(self) -> dict:
        out = dict(self.__dict__)
        if self.scanner is None:
            del out["scanner"], out["best_speed_dps"]
        return out


def search_mounts(
    machine_path: str,
    search_path: str | None = None,
    out_dir: str | None = None,
    *,
    top: int = 3,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress = QUIET,
    samples: int = VERIFY_SAMPLES,
) -> Result:
    from fieldc.machine import load_machine

    machine = load_machine(machine_path)
    if machine.clustering.workload is not None:
        raise InputError(
            f"{machine_path}: clustering.workload: fieldc mounts sends workers the machine "
            "as text and cannot send a workload file yet; search without it"
        )
    space, _ = load_search(machine_path, search_path, machine)
    target = Path(out_dir) if out_dir else Path("out") / f"{machine.name}-mounts"
    check_target(target)
    text = machine.source_text
    items = candidates(space, machine)
    now = current_mount(machine, space.scanner)
    scanner = None if machine.slew is None else now.scanner
    if not any(c.key == now.key for c in items):
        items.append(now)
    begun = time.monotonic()
    with engine.client(workers, scheduler) as c:
        n_workers = len(c.scheduler_info().get("workers", {}))
        start = time.monotonic()
        with progress.stage("mounts", total=len(items)) as advance:
            outcomes = engine.run_all(c, text, machine_path, items, space.coarsen, advance)
        searched = time.monotonic()
        rows = rank(outcomes, now.key)
        best = [r for r in rows if r.rank is not None][:top]
        current = next(r for r in rows if r.current)
        to_build = list(best)
        if top > 0 and current.rank is not None and current not in best:
            to_build.append(current)
        with progress.stage("builds", total=len(to_build)) as advance:
            built = engine.build_all(
                c, text, machine_path, [r.outcome.candidate for r in to_build], samples, advance
            )
    files: dict[str, bytes] = {}
    builds = []
    for row, b in zip(to_build, built, strict=True):
        name = (
            f"{row.rank}-{row.outcome.candidate.label}"
            if row in best
            else (f"current-{row.outcome.candidate.label}")
        )
        for rel, data in b.files.items():
            files[f"{name}/{rel}"] = data
        q = row.outcome.quality
        estimate = q.mean_area_m2 if q else None
        builds.append(build_dict(row.rank, name, b, estimate, q.slowest_speed_dps if q else None))
    source = search_path or machine_path
    files["ranking.csv"] = ranking_csv(rows)
    files["ranking.json"] = ranking_json(machine.name, source, space.coarsen, rows, builds, scanner)
    if best:
        files["best.yaml"] = machine_text(text, best[0].outcome.candidate).encode()
    files["report.html"] = page(machine.name, rows, builds, space.coarsen, scanner)
    failed = [b for b in builds if not b["verified"]]
    if failed:
        raise CoverageError(
            f"the full build of {failed[0]['label']} failed verification; nothing written"
        )
    write_search_folder(target, files)
    return Result(
        out_dir=str(target),
        candidates=sum(1 for r in rows if r.outcome.candidate.index >= 0),
        feasible=sum(1 for r in rows if r.rank is not None and r.outcome.candidate.index >= 0),
        best=best[0].outcome.candidate.label if best else None,
        current_rank=current.rank,
        builds=builds,
        seconds_start=round(start - begun, 3),
        seconds_search=round(searched - start, 3),
        seconds_builds=round(time.monotonic() - searched, 3),
        workers=n_workers,
        scanner=scanner,
        best_speed_dps=(
            best[0].outcome.quality.slowest_speed_dps if best and best[0].outcome.quality else None
        ),
    )


__all__ = ["Result", "Row", "search_mounts"]
