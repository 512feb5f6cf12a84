"""The search space of `fieldc mounts` (docs/mounts.md): where the scanner may go.

Written as a `mounts:` section, either in the machine file itself or alone in a search
file (`--search`), and checked like the machine file: every problem located as
file:line:col with its key path, what was expected and what arrived.

```yaml
mounts:
  position:                 # a grid of x and y ...
    x: {from: -1.5, to: -0.3, step: 0.2}    # metres, plane frame; or a list [-1.2, -0.9]
    y: [1.4, 1.6, 1.8]
  # points: [[-0.9, 1.6], [-1.1, 1.8]]      # ... or a list of points (not both)
  rotation: {from: -110, to: -70, step: 10} # degrees; default: the machine's
  mirrored: [false, true]                   # default: the machine's
  model: [LMS151, LMS111]                   # default: the machine's
  resolution: [0.5]                         # degrees; default: the machine's
  coarsen: 2                                # the estimate's grid: each joint's step times this
  # with slew (docs/slewing.md): the scanner searched, and its scan plane's offset
  # scanner: left                           # a name of scanners:; default: the first
  # offset: {from: 0.9, to: 1.5, step: 0.2} # metres (w); default: the scanner's own
```
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fieldc.catalog import MODELS
from fieldc.errors import InputError, Problem
from fieldc.machine.check import _read_bytes
from fieldc.machine.model import Machine
from fieldc.machine.values import POSITIVE, Bound, Reader, got
from fieldc.machine.yamlmarks import Marked, load_marked

MOUNTS_KEYS = (
    "position", "points", "scanner", "offset", "rotation", "mirrored", "model", "resolution",
    "coarsen",
)  # fmt: skip
POSITION_KEYS = ("x", "y")
RANGE_KEYS = ("from", "to", "step")
MAX_CANDIDATES = 100_000
MAX_VALUES = 10_000  # values of one axis
SNAP = 1e-9  # a range's last value within this share of a step of `to` is kept


@dataclass(frozen=True)
class SearchSpace:
    """The axes of the search; the candidates are their product (fieldc.mounts.candidates).

    points_m: the positions ((x, y) metres), the x-y grid in x-major order or the list.
    grid_shape: (n_x, n_y) when the positions are a grid, else None.
    rotations_deg, mirrored, models, resolutions_deg: None = the machine's own value.
    offsets_m: the scan plane's lateral positions w (slewing machines only); None = the
    scanner's own. scanner: the name of the scanner searched (a machine with a
    `scanners:` list); None = the first.
    coarsen: the estimate's grid has each joint's step times this (>= 1).
    source: where the section was read (file name), for messages and the report.
    """

    points_m: tuple[tuple[float, float], ...]
    grid_shape: tuple[int, int] | None
    rotations_deg: tuple[float, ...] | None = None
    mirrored: tuple[bool, ...] | None = None
    models: tuple[str, ...] | None = None
    resolutions_deg: tuple[float, ...] | None = None
    coarsen: float = 2.0
    source: str = ""
    offsets_m: tuple[float, ...] | None = None
    scanner: str | None = None

    @property
    def size(self) -> int:
        return len(self.points_m) * math.prod(
            len(axis) if axis is not None else 1
            for axis in (
                self.offsets_m,
                self.rotations_deg,
                self.mirrored,
                self.models,
                self.resolutions_deg,
            )
        )


def load_search(
    machine_path: str, search_path: str | None, machine: Machine | None = None
) -> tuple[SearchSpace, str]:
    """The search space from search_path (a file with a `mounts:` section), or from the
    machine file's own `mounts:` section. Returns (space, the search file's text, "" when
    it is the machine file's section). With machine, the keys that depend on it (scanner,
    offset) are checked against it."""
    path = search_path or machine_path
    text = _read_text(path)
    space = check_search_text(text, path, in_machine=search_path is None, machine=machine)
    return space, ("" if search_path is None else text)


def check_search_text(
    text: str, path: str, in_machine: bool = False, machine: Machine | None = None
) -> SearchSpace:
    """Check the `mounts:` section in text (a search file, or the machine file when
    in_machine: other top-level keys are the machine checker's). With machine (checked):
    `offset` only when it slews, `scanner` one of its `scanners:` names."""
    root, problems = load_marked(text, path)
    reader = _SearchReader(path, machine)
    reader.problems.extend(problems)
    space = None
    if root is None or not root.is_mapping or "mounts" not in root.value:
        where = "the machine file has no mounts: section (or give --search FILE)"
        if not in_machine:
            where = "expected a search file: a mapping with a mounts: section"
        line, col = (root.line, root.col) if root is not None else (None, None)
        reader.problems.append(Problem(path, line, col, "mounts", where))
    else:
        if not in_machine:
            reader.mapping(root, "", ("mounts",), required=("mounts",))
        space = reader.section(root.value["mounts"])
    if reader.problems:
        ordered = sorted(reader.problems, key=lambda p: (p.line or 0, p.col or 0))
        raise InputError(list(ordered))
    assert space is not None, "a check refused a value without saying why (a bug)"
    return space


def _read_text(path: str) -> str:
    data = _read_bytes(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            Problem(path, None, None, "", f"not UTF-8 text: byte 0x{data[exc.start]:02x}")
        ) from None


class _SearchReader(Reader):
    def __init__(self, path: str, machine: Machine | None = None):
        super().__init__(path)
        self.machine = machine

    def section(self, node: Marked) -> SearchSpace | None:
        m = self.mapping(node, "mounts", MOUNTS_KEYS)
        if m is None:
            return None
        if ("position" in m) == ("points" in m):
            self.add(
                node,
                "mounts",
                "give the positions either as position: {x: ..., y: ...} (a grid) or as "
                "points: [[x, y], ...] (a list), exactly one of them",
            )
            return None
        grid_shape: tuple[int, int] | None = None
        points: list[tuple[float, float]] | None = None
        if "position" in m:
            pm = self.mapping(m["position"], "mounts.position", POSITION_KEYS, POSITION_KEYS)
            if pm is not None and len(pm) == 2:
                xs = self.axis(pm["x"], "mounts.position.x", "metres")
                ys = self.axis(pm["y"], "mounts.position.y", "metres")
                if xs is not None and ys is not None:
                    points = [(x, y) for x in xs for y in ys]
                    grid_shape = (len(xs), len(ys))
        else:
            points = self.points(m["points"])
        scanner = self.scanner_name(m)
        offsets = self.offset_axis(m)
        rotations = self.opt_axis(m, "rotation", "degrees")
        mirrored = self.opt_list(m, "mirrored", lambda n, k: self.boolean(n, k), "true or false")
        models = self.opt_list(m, "model", self.model, "scanner models")
        resolutions = self.opt_list(
            m, "resolution", lambda n, k: self.number(n, k, POSITIVE), "degrees"
        )
        coarsen = 2.0
        if "coarsen" in m:
            coarsen = self.number(m["coarsen"], "mounts.coarsen", Bound(ge=1.0, le=1000.0))  # type: ignore[assignment]
        axes = (offsets, rotations, mirrored, models, resolutions)
        if points is None or scanner is False or coarsen is None or any(a is False for a in axes):
            return None
        assert points is not None
        space = SearchSpace(
            points_m=tuple(points),
            grid_shape=grid_shape,
            rotations_deg=rotations,  # type: ignore[arg-type]
            mirrored=mirrored,  # type: ignore[arg-type]
            models=models,  # type: ignore[arg-type]
            resolutions_deg=resolutions,  # type: ignore[arg-type]
            coarsen=float(coarsen),
            source=self.path,
            offsets_m=offsets,  # type: ignore[arg-type]
            scanner=scanner,  # type: ignore[arg-type]
        )
        if space.size > MAX_CANDIDATES:
            self.add(
                node,
                "mounts",
                f"the search has {space.size:,} candidates, more than the limit of "
                f"{MAX_CANDIDATES:,}; use larger steps or fewer values",
            )
            return None
        return space

    def scanner_name(self, m: dict[str, Marked]) -> str | None | bool:
        """`scanner`: a name of the machine's `scanners:` list (None when not given;
        False when refused)."""
        if "scanner" not in m:
            return None
        node = m["scanner"]
        machine = self.machine
        if machine is None:  # checked when the machine is at hand
            name = self.identifier(node, "mounts.scanner", "a scanner name")
            return False if name is None else name
        if not machine.scanners:
            self.add(
                node,
                "mounts.scanner",
                "only used with a scanners: list (it names the scanner the search moves); "
                "this machine has one scanner: remove mounts.scanner",
            )
            return False
        names = tuple(s.name for s in machine.scanners)
        name = self.choice(node, "mounts.scanner", names, " (a name of the machine's scanners)")
        return False if name is None else name

    def offset_axis(self, m: dict[str, Marked]):
        """`offset`: the scan plane's w (metres), only for a machine with slew."""
        if "offset" not in m:
            return None
        if self.machine is not None and self.machine.slew is None:
            self.add(
                m["offset"],
                "mounts.offset",
                "only used with a slew section (the lateral position w of the scan plane of "
                "the slewing model); add slew to the machine or remove mounts.offset",
            )
            return False
        return self.opt_axis(m, "offset", "metres")

    def axis(self, node: Marked, key: str, unit: str) -> tuple[float, ...] | None:
        """A list of numbers, or {from, to, step}: from, from + step, ... up to to."""
        if node.bad:
            return None
        if node.is_sequence:
            return self.values(node, key, lambda n, k: self.number(n, k), unit)  # type: ignore[return-value]
        if not node.is_mapping:
            self.add(
                node,
                key,
                f"expected a list of numbers ({unit}) or {{from, to, step}}, got {got(node)}",
            )
            return None
        r = self.mapping(node, key, RANGE_KEYS, RANGE_KEYS)
        if r is None or len(r) != 3:
            return None
        lo = self.number(r["from"], f"{key}.from")
        hi = self.number(r["to"], f"{key}.to")
        step = self.number(r["step"], f"{key}.step", POSITIVE)
        if lo is None or hi is None or step is None:
            return None
        if hi < lo:
            self.add(
                r["to"],
                f"{key}.to",
                f"expected a number >= from ({r['from'].text}), got {r['to'].text}",
            )
            return None
        n = math.floor((hi - lo) / step + SNAP) + 1
        if n > MAX_VALUES:
            self.add(
                r["step"], f"{key}.step", f"the range has {n:,} values, more than {MAX_VALUES:,}"
            )
            return None
        # rounded to 12 digits: 0.1 steps give 0.3, not 0.30000000000000004
        return tuple(round(lo + k * step, 12) + 0.0 for k in range(n))

    def opt_axis(self, m: dict[str, Marked], name: str, unit: str):
        if name not in m:
            return None
        node = m[name]
        if not node.bad and not node.is_sequence and not node.is_mapping:
            node = Marked([node], node.line, node.col)  # a single value
        out = self.axis(node, f"mounts.{name}", unit)
        return False if out is None else out

    def opt_list(self, m: dict[str, Marked], name: str, read, what: str):
        if name not in m:
            return None
        node = m[name]
        if not node.bad and not node.is_sequence and not node.is_mapping:
            node = Marked([node], node.line, node.col)
        out = self.values(node, f"mounts.{name}", read, what)
        return False if out is None else out

    def values(self, node: Marked, key: str, read, what: str) -> tuple | None:
        if node.bad:
            return None
        if not node.is_sequence or not node.value:
            self.add(node, key, f"expected a non-empty list of {what}, got {got(node)}")
            return None
        out = [read(item, f"{key}[{i}]") for i, item in enumerate(node.value)]
        if any(v is None for v in out):
            return None
        seen: dict = {}
        for i, (v, item) in enumerate(zip(out, node.value, strict=True)):
            if v in seen:
                self.add(
                    item, f"{key}[{i}]", f"duplicate value {item.text} (also {key}[{seen[v]}])"
                )
                return None
            seen[v] = i
        if len(out) > MAX_VALUES:
            self.add(node, key, f"expected at most {MAX_VALUES:,} values, got {len(out):,}")
            return None
        return tuple(out)

    def points(self, node: Marked) -> list[tuple[float, float]] | None:
        key = "mounts.points"
        out = self.values(
            node,
            key,
            lambda n, k: _tuple(self.numbers(n, k, 2, "[x, y] in metres")),
            "points [x, y]",
        )
        return None if out is None else list(out)

    def model(self, node: Marked, key: str) -> str | None:
        return self.choice(node, key, tuple(MODELS), " (a known scanner model)")


def _tuple(v):
    return None if v is None else (v[0], v[1])
