"""fieldc's build backend: setuptools, and a wheel that carries its compiled kernels.

numba compiles fieldc's kernels on first use (about a hundred functions, most of a first
build's time) and caches them beside their modules, in __pycache__, keyed by numba's
version, the CPU, and each module's content. A wheel built here is built for the machine
that installs it (``pip install .``), so build_wheel compiles the kernels into the wheel:
it unpacks the wheel it built, runs ``python -m fieldc.precompile`` on that copy (small
builds and verifies that call every kernel fieldc build and verify use), and adds the
cache files to the wheel and its RECORD. A cache that does not match where the wheel is
installed (another CPU, another numba) is ignored by numba: the kernels compile on first
use as before. FIELDC_PRECOMPILE=0 skips the step.

Everything else is setuptools.build_meta's, unchanged (sdists, editable installs).
"""

from __future__ import annotations

import base64
import hashlib
import os
import subprocess
import sys
import tempfile
import tomllib
import zipfile
from pathlib import Path

from setuptools import build_meta as _setuptools
from setuptools.build_meta import (  # noqa: F401  (the hooks this backend does not change)
    build_editable,
    build_sdist,
    get_requires_for_build_editable,
    get_requires_for_build_sdist,
    prepare_metadata_for_build_editable,
    prepare_metadata_for_build_wheel,
)

CACHE_SUFFIXES = (".nbi", ".nbc")


def _enabled() -> bool:
    return os.environ.get("FIELDC_PRECOMPILE", "1") != "0"


def get_requires_for_build_wheel(config_settings=None):
    """setuptools' needs, and fieldc's own dependencies: the precompile step runs fieldc."""
    need = list(_setuptools.get_requires_for_build_wheel(config_settings))
    if _enabled():
        with open("pyproject.toml", "rb") as f:
            need += tomllib.load(f)["project"]["dependencies"]
    return need


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    name = _setuptools.build_wheel(wheel_directory, config_settings, metadata_directory)
    if _enabled():
        _add_kernels(Path(wheel_directory) / name)
    return name


def _add_kernels(wheel: Path) -> None:
    with tempfile.TemporaryDirectory(prefix="fieldc-precompile-") as tmp:
        root = Path(tmp)
        with zipfile.ZipFile(wheel) as zf:
            zf.extractall(root)
        # the unpacked wheel first; pip's build environment (its PYTHONPATH) after it
        path = os.pathsep.join(p for p in (str(root), os.environ.get("PYTHONPATH", "")) if p)
        env = dict(os.environ, PYTHONPATH=path, PYTHONDONTWRITEBYTECODE="1")
        env.pop("NUMBA_CACHE_DIR", None)  # numba's own place: __pycache__ beside each module
        print("fieldc: compiling the kernels into the wheel (a few minutes)", file=sys.stderr)
        done = subprocess.run([sys.executable, "-m", "fieldc.precompile"], cwd=root, env=env)
        if done.returncode != 0:
            raise RuntimeError(
                f"fieldc: compiling the kernels into the wheel failed (exit {done.returncode}, "
                "its output above); FIELDC_PRECOMPILE=0 pip install . installs fieldc without "
                "them (they then compile on first use)"
            )
        files = sorted(
            p for p in (root / "fieldc").rglob("*") if p.suffix in CACHE_SUFFIXES and p.is_file()
        )
        _append(wheel, root, files)


def _append(wheel: Path, root: Path, files: list[Path]) -> None:
    """Add files (under root) to the wheel, each with its RECORD line (sha256, size)."""
    with zipfile.ZipFile(wheel) as zf:
        record_name = next(n for n in zf.namelist() if n.endswith(".dist-info/RECORD"))
        record = zf.read(record_name).decode()
        entries = [(i, zf.read(i)) for i in zf.infolist() if i.filename != record_name]
    lines = [line for line in record.splitlines() if line and not line.startswith(record_name)]
    tmp = wheel.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as out:
        for info, data in entries:
            out.writestr(info, data)
        for path in files:
            arc = path.relative_to(root).as_posix()
            data = path.read_bytes()
            digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
            lines.append(f"{arc},sha256={digest.decode()},{len(data)}")
            out.writestr(arc, data)
        lines.append(f"{record_name},,")
        out.writestr(record_name, "\n".join(lines) + "\n")
    os.replace(tmp, wheel)
