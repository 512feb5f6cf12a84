"""Reading a build folder (DESIGN section 7) for verification.

A folder that is missing, or lacks one of the four files, or cannot be read, is bad
input (InputError, exit 1). Files that can be read but are damaged (not JSON, wrong
layout, a machine.yaml that no longer checks) are findings of the integrity check: they
are collected here as problems, and the checks that need the file are skipped.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from fieldc.errors import InputError
from fieldc.machine import Machine

FILES = ("machine.yaml", "fields.json", "lookup.json", "certificate.json")


@dataclass(frozen=True)
class Folder:
    """A build folder's files: raw bytes, and what could be parsed (None if not)."""

    path: Path
    raw: dict[str, bytes]
    machine: Machine | None
    fields: dict | None
    lookup: dict | None
    certificate: dict | None
    problems: tuple[str, ...]  # "integrity: <file>: <what is wrong>"


def read_folder(path: Path) -> Folder:
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such folder (expected the output of fieldc build)")
    if not path.is_dir():
        raise InputError(f"{path}: not a folder (expected the output of fieldc build)")
    missing = [name for name in FILES if not (path / name).is_file()]
    if missing:
        raise InputError(
            f"{path}: not a complete fieldc build: missing {', '.join(missing)} "
            f"(a build writes {', '.join(FILES)})"
        )
    raw: dict[str, bytes] = {}
    for name in FILES:
        try:
            raw[name] = (path / name).read_bytes()
        except OSError as exc:
            raise InputError(f"{path / name}: cannot be read: {exc.strerror or exc}") from None
    problems: list[str] = []
    docs = {name: _json(path, name, raw[name], problems) for name in FILES[1:]}
    machine = _machine(path, problems)
    return Folder(
        path=path,
        raw=raw,
        machine=machine,
        fields=docs["fields.json"],
        lookup=docs["lookup.json"],
        certificate=docs["certificate.json"],
        problems=tuple(problems),
    )


def _json(path: Path, name: str, data: bytes, problems: list[str]) -> dict | None:
    try:
        doc = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        problems.append(f"integrity: {name}: not UTF-8 text (byte {exc.start})")
        return None
    except json.JSONDecodeError as exc:
        cut = " (truncated?)" if exc.pos >= len(data.rstrip()) - 1 else ""
        problems.append(
            f"integrity: {path / name}:{exc.lineno}:{exc.colno}: not valid JSON{cut}: {exc.msg}"
        )
        return None
    if not isinstance(doc, dict):
        problems.append(f"integrity: {name}: expected a JSON object, got {type(doc).__name__}")
        return None
    return doc


def _machine(path: Path, problems: list[str]) -> Machine | None:
    from fieldc.machine import load_machine

    try:
        return load_machine(path / "machine.yaml")
    except InputError as exc:
        for p in exc.problems[:5]:
            problems.append(f"integrity: machine.yaml no longer checks: {p}")
        return None
