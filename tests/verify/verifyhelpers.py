"""Small machines for the verify tests, and helpers to build, run and damage folders."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from click.testing import CliRunner
from machinetext import SCANNER, capsule, machine_yaml, outlined, section

from fieldc.cli import main

REPO = Path(__file__).resolve().parents[2]

# Generated machines: small grids (tens to hundreds of cells) that cover the features
# verify must handle: capsule and outline links (one non-convex), a mirrored scanner with
# a sub-range fov and another model, single rays, switching latency. (outside: fallback is
# covered by the hand-made folders of test_verify_handmade.py.)
GENERATED: dict[str, str] = {
    "small": machine_yaml(
        "small",
        [capsule("boom", [0, 60], 6, 2.0, 0.3), capsule("arm", [-90, -10], 10, 1.4, 0.25)],
        SCANNER,
        section("fields", count=4, margin=0.2),
    ),
    "outline_mirrored": machine_yaml(
        "outline_mirrored",
        [
            capsule("boom", [-5, 55], 5, 2.2, 0.35),
            outlined(
                "bucket",
                [-120, 0],
                15,
                1.0,
                [[0, -0.25], [1.0, 0], [0.5, 0.1], [0.8, 0.5], [0.1, 0.35]],
            ),
        ],
        section(
            "scanner",
            model="LMS511",
            position=[-0.7, 1.2],
            rotation=90,
            mirrored=True,
            resolution=0.3333,
            fov=[10, 170],
        ),
        section("fields", count=5, margin=0.15, tolerance=0.03),
        base=[0.2, -0.1],
    ),
    "ray": machine_yaml(
        "ray",
        [
            capsule("boom", [0, 50], 10, 1.8, 0.3),
            capsule("arm", [-100, -40], 15, 1.2, 0.2),
            capsule("tool", [-60, 20], 20, 0.5, 0.15),
        ],
        section("scanner", model="LMS151", position=[-0.6, 0.9], rotation=-90, resolution=0.5),
        section("fields", count=4, margin=0.2, footprint="ray"),
    ),
    "latency": machine_yaml(
        "latency",
        [
            capsule("boom", [0, 40], 8, 2.0, 0.3, max_speed=10),
            capsule("arm", [-80, -20], 12, 1.3, 0.25, max_speed=20),
        ],
        SCANNER,
        section("fields", count=3, margin=0.2),
        section("switching", latency=0.05),
    ),
}


def run_verify(folder: Path, *args: str):
    """fieldc verify through the real CLI: (exit code, stdout, stderr)."""
    result = CliRunner().invoke(main, ["verify", str(folder), "--samples", "500", *args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result.exit_code, result.stdout, result.stderr


def load(folder: Path, name: str) -> dict:
    return json.loads((folder / name).read_text())


def rewrite(folder: Path, name: str, doc: dict, *, rehash: bool) -> None:
    """Write doc as name; with rehash, also update the certificate's hash of it (a
    tamperer who knows the format), so only the cross-checks can catch it."""
    data = (json.dumps(doc, indent=2) + "\n").encode()
    (folder / name).write_bytes(data)
    if rehash:
        cert = load(folder, "certificate.json")
        cert["hashes"][name] = "sha256:" + hashlib.sha256(data).hexdigest()
        (folder / "certificate.json").write_text(json.dumps(cert, indent=2) + "\n")
