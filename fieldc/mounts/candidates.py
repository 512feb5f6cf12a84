"""Mount candidates: the machine with another `scanner` section (docs/mounts.md).

A candidate is one point of the search space's product (position, with slew the scan
plane's offset, rotation, mirrored, model, resolution). Its machine is the machine file's
text with those scanner values replaced in place (in the searched item of a `scanners:`
list when the machine has one): comments and everything else stay as written, so the candidate's
text is what a user would get by editing the file (best.yaml is one of them).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import yaml

from fieldc.machine import Machine
from fieldc.machine.values import fmt
from fieldc.mounts.space import SearchSpace


@dataclass(frozen=True)
class Candidate:
    """index: position in the search's order (the product, positions slowest);
    -1 for the machine's current mount when the search does not contain it.
    offset_m: the scan plane's w, for a machine with slew (None without).
    scanner: the searched scanner's name in a `scanners:` list ("" for `scanner:`)."""

    index: int
    x_m: float
    y_m: float
    rotation_deg: float
    mirrored: bool
    model: str
    resolution_deg: float
    offset_m: float | None = None
    scanner: str = ""

    @property
    def label(self) -> str:
        """A folder-safe name: x-0.9_y1.6_r-90_LMS151_0.5 (m for mirrored); with slew the
        plane's offset after the position: x-0.9_y1.6_w1.1_r-90_LMS151_0.5."""
        mirror = "m" if self.mirrored else ""
        plane = "" if self.offset_m is None else f"_w{fmt(self.offset_m)}"
        return (
            f"x{fmt(self.x_m)}_y{fmt(self.y_m)}{plane}_r{fmt(self.rotation_deg)}{mirror}_"
            f"{self.model}_{fmt(self.resolution_deg)}"
        )

    @property
    def view(self) -> tuple:
        """What one map of the report shows: (rotation, mirrored, model, resolution), with
        slew (offset, rotation, mirrored, model, resolution)."""
        view = (self.rotation_deg, self.mirrored, self.model, self.resolution_deg)
        return view if self.offset_m is None else (self.offset_m, *view)

    def same_mount(self, other: Candidate) -> bool:
        return self.key == other.key

    @property
    def key(self) -> tuple:
        key = (self.x_m, self.y_m, self.rotation_deg, self.mirrored, self.model,
               self.resolution_deg)  # fmt: skip
        return key if self.offset_m is None else (*key, self.offset_m)

    def as_dict(self) -> dict:
        out = {
            "label": self.label,
            "position": [self.x_m, self.y_m],
            "rotation_deg": self.rotation_deg,
            "mirrored": self.mirrored,
            "model": self.model,
            "resolution_deg": self.resolution_deg,
        }
        if self.offset_m is not None:
            out["offset_m"] = self.offset_m
        return out


def searched_scanner(machine: Machine, name: str | None = None) -> int:
    """The index in machine.all_scanners() of the scanner a search moves: the one named
    (a name of `scanners:`, checked by the search section), else the first."""
    if name is None:
        return 0
    return next(k for k, s in enumerate(machine.all_scanners()) if s.name == name)


def scanner_view(machine: Machine, name: str = "") -> Machine:
    """The machine as the searched scanner alone sees it (as the build's scanners stage
    sees each scanner): dataclasses.replace(machine, scanner=s, scanners=())."""
    if not machine.scanners:
        return machine
    k = searched_scanner(machine, name or None)
    return dataclasses.replace(machine, scanner=machine.scanners[k], scanners=())


def current_mount(machine: Machine, name: str | None = None) -> Candidate:
    """The machine's own mount of the searched scanner (name: see searched_scanner)."""
    sc = machine.all_scanners()[searched_scanner(machine, name)]
    return Candidate(
        -1,
        float(sc.position_m[0]),
        float(sc.position_m[1]),
        float(sc.rotation_deg),
        bool(sc.mirrored),
        sc.model.name,
        float(sc.resolution_deg),
        offset_m=None if machine.slew is None else float(sc.offset_m),  # type: ignore[arg-type]
        scanner=sc.name if machine.scanners else "",
    )


