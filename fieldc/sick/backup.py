"""Backups of a device's field variables, taken by `fieldc upload` before it writes anything.

OUTDIR/backups/<UTC timestamp>-<port slug>.json, written atomically:
`{"format": "fieldc.backup/1", "port", "dialect", "saved_utc", "variables": {name: hex}}`
where each value is the variable's raw answer payload (the bytes after `sRA fieldNNN `) in
the dialect it was read in. No password or hash is ever part of it.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from datetime import UTC, datetime
from pathlib import Path

from fieldc.errors import DeviceError

BACKUP_FORMAT = "fieldc.backup/1"


def port_slug(url: str) -> str:
    """A file-name-safe form of a port URL: socket://10.0.0.3:2112 -> socket-10.0.0.3-2112."""
    slug = re.sub(r"[^A-Za-z0-9.]+", "-", url).strip("-.")
    return slug[:60] or "port"


def save_backup(
    outdir: Path, url: str, dialect: str, variables: dict[str, bytes], now: datetime | None = None
) -> Path:
    """Write the backup file atomically and return its path. Raises DeviceError if it
    cannot be written (nothing has been sent to the device at that point)."""
    now = now or datetime.now(UTC)
    stamp = now.strftime("%Y%m%dT%H%M%SZ")
    folder = Path(outdir) / "backups"
    doc = {
        "format": BACKUP_FORMAT,
        "port": url,
        "dialect": dialect,
        "saved_utc": now.strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variables": {name: data.hex() for name, data in variables.items()},
    }
    try:
        folder.mkdir(parents=True, exist_ok=True)
        base = f"{stamp}-{port_slug(url)}"
        path = folder / f"{base}.json"
        n = 1
        while path.exists():
            n += 1
            path = folder / f"{base}-{n}.json"
        fd, tmp = tempfile.mkstemp(prefix=".backup-", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(fd, "w") as f:
                json.dump(doc, f, indent=1)
                f.write("\n")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise DeviceError(
            f"cannot write the backup in {folder}: {exc}; nothing was written to the device"
        ) from None
    return path


def load_backup(path: Path) -> tuple[str, dict[str, bytes]]:
    """(dialect, variables) of a backup file."""
    doc = json.loads(Path(path).read_text())
    if doc.get("format") != BACKUP_FORMAT:
        raise ValueError(f"{path}: not a fieldc backup")
    return doc["dialect"], {k: bytes.fromhex(v) for k, v in doc["variables"].items()}
