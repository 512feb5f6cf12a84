"""The engine: Dask distributed, on this machine or an existing cluster.

By default a LocalCluster with one worker process per core (one thread each); with
`scheduler` ("tcp://host:8786") the cluster of `dask scheduler` and `dask worker`
processes there (which need fieldc installed). Every candidate is one task of a pure
function of text and plain data (fieldc.mounts.evaluate), so the results, and the
ranking made from them, are the same whatever the number of workers.

A task that raises is its candidate's outcome (reason 'error'); a worker that dies has
its tasks run again elsewhere (the scheduler's allowed failures), and a candidate that
keeps killing workers is reported as 'error'. Ctrl-C cancels the tasks and re-raises.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence

from fieldc.errors import DeviceError
from fieldc.mounts.candidates import Candidate
from fieldc.mounts.evaluate import Outcome, build_candidate, evaluate_candidate
from fieldc.mounts.feasibility import ERROR, Feasibility

CONNECT_TIMEOUT_S = 10


@contextlib.contextmanager
def client(workers: int | None = None, scheduler: str | None = None) -> Iterator:
    """A dask.distributed Client: of a new LocalCluster (workers processes, default one
    per core) or connected to scheduler. Closed (and the cluster shut down) on exit."""
    from distributed import Client, LocalCluster

    for name in ("distributed", "distributed.worker", "distributed.scheduler", "distributed.nanny"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler is not None:
        try:
            c = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise DeviceError(f"{scheduler}: cannot reach the dask scheduler: {exc}") from None
        try:
            yield c
        finally:
            c.close()
        return
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    try:
        with Client(cluster) as c:
            yield c
    finally:
        cluster.close()


def run_all(
    c,
    text: str,
    path: str,
    items: Sequence[Candidate],
    coarsen: float,
    advance: Callable[[float, str], None] = lambda n, note: None,
) -> list[Outcome]:
    """Every candidate's outcome, in the order of items."""
    from distributed import as_completed

    futures = [
        c.submit(
            evaluate_candidate, text, path, item, coarsen, pure=False, key=f"mount-{k}-{id(items)}"
        )
        for k, item in enumerate(items)
    ]
    where = {f.key: k for k, f in enumerate(futures)}
    out: list[Outcome | None] = [None] * len(items)
    try:
        done = 0
        for future in as_completed(futures):
            k = where[future.key]
            out[k] = _outcome(future, items[k])
            done += 1
            feasible = sum(1 for o in out if o is not None and o.feasibility.feasible)
            advance(1, f"{done}/{len(items)}, {feasible} feasible")
    except BaseException:
        c.cancel(futures)
        raise
    return out  # type: ignore[return-value]


def _outcome(future, item: Candidate) -> Outcome:
    if future.status == "finished":
        return future.result()
    exc = future.exception()
    name = type(exc).__name__
    if name == "KilledWorker":
        why = "the worker running it died (every retry): it may exhaust memory or crash"
    else:
        why = f"evaluation raised {name}: {exc}"
    return Outcome(item, Feasibility(ERROR, why))


def build_all(c, text: str, path: str, items: Sequence[Candidate], samples: int, advance):
    """Full proved and verified builds (fieldc.mounts.evaluate.Built), in the order of
    items; the build's errors are raised."""
    from distributed import wait

    futures = [
        c.submit(
            build_candidate, text, path, item, samples, pure=False, key=f"build-{k}-{id(items)}"
        )
        for k, item in enumerate(items)
    ]
    try:
        for f in futures:
            wait(f)
            advance(1, item_note(f))
        return [f.result() for f in futures]
    except BaseException:
        c.cancel(futures)
        raise


def item_note(f) -> str:
    return "built" if f.status == "finished" else f.status
