"""The machine-file reference table, from the loader's own definitions.

When fieldc.machine.schema exists (its `KEYS: tuple[KeySpec, ...]`, one KeySpec per key
with path, kind, unit, default, bounds and description), the table is drawn from it.
Until then it is drawn from the key tuples the loader checks against
(fieldc/machine/check.py: TOP_KEYS, ARM_KEYS, JOINT_KEYS, ...) with the descriptions
below; tests/docs/test_docs_generated.py checks that both name exactly the same keys, so
a key added to the loader and not described here fails the tests.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from docsgen.text import cell


@dataclass(frozen=True)
class Row:
    path: str  # arm.joints[i].range
    kind: str  # what is written: number, [x, y], name, ...
    unit: str  # m, deg, s, "" for none
    default: str | None  # None: required
    bounds: str  # what values are accepted
    description: str


# Descriptions of the keys in check.py's *_KEYS tuples (used without schema.py).
FALLBACK: tuple[Row, ...] = (
    Row(
        "name",
        "name",
        "",
        None,
        "letters, digits, `_` and `-`, starting with a letter or "
        "`_`, at most 64 characters (no `/`, `..` or spaces)",
        "Names the output folder `out/<name>/`.",
    ),
    Row("arm", "mapping", "", None, "", "The arm: a planar chain of revolute joints."),
    Row("arm.base", "[x, y]", "m", "[0, 0]", "", "Position of the first arm joint in the plane."),
    Row(
        "arm.joints",
        "list of joints",
        "",
        None,
        "at least one",
        "The chain of revolute joints, base to tool.",
    ),
    Row(
        "arm.joints[i].name",
        "name",
        "",
        None,
        "unique among the joints; same characters as `name`",
        "The joint's name, used in messages, the lookup and the report.",
    ),
    Row(
        "arm.joints[i].range",
        "[min, max]",
        "deg",
        None,
        "`min <= max`",
        "Joint angles covered, inclusive. Joint 0's angle is link 0's absolute angle; "
        "joint i > 0 is relative to link i-1.",
    ),
    Row(
        "arm.joints[i].step",
        "number",
        "deg",
        None,
        "> 0, at most `max - min` (any value if `min == max`: one cell)",
        "Width of a lookup cell. The last cell may be narrower.",
    ),
    Row(
        "arm.joints[i].max_speed",
        "number",
        "deg/s",
        "none",
        "> 0; required on every joint when `switching.latency > 0`",
        "Fastest joint motion.",
    ),
    Row(
        "arm.joints[i].link",
        "mapping",
        "",
        None,
        "`length`, and one of `width` or `outline`",
        "The link from this joint to the next: its length and its body.",
    ),
    Row(
        "arm.joints[i].link.length",
        "number",
        "m",
        None,
        "> 0",
        "Distance from this joint to the next along the link's x axis.",
    ),
    Row(
        "arm.joints[i].link.width",
        "number",
        "m",
        "one of width/outline",
        "> 0",
        "Capsule body: the segment (0,0)-(length,0) thickened by width/2.",
    ),
    Row(
        "arm.joints[i].link.outline",
        "list of [x, y]",
        "m",
        "one of width/outline",
        "at least 3 points, simple (no crossing or touching edges), non-zero area, either "
        "orientation; a repeated first point at the end is accepted and dropped",
        "Polygon body in the link frame (origin at the joint, x towards the next joint).",
    ),
    Row("scanner", "mapping", "", None, "", "The laser scanner beside the arm."),
    Row(
        "scanner.model",
        "text",
        "",
        None,
        "one of the [catalog](scanners.md)",
        "The scanner model: angles, resolutions, range, field count, errors.",
    ),
    Row("scanner.position", "[x, y]", "m", None, "", "Where the scanner sits in the plane."),
    Row("scanner.rotation", "number", "deg", "0", "", "Plane angle of device angle 0."),
    Row(
        "scanner.mirrored",
        "true or false",
        "",
        "false",
        "",
        "Mounted upside down: device angle a is at plane angle `rotation - a`.",
    ),
    Row(
        "scanner.resolution",
        "number",
        "deg",
        "0.5 if the model offers it, else its finest",
        "one the model offers (`0.3333` or `0.333333` name 1/3)",
        "Angular step between beams.",
    ),
    Row(
        "scanner.fov",
        "[start, end]",
        "deg (device)",
        "the model's device angles",
        "within the model's angles, `start < end`, both on the model's beam grid "
        "(`angle_min + k * resolution`, within 1e-6 deg; values are snapped onto it)",
        "First and last beam.",
    ),
    Row(
        "scanner.selection",
        "`host`, `inputs` or `telegram`",
        "",
        "`host` if offered, else the model's first",
        "as the model offers",
        "How fields are chosen at run time: `host` (all fields evaluated at once, LFErec), "
        "`inputs` or `telegram`.",
    ),
    Row("fields", "mapping", "", "all defaults", "", "The fields fieldc makes."),
    Row(
        "fields.count",
        "integer",
        "",
        "10, or the model's limit for the selection if lower",
        ">= 1, at most what the model and selection allow (LMS1xx: 10 with host, 4 with "
        "inputs; LMS511: 10; TiM781: 16)",
        "At most this many fields.",
    ),
    Row(
        "fields.margin",
        "number",
        "m",
        "0.25",
        ">= 0",
        "The arm is dilated by this in every direction.",
    ),
    Row(
        "fields.measurement_error",
        "number",
        "m",
        "the model's (`error_m` in the catalog)",
        ">= 0",
        "Added along each beam.",
    ),
    Row(
        "fields.footprint",
        "`wedge` or `ray`",
        "",
        "wedge",
        "",
        "`wedge`: everything within resolution/2 of a beam counts (sound between beams); "
        "`ray`: the beam's angle only (the paper's).",
    ),
    Row(
        "fields.tolerance",
        "number",
        "m",
        "0.02",
        "> 0",
        "Fields exceed the exact envelope by at most this.",
    ),
    Row("clustering", "mapping", "", "all defaults", "", "How cells are grouped into fields."),
    Row(
        "clustering.method",
        "`refine` or `kmeans`",
        "",
        "refine",
        "",
        "The smallest mean field area our search finds, or k-means on the centre of mass "
        "(the paper's). `fieldc build --method paper` always uses `kmeans`.",
    ),
    Row(
        "clustering.seed",
        "integer",
        "",
        "0",
        "0 .. 4294967295",
        "Seed of the clustering; same seed, same bytes.",
    ),
    Row(
        "clustering.workload",
        "path",
        "",
        "none",
        "an existing file, relative to the machine file",
        "CSV of recorded joint angles (a header of joint names, one pose per "
        "row, degrees); weights `refine`'s objective.",
    ),
    Row("switching", "mapping", "", "all defaults", "", "How the field is switched."),
    Row(
        "switching.latency",
        "number",
        "s",
        "0",
        ">= 0",
        "Time the scanner/controller takes to change field; cells are widened by "
        "`max_speed * latency`.",
    ),
    Row(
        "outside",
        "`stop` or `fallback`",
        "",
        "stop",
        "`fallback` needs `fields.count >= 2`",
        "Poses outside the joint box: stop, or a reserved field covering the whole box.",
    ),
)

# which key tuple of check.py holds the keys under each mapping key path
SECTIONS = {
    "": "TOP_KEYS",
    "arm": "ARM_KEYS",
    "arm.joints[i]": "JOINT_KEYS",
    "arm.joints[i].link": "LINK_KEYS",
    "scanner": "SCANNER_KEYS",
    "fields": "FIELDS_KEYS",
    "clustering": "CLUSTERING_KEYS",
    "switching": "SWITCHING_KEYS",
}


def loader_key_paths() -> list[str]:
    """Every key path the loader accepts, from check.py's key tuples."""
    check = importlib.import_module("fieldc.machine.check")
    paths = []
    for prefix, tuple_name in SECTIONS.items():
        for key in getattr(check, tuple_name):
            paths.append(f"{prefix}.{key}" if prefix else key)
    return paths


def schema_rows() -> tuple[Row, ...] | None:
    """The rows of fieldc.machine.schema.KEYS, or None where that module does not exist."""
    try:
        schema = importlib.import_module("fieldc.machine.schema")
    except ModuleNotFoundError:
        return None
    return tuple(
        Row(k.path, k.kind, k.unit, k.default, k.bounds, k.description) for k in schema.KEYS
    )


def rows() -> tuple[Row, ...]:
    from_schema = schema_rows()
    return from_schema if from_schema is not None else FALLBACK


def reference_table() -> str:
    out = ["| key | value | unit | default | accepted | meaning |", "|---|---|---|---|---|---|"]
    for r in rows():
        default = "**required**" if r.default is None else cell(r.default)
        out.append(
            f"| `{r.path}` | {cell(r.kind)} | {cell(r.unit)} | {default} | {cell(r.bounds)} "
            f"| {cell(r.description)} |"
        )
    return "\n".join(out)
