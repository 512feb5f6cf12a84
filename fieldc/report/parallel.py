"""The report's figures drawn side by side on the machine's cores (matplotlib is pure
Python under one lock: threads would take turns, so each extra core gets a forked copy of
this process).

A job is a callable returning text (one figure's markup). The jobs are shared out by
weight (longest first onto the least loaded core); this process runs the first share,
each forked worker one other share and sends its texts back through a pipe. Every job's
text is computed alone from the same inherited data, so the page is the same bytes
whether it ran on one core or on several. An error in a worker is re-raised here (with
the worker's traceback as a note); a worker that dies or is interrupted is reaped, never
left behind.
"""

from __future__ import annotations

import gc
import os
import pickle
import signal
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

MAX_WORKERS = 4  # a report has at most 6 figures; more processes would mostly wait


@dataclass(frozen=True)
class Job:
    """weight: its expected cost, any unit (only the ratios between jobs count); jobs of
    one non-empty `together` run in one process (they share data computed once there)."""

    weight: float
    run: Callable[[], str]
    together: str = ""


def cores() -> int:
    """The cores this process may run on (1 where fork is unavailable)."""
    if not hasattr(os, "fork"):
        return 1
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def shares(jobs: Sequence[Job], n: int) -> list[list[int]]:
    """Job indices in at most n shares: the heaviest unit first (a job, or all jobs of
    one `together`), each onto the least loaded share (ties to the lowest share); every
    share lists its jobs in their original order, the heaviest share first."""
    units: dict[object, list[int]] = {}
    for i, job in enumerate(jobs):
        units.setdefault(job.together or i, []).append(i)
    load = [0.0] * n
    out: list[list[int]] = [[] for _ in range(n)]
    for unit in sorted(units.values(), key=lambda u: (-sum(jobs[i].weight for i in u), u[0])):
        s = min(range(n), key=lambda s: (load[s], s))
        load[s] += sum(jobs[i].weight for i in unit)
        out[s].extend(unit)
    order = sorted(range(n), key=lambda s: (-load[s], s))
    return [sorted(out[s]) for s in order if out[s]]


def run_jobs(jobs: Sequence[Job], workers: int | None = None) -> list[str]:
    """Every job's text, in the order of jobs; on up to `workers` cores (default: all
    this process may use, at most MAX_WORKERS). Where a worker cannot be forked (no
    memory, a process limit), this process runs its share too."""
    n = min(len(jobs), MAX_WORKERS, cores() if workers is None else workers)
    if n <= 1:
        return [job.run() for job in jobs]
    own, *others = shares(jobs, n)
    results: dict[int, str] = {}
    children: list[tuple[int, int]] = []  # (pid, read end of its pipe), not yet reaped
    try:
        # Ctrl-C held back while forking: every worker is in `children` before this
        # process can be interrupted (and then stops it); workers ignore it
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        gc.freeze()  # a worker's collections then leave the inherited objects' pages shared
        try:
            for share in others:
                child = _fork([(i, jobs[i]) for i in share], mask)
                if child is None:
                    own = own + share
                else:
                    children.append(child)
        finally:
            gc.unfreeze()
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        for i in sorted(own):
            results[i] = jobs[i].run()
        while children:
            pid, fd = children[0]
            data = _read_all(fd)
            os.close(fd)
            code = _reap(pid)
            children.pop(0)
            results.update(_result(pid, data, code))
    finally:
        for pid, fd in children:  # only after an error here: stop and reap the rest
            os.close(fd)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            _reap(pid)
    return [results[i] for i in range(len(jobs))]


def _fork(share: list[tuple[int, Job]], mask: set[int | signal.Signals]) -> tuple[int, int] | None:
    """A worker running `share`: (its pid, the read end of its pipe); None when no
    process can be forked now."""
    read, write = os.pipe()
    try:
        with warnings.catch_warnings():
            # Python 3.12+ warns about forking a process with threads (numba's pool,
            # idle here): the worker only draws, from modules already imported
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
    except OSError:
        os.close(read)
        os.close(write)
        return None
    if pid == 0:  # the worker: never returns into the caller's stack
        code = 1
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            os.close(read)
            _send(write, _work(share))
            code = 0
        finally:
            os._exit(code)
    os.close(write)
    return pid, read


def _reap(pid: int) -> int:
    """Wait for worker pid; its exit code (0 when it was reaped elsewhere, as where
    SIGCHLD is ignored: then its pipe alone tells)."""
    try:
        return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
    except ChildProcessError:
        return 0


def _work(share: list[tuple[int, Job]]) -> bytes:
    try:
        return pickle.dumps(("ok", {i: job.run() for i, job in share}))
    except BaseException as exc:  # noqa: BLE001 - every failure goes back to the parent
        text = traceback.format_exc()
        try:
            exc.add_note(f"raised in the report's figure worker (pid {os.getpid()}):\n{text}")
            data = pickle.dumps(("error", exc))
            pickle.loads(data)  # what the parent will do: some exceptions do not round-trip
            return data
        except Exception:  # noqa: BLE001 - then the traceback as text
            return pickle.dumps(("error", RuntimeError(f"report figure worker failed:\n{text}")))


def _send(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]
    os.close(fd)


def _read_all(fd: int) -> bytes:
    chunks = []
    while chunk := os.read(fd, 1 << 20):
        chunks.append(chunk)
    return b"".join(chunks)


def _result(pid: int, data: bytes, code: int) -> dict[int, str]:
    """The texts worker pid sent; its error re-raised here."""
    if code != 0 or not data:
        raise RuntimeError(
            f"the report's figure worker (pid {pid}) ended without its figures (exit status {code})"
        )
    kind, value = pickle.loads(data)  # _work sends only what it could read back
    if kind == "error":
        raise value
    return value
