"""Shared helpers for the scanner I/O tests: small fields.json documents, build folders,
and an emulator that is always stopped."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fieldc.catalog import MODELS
from fieldc.sick.device import EmulatedScanner
from fieldc.sick.emulator import Emulator, Faults
from fieldc.sick.transport import PortSettings, Transport


def make_fields_doc(
    fields: list[list[int]],
    model: str = "LMS111",
    resolution_deg: float = 0.5,
    start_deg: float = 80.0,
    machine: str = "tiny",
) -> dict:
    """A fields.json document (DESIGN section 7) with the given per-beam distances."""
    beams = len(fields[0]) if fields else 5
    return {
        "format": "fieldc.fields/1",
        "machine": machine,
        "scanner": {
            "model": model,
            "position": [-0.6, 0.9],
            "rotation_deg": -90.0,
            "mirrored": False,
            "start_deg": start_deg,
            "resolution_deg": resolution_deg,
            "beams": beams,
            "footprint_deg": resolution_deg,
            "measurement_error_m": 0.06,
        },
        "margin_m": 0.2,
        "fields": [{"index": k, "distances_mm": d} for k, d in enumerate(fields)],
    }


def write_build(folder: Path, doc: dict) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "fields.json").write_text(json.dumps(doc, indent=1))
    return folder


TINY_FIELDS = [
    [0, 1200, 1250, 1301, 0, 1400, 0],
    [900, 950, 1000, 1000, 1000, 999, 0],
    [0, 0, 0, 3000, 0, 0, 0],
]


@pytest.fixture
def tiny_build(tmp_path: Path) -> Path:
    return write_build(tmp_path / "build", make_fields_doc(TINY_FIELDS))


class EmulatorHarness:
    """Starts emulators on loopback / ptys and stops every one of them at teardown."""

    def __init__(self, tmp_path: Path):
        self.tmp_path = tmp_path
        self.running: list[Emulator] = []

    def start(
        self,
        model: str = "LMS111",
        state: Path | None = None,
        faults: Faults = Faults(),
        deny_write: frozenset[str] = frozenset(),
        dialect: str = "b",
        password: str = "client",
        pty: bool = False,
    ) -> tuple[Emulator, str]:
        scanner = EmulatedScanner(MODELS[model], state, password, deny_write=deny_write)
        emu = Emulator(scanner, dialect, faults)
        self.running.append(emu)
        if pty:
            return emu, emu.start_pty()
        host, port = emu.start_tcp("127.0.0.1", 0)
        return emu, f"socket://{host}:{port}"

    def stop_all(self) -> None:
        while self.running:
            self.running.pop().stop()


@pytest.fixture
def emulators(tmp_path: Path):
    harness = EmulatorHarness(tmp_path)
    try:
        yield harness
    finally:
        harness.stop_all()


@pytest.fixture
def connect():
    opened: list[Transport] = []

    def _connect(url: str, dialect: str = "b", timeout_s: float = 5.0) -> Transport:
        t = Transport(PortSettings(url=url, timeout_s=timeout_s, dialect=dialect))
        opened.append(t)
        return t

    yield _connect
    for t in opened:
        t.close()
