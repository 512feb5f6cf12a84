"""A real Dask cluster of subprocesses on 127.0.0.1: `dask scheduler` and `dask worker`."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DASK = str(Path(sys.executable).parent / "dask")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class SubprocessCluster:
    """One scheduler and named workers (no nanny: a killed worker stays dead)."""

    def __init__(self, log_dir: Path):
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.log_dir = log_dir
        self.workers: dict[str, subprocess.Popen] = {}
        self.scheduler = self._spawn(
            "scheduler",
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(self.port), "--no-dashboard"],
        )

    def _spawn(self, name: str, argv: list[str]) -> subprocess.Popen:
        env = dict(os.environ, PYTHONWARNINGS="ignore")
        with open(self.log_dir / f"{name}.log", "wb") as log:
            return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env)

    def add_worker(self, name: str) -> None:
        self.workers[name] = self._spawn(
            name,
            [DASK, "worker", self.address, "--name", name, "--nthreads", "1", "--no-nanny",
             "--no-dashboard", "--death-timeout", "60"],
        )  # fmt: skip

    def wait_for_workers(self, n: int, timeout_s: float = 60.0) -> None:
        from distributed import Client

        with Client(self.address, timeout=timeout_s) as c:
            c.wait_for_workers(n, timeout=timeout_s)

    def kill(self, name: str) -> None:
        p = self.workers.pop(name)
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=30)

    def close(self) -> dict[str, int]:
        """SIGTERM to the workers, then to the scheduler; their exit codes."""
        codes = {}
        for name, p in list(self.workers.items()) + [("scheduler", self.scheduler)]:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
            try:
                codes[name] = p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[name] = p.wait()
        return codes


def wait_until(check, timeout_s: float = 60.0, every_s: float = 0.05) -> None:
    end = time.monotonic() + timeout_s
    while not check():
        if time.monotonic() > end:
            raise AssertionError("timed out waiting")
        time.sleep(every_s)
