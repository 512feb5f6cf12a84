"""Progress bars on stderr, only when stderr is a terminal (and not --quiet)."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager


class Progress:
    """A minimal progress reporter. `stage(name, total)` yields an `advance(n)` callable."""

    def __init__(self, enabled: bool = True, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()

    @contextmanager
    def stage(self, name: str, total: float | None = None) -> Iterator:
        start = time.monotonic()
        done = [0.0]

        def advance(n: float = 1.0, note: str = "") -> None:
            done[0] += n
            if not self.enabled:
                return
            if total:
                frac = min(1.0, done[0] / total)
                bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
                text = f"\r{name:<12} [{bar}] {100 * frac:5.1f}% {note}"
            else:
                text = f"\r{name:<12} {note}"
            self.stream.write(text[:120].ljust(80))
            self.stream.flush()

        try:
            yield advance
        finally:
            if self.enabled:
                elapsed = time.monotonic() - start
                self.stream.write(f"\r{name:<12} done in {elapsed:.1f} s".ljust(80) + "\n")
                self.stream.flush()


QUIET = Progress(enabled=False)
