"""Check 1, integrity: the folder's files belong together and stay within the model.

- machine.yaml, fields.json and lookup.json have the sha256 the certificate names;
- every format is the expected one, and every fact the files repeat from machine.yaml
  (scanner pose and beams, margin, error, joint grid, selection, outside policy, the
  certificate's inputs) agrees with machine.yaml (the scanner and grid comparison is
  fieldc.outdir.agreement's, which the runtime runs too);
- the field count is within machine.yaml's and the model's limit, every distance is a
  whole millimetre within the model's range, every lookup cell names an existing field.

The result is the list of problems and, when the files are sound enough to be checked
geometrically, the build as arrays (Build) for the other checks.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from fieldc.machine import Machine
from fieldc.outdir.agreement import (
    fields_mismatches,
    grid_counts,
    lookup_mismatches,
    same_number,
)
from fieldc.verify.folder import Folder

HASHED = ("machine.yaml", "fields.json", "lookup.json")


@dataclass(frozen=True)
class Build:
    """A build as verify checks it.

    distances_mm: (n_fields, n_beams) int64, 0 = no field on that beam;
    counts: (n_joints,) cells per joint; field_of_cell: (n_cells,) int64, C order;
    fallback: the field for poses outside the box, or None;
    widen_deg: (n_joints,) degrees every cell is widened by (max_speed * latency);
    proved_claim: the certificate's "proved".
    """

    machine: Machine
    distances_mm: np.ndarray
    counts: tuple[int, ...]
    field_of_cell: np.ndarray
    fallback: int | None
    widen_deg: np.ndarray
    method: str
    proved_claim: bool

    @property
    def n_fields(self) -> int:
        return int(self.distances_mm.shape[0])


def check_integrity(folder: Folder) -> tuple[list[str], Build | None]:
    problems = list(folder.problems)
    cert = folder.certificate
    method, proved = "?", False
    if cert is not None:
        method, proved = _certificate(folder, cert, problems)
    m = folder.machine
    if m is None or folder.fields is None or folder.lookup is None:
        return problems, None
    paper = method == "paper"
    distances = _fields(m, folder.fields, paper, problems)
    lookup = _lookup(m, folder.lookup, None if distances is None else len(distances), problems)
    if cert is not None:
        _inputs(m, cert, paper, None if distances is None else len(distances), problems)
    if distances is None or lookup is None:
        return problems, None
    counts, field_of_cell, fallback = lookup
    latency = float(m.switching.latency_s)
    speeds = [j.max_speed_deg_s for j in m.arm.joints]
    if latency > 0 and None in speeds:
        missing = [j.name for j in m.arm.joints if j.max_speed_deg_s is None]
        problems.append(
            f"integrity: machine.yaml: switching.latency is {latency:g} s but "
            f"{', '.join(missing)} has no max_speed: the cells' widening is unknown"
        )
    widen = np.array([(s or 0.0) * latency for s in speeds], dtype=np.float64)
    build = Build(
        machine=m,
        distances_mm=distances,
        counts=counts,
        field_of_cell=field_of_cell,
        fallback=fallback,
        widen_deg=widen,
        method=method,
        proved_claim=proved,
    )
    return problems, build


def sha256(data: bytes) -> str:
    return "sha256:" + hashlib.sha256(data).hexdigest()


def _certificate(folder: Folder, cert: dict, problems: list[str]) -> tuple[str, bool]:
    where = "integrity: certificate.json"
    if cert.get("format") != "fieldc.certificate/1":
        problems.append(
            f"{where}: format is {cert.get('format')!r}, expected 'fieldc.certificate/1'"
        )
    method = cert.get("method")
    if method not in ("fieldc", "paper"):
        problems.append(f"{where}: method is {method!r}, expected 'fieldc' or 'paper'")
    proved = cert.get("proved")
    if proved is not True:
        problems.append(
            f"integrity: certificate.json: proved is {json_text(proved)} (method "
            f"{method}): the build claims no coverage, so it cannot pass verification"
        )
    hashes = cert.get("hashes")
    if not isinstance(hashes, dict):
        problems.append(f"{where}: hashes missing")
        hashes = {}
    for name in HASHED:
        want = hashes.get(name)
        got = sha256(folder.raw[name])
        if want != got:
            what = "no hash recorded" if want is None else "sha256 does not match the certificate"
            problems.append(
                f"integrity: {name}: {what} (changed or truncated after the build; "
                f"recorded {want}, found {got})"
            )
    return str(method), proved is True


def json_text(value: object) -> str:
    return {True: "true", False: "false", None: "null"}.get(value, repr(value))  # type: ignore[call-overload]


def _fields(m: Machine, doc: dict, paper: bool, problems: list[str]) -> np.ndarray | None:
    where = "integrity: fields.json"
    sc = m.scanner
    if doc.get("format") != "fieldc.fields/1":
        problems.append(f"{where}: format is {doc.get('format')!r}, expected 'fieldc.fields/1'")
    problems.extend(f"integrity: {x.file}: {x.text}" for x in fields_mismatches(m, doc, paper))
    fields = doc.get("fields")
    if not isinstance(fields, list) or not fields:
        problems.append(f"{where}: fields missing or empty")
        return None
    limit = sc.model.max_fields(sc.selection)
    if len(fields) > m.fields.count:
        problems.append(
            f"{where}: {len(fields)} fields, more than machine.yaml's fields.count {m.fields.count}"
        )
    if limit is not None and len(fields) > limit:
        problems.append(
            f"{where}: {len(fields)} fields, more than the {sc.model.name} holds with "
            f"selection {sc.selection} ({limit})"
        )
    rows = []
    max_mm = sc.model.field_range_m * 1000.0  # a safety scanner: its protective range
    ok = True
    for k, f in enumerate(fields):
        d = f.get("distances_mm") if isinstance(f, dict) else None
        if not isinstance(f, dict) or f.get("index") != k:
            problems.append(f"{where}: fields[{k}]: index is not {k}")
        if not isinstance(d, list) or len(d) != sc.beams:
            n = len(d) if isinstance(d, list) else "no"
            problems.append(f"{where}: fields[{k}].distances_mm: {n} values, expected {sc.beams}")
            ok = False
            continue
        bad = [i for i, x in enumerate(d) if not isinstance(x, int) or isinstance(x, bool)]
        if bad:
            problems.append(
                f"{where}: fields[{k}].distances_mm[{bad[0]}]: {d[bad[0]]!r} is not a whole "
                "number of millimetres"
            )
            ok = False
            continue
        row = np.array(d, dtype=np.int64)
        out = np.flatnonzero((row < 0) | (row > max_mm))
        if len(out):
            i = int(out[0])
            problems.append(
                f"{where}: fields[{k}].distances_mm[{i}] = {row[i]} mm is outside the "
                f"{sc.model.name}'s range 0 .. {max_mm:.0f} mm"
            )
        rows.append(row)
    return np.stack(rows) if ok else None


def _lookup(
    m: Machine, doc: dict, n_fields: int | None, problems: list[str]
) -> tuple[tuple[int, ...], np.ndarray, int | None] | None:
    where = "integrity: lookup.json"
    if doc.get("format") != "fieldc.lookup/1":
        problems.append(f"{where}: format is {doc.get('format')!r}, expected 'fieldc.lookup/1'")
    found = lookup_mismatches(m, doc)
    problems.extend(f"integrity: {x.file}: {x.text}" for x in found)
    grid_ok = not any(x.grid for x in found)
    counts = grid_counts(m)
    outside = doc.get("outside")
    fallback = None
    if isinstance(outside, dict) and outside.get("policy") == m.outside:
        fb = outside.get("field")
        if m.outside == "fallback":
            if not isinstance(fb, int) or n_fields is None or not 0 <= fb < n_fields:
                problems.append(f"{where}: outside.field is {fb!r}, expected an existing field")
            else:
                fallback = fb
        elif fb is not None:
            problems.append(f"{where}: outside.field is {fb!r} with policy stop, expected null")
    cells = doc.get("field_of_cell")
    total = int(np.prod(counts))
    if not isinstance(cells, list) or len(cells) != total:
        n = len(cells) if isinstance(cells, list) else "no"
        problems.append(f"{where}: field_of_cell has {n} entries, the grid has {total} cells")
        return None
    kinds = set(map(type, cells))  # the same test as per value, once per type: 770k values
    if not all(issubclass(t, int) and not issubclass(t, bool) for t in kinds):
        problems.append(f"{where}: field_of_cell holds values that are not field indices")
        return None
    field_of_cell = np.array(cells, dtype=np.int64)
    if n_fields is not None:
        bad = np.flatnonzero((field_of_cell < 0) | (field_of_cell >= n_fields))
        if len(bad):
            k = int(bad[0])
            problems.append(
                f"{where}: field_of_cell[{k}] (cell {_cell_name(m, counts, k)}) names field "
                f"{field_of_cell[k]}, but there are {n_fields} fields"
                + (f" ({len(bad)} such cells)" if len(bad) > 1 else "")
            )
            return None
    if not grid_ok:
        return None
    return tuple(counts), field_of_cell, fallback


def _cell_name(m: Machine, counts: list[int] | tuple[int, ...], k: int) -> str:
    idx = np.unravel_index(k, tuple(counts))
    parts = []
    for j, i in zip(m.arm.joints, idx, strict=True):
        lo = j.min_deg + int(i) * j.step_deg
        hi = min(lo + j.step_deg, j.max_deg)
        parts.append(f"{j.name} {lo:g}..{hi:g}")
    return ", ".join(parts)


def _inputs(m: Machine, cert: dict, paper: bool, n_fields: int | None, problems: list[str]) -> None:
    where = "integrity: certificate.json"
    inp = cert.get("inputs")
    if not isinstance(inp, dict):
        problems.append(f"{where}: inputs missing")
        return
    f = m.fields
    numbers = {
        "margin_m": ("fields.margin", float(f.margin_m)),
        "tolerance_m": ("fields.tolerance", float(f.tolerance_m)),
        "latency_s": ("switching.latency", float(m.switching.latency_s)),
    }
    if not paper:
        numbers["measurement_error_m"] = ("fields.measurement_error", float(f.measurement_error_m))
    for key, (yaml_key, want) in numbers.items():
        if not same_number(inp.get(key), want):
            problems.append(
                f"{where}: inputs.{key} is {inp.get(key)}, machine.yaml {yaml_key} is {want:g}"
            )
    texts: dict[str, object] = {
        "outside": m.outside,
        "clustering": "kmeans" if paper else m.clustering.method,
        "seed": m.clustering.seed,
    }
    if not paper:
        texts["footprint"] = f.footprint
    for key, value in texts.items():
        if inp.get(key) != value:
            problems.append(
                f"{where}: inputs.{key} is {inp.get(key)!r}, machine.yaml says {value!r}"
            )
    speeds = [j.max_speed_deg_s for j in m.arm.joints]
    got = inp.get("max_speed_deg_s")
    if not (
        isinstance(got, list)
        and len(got) == len(speeds)
        and all(
            (g is None and s is None) or (s is not None and same_number(g, s))
            for g, s in zip(got, speeds, strict=True)
        )
    ):
        problems.append(f"{where}: inputs.max_speed_deg_s is {got}, machine.yaml says {speeds}")
    cf = cert.get("fields")
    if n_fields is not None and (not isinstance(cf, list) or len(cf) != n_fields):
        n = len(cf) if isinstance(cf, list) else "no"
        problems.append(f"{where}: {n} fields listed, fields.json has {n_fields}")