def candidates(space: SearchSpace, machine: Machine) -> list[Candidate]:
    """Every candidate of the space, in its order; axes left out take the machine's value."""
    now = current_mount(machine, space.scanner)
    axes = (
        space.points_m,
        space.offsets_m or (now.offset_m,),
        space.rotations_deg or (now.rotation_deg,),
        space.mirrored or (now.mirrored,),
        space.models or (now.model,),
        space.resolutions_deg or (now.resolution_deg,),
    )
    out = []
    for i, (p, off, rot, mir, model, res) in enumerate(itertools.product(*axes)):
        out.append(
            Candidate(
                i,
                float(p[0]),
                float(p[1]),
                float(rot),
                bool(mir),
                model,
                float(res),
                offset_m=None if off is None else float(off),
                scanner=now.scanner,
            )
        )
    return out


def machine_text(text: str, candidate: Candidate) -> str:
    """The machine file's text with the candidate's scanner values, edited in place.

    Values present and different are replaced where they are written (trailing comments
    kept); values missing are added as the scanner section's first keys. text must be a
    checked machine file (its scanner section a mapping; with candidate.scanner, its
    `scanners:` item of that name)."""
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    scanner = _value(root, "scanner") if not candidate.scanner else _item(root, candidate.scanner)
    assert isinstance(scanner, yaml.MappingNode), "a checked machine has a scanner mapping"
    new = {
        "model": (candidate.model, candidate.model),
        "position": (
            [candidate.x_m, candidate.y_m],
            f"[{fmt(candidate.x_m)}, {fmt(candidate.y_m)}]",
        ),
        "rotation": (candidate.rotation_deg, fmt(candidate.rotation_deg)),
        "mirrored": (candidate.mirrored, "true" if candidate.mirrored else "false"),
        "resolution": (candidate.resolution_deg, fmt(candidate.resolution_deg)),
    }
    if candidate.offset_m is not None:
        new["offset"] = (candidate.offset_m, fmt(candidate.offset_m))
    edits: list[tuple[int, int, str]] = []  # (start, end, replacement) character indices
    missing = []
    for key, (value, written) in new.items():
        node = _value(scanner, key)
        if node is None:
            missing.append(f"{key}: {written}")
        elif yaml.safe_load(text[node.start_mark.index : _end(text, node)]) != value:
            edits.append((node.start_mark.index, _end(text, node), written))
    if missing:
        first = scanner.value[0][0].start_mark
        if scanner.flow_style:
            edits.append((first.index, first.index, ", ".join(missing) + ", "))
        else:
            indent = "\n" + " " * first.column
            edits.append((first.index, first.index, indent.join(missing) + indent))
    for start, end, value in sorted(edits, reverse=True):
        text = text[:start] + value + text[end:]
    return text


def _item(root: yaml.Node | None, name: str) -> yaml.Node | None:
    """The item of the `scanners:` list named name."""
    items = _value(root, "scanners")
    if not isinstance(items, yaml.SequenceNode):
        return None
    for item in items.value:
        named = _value(item, "name")
        if isinstance(named, yaml.ScalarNode) and named.value == name:
            return item
    return None


def _value(node: yaml.Node | None, key: str) -> yaml.Node | None:
    if not isinstance(node, yaml.MappingNode):
        return None
    for k, v in node.value:
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            return v
    return None


def _end(text: str, node: yaml.Node) -> int:
    """Where the node's own text ends: a block collection's end mark lies at the next
    key, so trailing blanks and comments before it are kept."""
    end = node.end_mark.index
    if not isinstance(node, yaml.CollectionNode) or node.flow_style:
        return end
    last = node.value[-1]
    inner = last[1] if isinstance(last, tuple) else last
    return _end(text, inner)
