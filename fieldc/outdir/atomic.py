"""Replace a folder atomically: its files are written (and synced) into a temporary folder
beside it, which is renamed into place; on any failure the old folder is restored and the
temporary one removed, so no half-written folder ever stands at the target's name."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


def replace_folder(target: Path, files: dict[str, bytes], keep: tuple[str, ...] = ()) -> None:
    """The folder `target` with exactly `files` (relative name, may contain '/', -> bytes),
    plus the sub-folders named in `keep` copied from the old target. The caller has checked
    that an existing target may be replaced."""
    target = Path(target)
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=parent))
    old: Path | None = None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes 0700; an output folder is ordinary
        for name, data in files.items():
            path = tmp / name
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        if target.exists():
            for name in keep:
                if (target / name).is_dir():
                    shutil.copytree(target / name, tmp / name)
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=parent))
            os.rmdir(old)
            os.rename(target, old)
        os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None and old.exists() and not target.exists():
            os.rename(old, target)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
