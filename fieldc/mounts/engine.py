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
import time
import uuid
from collections.abc import Callable, Iterator, Sequence

from fieldc.errors import DeviceError
from fieldc.mounts.candidates import Candidate
from fieldc.mounts.evaluate import Outcome, build_candidate, evaluate_candidate
from fieldc.mounts.feasibility import ERROR, Feasibility

CONNECT_TIMEOUT_S = 5
POLL_S = 1.0  # how often the engine looks at the cluster while waiting
NO_WORKERS_S = 30.0  # a cluster without a worker this long fails the search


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
        # no dashboard; its HTTP server (health routes) on a free port, not 8787
        dashboard_address=":0",
        scheduler_kwargs={"dashboard": False},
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
    """Every candidate's outcome, in the order of items. Raises DeviceError when the
    cluster has had no worker for NO_WORKERS_S seconds."""
    tag = uuid.uuid4().hex[:8]
    futures = [
        c.submit(evaluate_candidate, text, path, item, coarsen, pure=False, key=f"mount-{k}-{tag}")
        for k, item in enumerate(items)
    ]
    out: list[Outcome | None] = [None] * len(items)
    try:
        for k, future in _completed(c, futures):
            out[k] = _outcome(future, items[k])
            done = sum(1 for o in out if o is not None)
            feasible = sum(1 for o in out if o is not None and o.feasibility.feasible)
            advance(1, f"{done}/{len(items)}, {feasible} feasible")
    except BaseException:
        c.cancel(futures)
        raise
    return out  # type: ignore[return-value]


def _completed(c, futures) -> Iterator[tuple[int, object]]:
    """(index, future) as each future finishes; watches that the cluster keeps a worker."""
    from distributed import wait

    pending = dict(enumerate(futures))
    alone_since: float | None = None
    while pending:
        try:
            done, _ = wait(list(pending.values()), timeout=POLL_S, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        for k in sorted(k for k, f in pending.items() if f in done):
            yield k, pending.pop(k)
        if not done:
            workers = c.scheduler_info(n_workers=-1).get("workers", {})
            if workers:
                alone_since = None
            elif alone_since is None:
                alone_since = time.monotonic()
            elif time.monotonic() - alone_since > NO_WORKERS_S:
                raise DeviceError(
                    f"the dask cluster has had no worker for {NO_WORKERS_S:.0f} s with "
                    f"{len(pending)} tasks left: start workers (dask worker ADDRESS) or "
                    "search on this machine (no --scheduler)"
                )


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
