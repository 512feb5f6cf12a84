"""Small machines for the verify tests, and helpers to build, run and damage folders."""

from __future__ import annotations

import hashlib
import json
import textwrap
from pathlib import Path

from click.testing import CliRunner

from fieldc.build import build_machine_file
from fieldc.cli import main

REPO = Path(__file__).resolve().parents[2]

# Generated machines: small grids (tens to hundreds of cells) that cover the features
# verify must handle: capsule and outline links (one non-convex), a mirrored scanner with
# a sub-range fov and another model, single rays, switching latency. (outside: fallback is
# covered by the hand-made folders of test_verify_handmade.py.)
GENERATED: dict[str, str] = {
    "small": """
        name: small
        arm:
          joints:
            - name: boom
              range: [0, 60]
              step: 6
              link: {length: 2.0, width: 0.3}
            - name: arm
              range: [-90, -10]
              step: 10
              link: {length: 1.4, width: 0.25}
        scanner:
          model: LMS111
          position: [-0.6, 0.9]
          rotation: -90
          resolution: 0.5
        fields:
          count: 4
          margin: 0.2
        """,
    "outline_mirrored": """
        name: outline_mirrored
        arm:
          base: [0.2, -0.1]
          joints:
            - name: boom
              range: [-5, 55]
              step: 5
              link: {length: 2.2, width: 0.35}
            - name: bucket
              range: [-120, 0]
              step: 15
              link:
                length: 1.0
                outline: [[0, -0.25], [1.0, 0], [0.5, 0.1], [0.8, 0.5], [0.1, 0.35]]
        scanner:
          model: LMS511
          position: [-0.7, 1.2]
          rotation: 90
          mirrored: true
          resolution: 0.3333
          fov: [10, 170]
        fields:
          count: 5
          margin: 0.15
          tolerance: 0.03
        """,
    "ray": """
        name: ray
        arm:
          joints:
            - name: boom
              range: [0, 50]
              step: 10
              link: {length: 1.8, width: 0.3}
            - name: arm
              range: [-100, -40]
              step: 15
              link: {length: 1.2, width: 0.2}
            - name: tool
              range: [-60, 20]
              step: 20
              link: {length: 0.5, width: 0.15}
        scanner:
          model: LMS151
          position: [-0.6, 0.9]
          rotation: -90
          resolution: 0.5
        fields:
          count: 4
          margin: 0.2
          footprint: ray
        """,
    "latency": """
        name: latency
        arm:
          joints:
            - name: boom
              range: [0, 40]
              step: 8
              max_speed: 10
              link: {length: 2.0, width: 0.3}
            - name: arm
              range: [-80, -20]
              step: 12
              max_speed: 20
              link: {length: 1.3, width: 0.25}
        scanner:
          model: LMS111
          position: [-0.6, 0.9]
          rotation: -90
          resolution: 0.5
        fields:
          count: 3
          margin: 0.2
        switching:
          latency: 0.05
        """,
}


def build(base: Path, name: str, text: str, method: str = "fieldc") -> Path:
    src = base / f"{name}.yaml"
    src.write_text(textwrap.dedent(text))
    out = base / (name if method == "fieldc" else f"{name}-{method}")
    build_machine_file(str(src), str(out), method=method)
    return out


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
