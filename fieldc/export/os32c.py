"""OMRON OS32C Configuration Tool zone files (OS32C User's Manual, chapter 3).

One comma-delimited `.txt` per zone:

    line 1  32001                  file identifier
    line 2  0                      unit: 0 mm, 1 cm, 2 inch
    line 3  1                      shape: 0 circular segment, 1 polygon, 2 rectangle
    line 4  <DZS ID>,<Zone ID>     zone set 1..70; zone 1 safety, 2 warning 1, 3 warning 2
    line 5  0                      reserved
    line 6+ x,y                    one vertex per line; a polygon has 3..677 vertices

Coordinates are whole millimetres in the scanner frame (`fieldc.export.frame`): +Y is the
depth, forward from the scanner. Field k (fields.json index) goes into zone set k + 1. The
manual warns that the tool may alter an imported zone: the user checks it visually.
Lines end in CRLF (a Windows tool).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAGIC = "32001"
UNIT_MM = 0
SHAPE_POLYGON = 1
ZONES = {"safety": 1, "warning1": 2, "warning2": 3}
MAX_VERTICES = 677
MIN_VERTICES = 3
ZONE_SETS = 70


def file_name(index: int, zone: str) -> str:
    return f"zoneset{index + 1:02d}_{zone}.txt"


def render(vertices_mm: np.ndarray, zone_set: int, zone: str) -> bytes:
    """One zone file. vertices_mm: (n, 2) int, 3 <= n <= 677."""
    n = len(vertices_mm)
    if not MIN_VERTICES <= n <= MAX_VERTICES:
        raise ValueError(f"an OS32C polygon has {MIN_VERTICES}..{MAX_VERTICES} vertices, not {n}")
    if not 1 <= zone_set <= ZONE_SETS:
        raise ValueError(f"OS32C zone sets are 1..{ZONE_SETS}, not {zone_set}")
    lines = [MAGIC, str(UNIT_MM), str(SHAPE_POLYGON), f"{zone_set},{ZONES[zone]}", "0"]
    lines += [f"{int(x)},{int(y)}" for x, y in vertices_mm]
    return ("\r\n".join(lines) + "\r\n").encode("ascii")


@dataclass(frozen=True)
class ZoneFile:
    unit: int
    shape: int
    zone_set: int
    zone: int
    vertices_mm: np.ndarray  # (n, 2) float64


def parse(data: bytes, where: str) -> ZoneFile:
    """Read a zone file back, checking the documented layout. Raises ValueError with a
    message naming `where` and the line."""
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise ValueError(f"{where}: not ASCII text") from None
    lines = text.replace("\r\n", "\n").split("\n")
    if lines and lines[-1] == "":
        lines = lines[:-1]
    if len(lines) < 5 + MIN_VERTICES:
        raise ValueError(f"{where}: {len(lines)} lines, expected a 5-line header and >= 3 vertices")
    if lines[0] != MAGIC:
        raise ValueError(f"{where}:1: expected {MAGIC}, got {lines[0]!r}")

    def integer(k: int, text: str, allowed: range) -> int:
        try:
            value = int(text)
        except ValueError:
            raise ValueError(f"{where}:{k}: expected an integer, got {text!r}") from None
        if value not in allowed:
            expected = f"{allowed.start}..{allowed.stop - 1}"
            raise ValueError(f"{where}:{k}: expected {expected}, got {value}")
        return value

    unit = integer(2, lines[1], range(0, 3))
    shape = integer(3, lines[2], range(0, 3))
    ids = lines[3].split(",")
    if len(ids) != 2:
        raise ValueError(f"{where}:4: expected <zone set>,<zone>, got {lines[3]!r}")
    zone_set = integer(4, ids[0], range(1, ZONE_SETS + 1))
    zone = integer(4, ids[1], range(1, 4))
    if lines[4] != "0":
        raise ValueError(f"{where}:5: expected the reserved 0, got {lines[4]!r}")
    points = []
    for k, line in enumerate(lines[5:], start=6):
        parts = line.split(",")
        try:
            x, y = (float(p) for p in parts)
        except ValueError:
            raise ValueError(f"{where}:{k}: expected x,y, got {line!r}") from None
        points.append((x, y))
    if len(points) > MAX_VERTICES:
        raise ValueError(f"{where}: {len(points)} vertices, at most {MAX_VERTICES} allowed")
    return ZoneFile(unit, shape, zone_set, zone, np.array(points, dtype=np.float64))
