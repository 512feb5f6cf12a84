"""python -m fieldc.precompile: compile fieldc's kernels now, so that the first real build
does not.

numba compiles each kernel on its first call and caches it beside its module (in
__pycache__, keyed by numba's version, the CPU and the module's content). This runs
what `fieldc build` and `fieldc verify` run, on small machines shaped like the shipped
examples (a capsule arm with an outline bucket; the same arm slewing, a scanner on each
side; the paper's method): every kernel they call is compiled and cached once. fieldc's
build backend runs it on the wheel it builds, so `pip install .` installs the cache with
the package (backend/fieldc_backend.py); running it again later only loads the cache.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ARM = """\
arm:
  base: [0.0, 0.0]
  joints:
    - name: boom
      range: {r0}
      step: {boom}
      max_speed: 15
      link: {{length: 2.9, width: 0.6{lat0}}}
    - name: dipper
      range: {r1}
      step: {rest}
      max_speed: 20
      link: {{length: 2.8, width: 0.5{lat1}}}
    - name: stick
      range: {r2}
      step: {rest}
      max_speed: 25
      link: {{length: 2.4, width: 0.4{lat2}}}
    - name: bucket
      range: {r3}
      step: {bucket}
      max_speed: 40
      link:
        length: 1.2
        outline: [[0, -0.3], [1.2, 0], [0.9, 0.7], [0.1, 0.4]]{lat3}
fields:
  count: {count}
  margin: 0.25
  footprint: wedge
  tolerance: {tolerance}
clustering:
  method: refine
  seed: 0
outside: stop
"""

SCANNER = """\
    model: LMS151
    position: [-0.9, 1.6]
    rotation: -90
    resolution: 0.5
    selection: host
"""

SIDE_VIEW = "name: precompile-side\n" + ARM.format(
    # over 65,536 cells, as thor: the cluster search merges cells into blocks
    r0=[-20, 70], r1=[-110, 10], r2=[-150, -30], r3=[-170, 20], boom=2, rest=8, bucket=19,
    count=10, tolerance=0.02, lat0="", lat1="", lat2="", lat3="",
) + "scanner:\n" + SCANNER.replace("    ", "  ")  # fmt: skip

SLEWING = (
    "name: precompile-slewing\n"
    + ARM.format(
        # 16 cells of thor-slewing's grid
        r0=[20, 52],
        r1=[-60, -28],
        r2=[-110, -78],
        r3=[-90, -10],
        boom=16,
        rest=16,
        bucket=40,
        count=2,
        tolerance=0.02,
        lat0=", lateral: [-0.4, 0.4]",
        lat1=", lateral: [-0.35, 0.35]",
        lat2=", lateral: [-0.3, 0.3]",
        lat3="\n        lateral: [-0.6, 0.6]",
    )  # fmt: skip
    + "slew: {axis: [-0.4, 0], max_speed: 30, deceleration: 30, reaction: 0.18}\n"
    + "scanners:\n"
    + "".join(
        f"  - name: {name}\n" + SCANNER + f"    offset: {offset}\n"
        for name, offset in (("left", 1.1), ("right", -1.1))
    )
)


def _fieldc(*args: str) -> None:
    """One fieldc command in this process; exit 0 or 3 (a small build may not prove)."""
    from fieldc.cli import main

    try:
        main(list(args), standalone_mode=False)
    except SystemExit as exc:
        if exc.code not in (0, 3, None):
            raise


def run(say=lambda text: None) -> float:
    """Build and verify the small machines (say: told each step and its seconds); returns
    the seconds it took."""
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="fieldc-precompile-") as tmp:
        root = Path(tmp)
        (root / "side.yaml").write_text(SIDE_VIEW)
        (root / "slewing.yaml").write_text(SLEWING)
        steps = [
            ("build", str(root / "side.yaml"), "-o", str(root / "side")),
            ("verify", str(root / "side")),
            ("build", str(root / "side.yaml"), "--method", "paper", "-o", str(root / "paper")),
            ("build", str(root / "slewing.yaml"), "-o", str(root / "slewing")),
            ("verify", str(root / "slewing")),
        ]
        for step in steps:
            t = time.monotonic()
            _fieldc(*step, "-q")
            say(f"fieldc {step[0]} {Path(step[1]).stem}: {time.monotonic() - t:.0f} s")
    return time.monotonic() - t0


if __name__ == "__main__":
    seconds = run(lambda text: print(text, file=sys.stderr))
    print(f"fieldc: kernels compiled and cached in {seconds:.0f} s", file=sys.stderr)
