"""The search's output folder out/<name>-mounts/, written atomically: everything goes
into a temporary folder beside the target, which is renamed into place only when the
whole search (ranking, best.yaml, page and the full builds) is done. An interrupted or
failed search leaves the previous folder (or none), never a half-written one."""

from __future__ import annotations

import json
from pathlib import Path

from fieldc.errors import InputError
from fieldc.mounts.ranking import FORMAT
from fieldc.outdir.atomic import replace_folder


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
    replace_folder(target, dict(sorted(files.items())))
