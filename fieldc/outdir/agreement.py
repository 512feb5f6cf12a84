"""The facts fields.json and lookup.json repeat from machine.yaml, compared with it.

A folder whose files all have the sha256 its certificate records can still be wrong:
anyone can rewrite a file and its hash. These facts are cheap to compare with machine.yaml
(no geometry), and a disagreement means the files are not what the build of that machine
wrote: a lookup whose grid reaches boom 170 deg must never answer for a machine whose boom
ends at 80. `fieldc verify`'s integrity check and the runtime (select, monitor, export-c)
run the same comparison, each reporting it its own way.

Every mismatch is (file, text), text as "<key> is <found>, machine.yaml says <expected>".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fieldc.machine import Machine


@dataclass(frozen=True)
class Mismatch:
    file: str  # "fields.json" or "lookup.json"
    text: str  # "joints[0].max_deg is 170.0, machine.yaml says 80"
    grid: bool = False  # the lookup's cell grid (joints, min, max, step, cells) differs


def cells_of(min_deg: float, max_deg: float, step_deg: float) -> int:
    """Cells of one joint: [min + k step, min(min + (k+1) step, max)], the last non-empty
    (a remainder below 1e-9 step is no cell); at least 1."""
    if max_deg <= min_deg:
        return 1
    return max(1, math.ceil((max_deg - min_deg) / step_deg - 1e-9))


def grid_counts(m: Machine) -> tuple[int, ...]:
    """Cells per joint of machine m's lookup grid."""
    return tuple(cells_of(j.min_deg, j.max_deg, j.step_deg) for j in m.arm.joints)


def same_number(a: object, b: float, tol: float = 1e-9) -> bool:
    """a is a JSON number (not a boolean) within tol (relative and absolute) of b."""
    return (
        isinstance(a, (int, float))
        and not isinstance(a, bool)
        and math.isclose(float(a), b, rel_tol=tol, abs_tol=tol)
    )


def fields_mismatches(m: Machine, doc: dict, paper: bool) -> list[Mismatch]:
    """fields.json's machine name, scanner and margin against machine.yaml. A `paper`
    build (the paper's method) records no footprint and no measurement error."""
    out: list[Mismatch] = []

    def say(text: str) -> None:
        out.append(Mismatch("fields.json", text))

    sc = m.scanner
    if doc.get("machine") != m.name:
        say(f"machine is {doc.get('machine')!r}, machine.yaml says {m.name!r}")
    s = doc.get("scanner")
    if not isinstance(s, dict):
        say("scanner missing")
        s = {}
    res = float(sc.resolution_deg)
    wedge_deg = res if m.fields.footprint == "wedge" else 0.0
    expect = {
        "rotation_deg": float(sc.rotation_deg),
        "start_deg": float(sc.fov_deg[0]),
        "resolution_deg": res,
        "footprint_deg": 0.0 if paper else wedge_deg,
        "measurement_error_m": 0.0 if paper else float(m.fields.measurement_error_m),
    }
    if s.get("model") != sc.model.name:
        say(f"scanner.model is {s.get('model')!r}, machine.yaml says {sc.model.name!r}")
    pos = s.get("position")
    if not (
        isinstance(pos, list)
        and len(pos) == 2
        and all(same_number(p, float(q)) for p, q in zip(pos, sc.position_m, strict=True))
    ):
        say(f"scanner.position is {pos}, machine.yaml says {list(sc.position_m)}")
    if s.get("mirrored") is not bool(sc.mirrored):
        say(f"scanner.mirrored is {s.get('mirrored')}, machine.yaml says {sc.mirrored}")
    if s.get("beams") != sc.beams:
        say(f"scanner.beams is {s.get('beams')}, machine.yaml makes {sc.beams}")
    for key, want in expect.items():
        if not same_number(s.get(key), want):
            say(f"scanner.{key} is {s.get(key)}, machine.yaml makes {want:g}")
    if not same_number(doc.get("margin_m"), float(m.fields.margin_m)):
        say(
            f"margin_m is {doc.get('margin_m')}, machine.yaml fields.margin is "
            f"{m.fields.margin_m:g}"
        )
    return out


def lookup_mismatches(m: Machine, doc: dict) -> list[Mismatch]:
    """lookup.json's grid (joint names, min, max, step, cells), selection and outside
    policy against machine.yaml. Mismatches of the grid itself have grid=True."""
    out: list[Mismatch] = []

    def say(text: str, grid: bool = False) -> None:
        out.append(Mismatch("lookup.json", text, grid))

    joints = doc.get("joints")
    arm = m.arm.joints
    if not isinstance(joints, list) or len(joints) != len(arm):
        n = len(joints) if isinstance(joints, list) else "no"
        say(f"{n} joints, machine.yaml has {len(arm)}", grid=True)
        joints = []
    for k, (doc_j, j) in enumerate(zip(joints, arm, strict=False)):
        if not isinstance(doc_j, dict):
            say(f"joints[{k}] is not an object", grid=True)
            continue
        if doc_j.get("name") != j.name:
            say(f"joints[{k}].name is {doc_j.get('name')!r}, machine.yaml says {j.name!r}")
        for key, want in (("min_deg", j.min_deg), ("max_deg", j.max_deg), ("step_deg", j.step_deg)):
            if not same_number(doc_j.get(key), float(want)):
                say(f"joints[{k}].{key} is {doc_j.get(key)}, machine.yaml says {want:g}", True)
        n = cells_of(j.min_deg, j.max_deg, j.step_deg)
        if doc_j.get("cells") != n:
            say(f"joints[{k}].cells is {doc_j.get('cells')}, the grid has {n}", grid=True)
    sel = doc.get("selection")
    if sel is not None and sel != m.scanner.selection:
        say(f"selection is {sel!r}, machine.yaml says {m.scanner.selection!r}")
    outside = doc.get("outside")
    if not isinstance(outside, dict) or outside.get("policy") != m.outside:
        got = outside.get("policy") if isinstance(outside, dict) else outside
        say(f"outside.policy is {got!r}, machine.yaml says {m.outside!r}")
    return out
