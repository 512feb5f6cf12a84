"""The report's figures on several cores: the same texts in the same order as on one,
every worker's error raised here, no worker left behind."""

from __future__ import annotations

import os
import time

import pytest

from fieldc.report import parallel, render_report
from fieldc.report.parallel import Job, run_jobs, shares


def _job(text: str, weight: float = 1.0, together: str = "") -> Job:
    return Job(weight, lambda: f"{text} from {os.getpid()}", together)


@pytest.fixture
def forks(monkeypatch):
    """The pids of the workers forked, to check that each was reaped."""
    pids: list[int] = []
    fork = parallel._fork

    def recording(share, mask):
        child = fork(share, mask)
        if child is not None:
            pids.append(child[0])
        return child

    monkeypatch.setattr(parallel, "_fork", recording)
    return pids


def _reaped(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def test_texts_in_order_from_every_worker(forks):
    jobs = [_job(f"job {k}", weight=k + 1) for k in range(5)]
    for workers in (1, 2, 3):
        texts = run_jobs(jobs, workers)
        assert [t.split(" from ")[0] for t in texts] == [f"job {k}" for k in range(5)]
        ran_in = {int(t.split(" from ")[1]) for t in texts}
        assert len(ran_in) == workers and os.getpid() in ran_in
    assert len(forks) == 1 + 2 and all(_reaped(p) for p in forks)


def test_shares_longest_first_and_together():
    jobs = [
        Job(1.0, str),
        Job(5.0, str, "a"),
        Job(2.0, str),
        Job(3.0, str, "a"),
        Job(4.0, str),
        Job(0.5, str),
    ]
    assert shares(jobs, 2) == [[1, 3], [0, 2, 4, 5]]  # 8 vs 7.5: "a" is one unit of 8
    got = shares(jobs, 3)
    assert sorted(i for s in got for i in s) == list(range(6))
    assert any({1, 3} <= set(s) for s in got)
    assert shares(jobs[:2], 5) == [[1], [0]]  # never an empty share


def test_a_workers_error_is_raised_here(forks):
    def fails() -> str:
        if os.getpid() != parent:
            raise ValueError("bad figure")
        return "fine"

    parent = os.getpid()
    jobs = [Job(3.0, lambda: "parent's"), Job(1.0, fails)]
    with pytest.raises(ValueError, match="bad figure") as info:
        run_jobs(jobs, 2)
    assert any("figure worker" in note for note in info.value.__notes__)
    assert forks and all(_reaped(p) for p in forks)


def test_an_error_that_does_not_pickle(forks):
    class Local(Exception):  # a local class: pickle cannot find it by name
        pass

    def fails() -> str:
        raise Local("unpicklable")

    with pytest.raises(RuntimeError, match="unpicklable"):
        run_jobs([Job(3.0, lambda: "ok"), Job(1.0, fails)], 2)
    assert all(_reaped(p) for p in forks)


def test_a_worker_that_dies(forks):
    def dies() -> str:
        os._exit(3)

    with pytest.raises(RuntimeError, match=r"ended without its figures \(exit status 3\)"):
        run_jobs([Job(3.0, lambda: "ok"), Job(1.0, dies)], 2)
    assert all(_reaped(p) for p in forks)


@pytest.mark.parametrize("error", [ValueError, KeyboardInterrupt])
def test_an_error_here_stops_the_workers(forks, error):
    def raises() -> str:
        raise error("stop")

    start = time.monotonic()
    with pytest.raises(error):
        run_jobs([Job(3.0, raises), Job(1.0, lambda: str(time.sleep(60)))], 2)
    assert time.monotonic() - start < 30  # the sleeping worker was killed, not awaited
    assert forks and all(_reaped(p) for p in forks)


def test_one_core_or_several_same_page(builds, monkeypatch):
    """A report with six figures (counterexamples too) drawn on 1, 2 and 4 cores."""
    pages = {}
    for n in (1, 2, 4):
        monkeypatch.setattr(parallel, "cores", lambda n=n: n)
        pages[n] = render_report(builds["tiny3_paper"])
    assert b"figure-counterexamples" in pages[1]
    assert pages[1] == pages[2] == pages[4]


def test_workers_ignore_ctrl_c(forks):
    import signal

    def handler() -> str:
        return str(signal.getsignal(signal.SIGINT) == signal.SIG_IGN)

    assert run_jobs([Job(3.0, lambda: "parent"), Job(1.0, handler)], 2) == ["parent", "True"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # here: unchanged
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, set())


def test_no_fork_no_worker_same_texts(monkeypatch):
    def refuses():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", refuses)
    jobs = [_job(f"job {k}", weight=k + 1) for k in range(4)]
    texts = run_jobs(jobs, 3)
    assert texts == [f"job {k} from {os.getpid()}" for k in range(4)]


def test_an_exception_that_does_not_round_trip(forks):
    class Needs(Exception):  # importable by name, but its __init__ wants two arguments
        def __init__(self, a, b):
            super().__init__(f"{a}/{b}")

    globals()["Needs"] = Needs
    Needs.__qualname__ = "Needs"

    def fails() -> str:
        raise Needs(1, 2)

    with pytest.raises(RuntimeError, match="1/2"):
        run_jobs([Job(3.0, lambda: "ok"), Job(1.0, fails)], 2)
