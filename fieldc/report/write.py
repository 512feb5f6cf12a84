"""Writing report.html atomically: a temporary file beside the target, renamed over it,
so a reader never sees half a report and a failed write leaves the old one in place."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from fieldc.errors import InputError


def write_atomically(target: Path, data: bytes) -> None:
    target = Path(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise InputError(f"{target}: cannot be written: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a report is an ordinary file
        os.replace(tmp, target)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise InputError(f"{target}: cannot be written: {exc.strerror or exc}") from None
        raise
