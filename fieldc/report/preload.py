"""The report's drawing code imported in a background thread while a build's numeric
stages run (matplotlib takes about half a second to import; those stages mostly run in
numba with the interpreter lock released), so that emit finds it loaded.

Importing is all the thread does: no figure is drawn, no state is shared. Should the
import fail, the thread says nothing: emit imports the module again itself and the
error is raised there, as without the preload. An import the main thread starts while
the thread is still at it waits for it (Python's per-module import locks); the thread
imports third-party modules and fieldc.report, fieldc.emit and fieldc.outdir, none of
which imports a build stage, so no import can wait on another in a cycle.
"""

from __future__ import annotations

import sys
import threading

MODULE = "fieldc.report.render"
_started: list[threading.Thread] = []


def start() -> None:
    """Begin importing the report's drawing code, once per process (no-op if loaded)."""
    if MODULE in sys.modules or _started:
        return
    # not a daemon: the interpreter lets an import finish before it exits
    thread = threading.Thread(target=_load, name="fieldc-report-preload")
    _started.append(thread)
    thread.start()


def _load() -> None:
    try:
        __import__(MODULE)
    except BaseException:  # noqa: BLE001, S110 - emit imports it again and raises there
        pass
