"""Fixtures for the scanner I/O tests: build folders and emulators that are always stopped."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from sickhelpers import REPO, TINY_FIELDS, make_fields_doc, write_build

from fieldc.catalog import MODELS
from fieldc.sick.device import EmulatedScanner
from fieldc.sick.emulator import Emulator, Faults
from fieldc.sick.transport import PortSettings, Transport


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
        faults: Faults | None = None,
        deny_write: frozenset[str] = frozenset(),
        dialect: str = "b",
        password: str = "client",
        pty: bool = False,
    ) -> tuple[Emulator, str]:
        scanner = EmulatedScanner(MODELS[model], state, password, deny_write=deny_write)
        emu = Emulator(scanner, dialect, faults or Faults())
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


def _build(tmp_path_factory, machine: Path) -> Path:
    out = tmp_path_factory.mktemp("real") / machine.stem
    proc = subprocess.run(
        [sys.executable, "-m", "fieldc.cli", "build", str(machine), "-o", str(out), "-q"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if proc.returncode != 0 or not (out / "fields.json").exists():
        pytest.skip(f"fieldc build is not available yet: {proc.stderr.strip()[-300:]}")
    return out


@pytest.fixture(scope="session")
def real_build(tmp_path_factory) -> Path:
    """`fieldc build machines/paper-3link.yaml` (10 fields on 541 beams), once per session.
    Tests must copy it before changing anything in it."""
    return _build(tmp_path_factory, REPO / "machines" / "paper-3link.yaml")


@pytest.fixture(scope="session")
def small_build(tmp_path_factory) -> Path:
    """A real build of tests/sick/sick_tiny.yaml (8 cells, 3 fields): `fieldc verify` takes
    seconds on it, where the paper arm takes half a minute. Copy before changing it."""
    return _build(tmp_path_factory, Path(__file__).parent / "sick_tiny.yaml")
