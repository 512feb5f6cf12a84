"""The search's output folder out/<name>-mounts/, written atomically: everything goes
into a temporary folder beside the target, which is renamed into place only when the
whole search (ranking, best.yaml, page and the full builds) is done. An interrupted or
failed search leaves the previous folder (or none), never a half-written one."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from fieldc.errors import InputError
from fieldc.mounts.ranking import FORMAT


def replaceable(folder: Path) -> bool:
    """Missing, empty, or an earlier search's folder."""
    if not folder.exists():
        return True
    if not folder.is_dir():
        return False
    if not any(folder.iterdir()):
        return True
    try:
        return json.loads((folder / "ranking.json").read_text()).get("format") == FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def check_target(target: Path) -> None:
    if not replaceable(target):
        raise InputError(
            f"{target}: exists and is not a fieldc mounts folder; refusing to replace it "
            "(choose another -o)"
        )


def write_search_folder(target: Path, files: dict[str, bytes]) -> None:
    """files: relative name (may contain '/') -> bytes."""
    target = Path(target)
    check_target(target)
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=parent))
    old: Path | None = None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        for name, data in sorted(files.items()):
            path = tmp / name
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        if target.exists():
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
