"""The report's tables, from the build folder's documents. Each function returns Html
parts; numbers are shown as the documents hold them (distances in mm as written, slack
as the certificate rounded it), never recomputed differently."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fieldc.machine import Machine
from fieldc.report.html import Html, code, key_values, span, swatch, table

HASHED = ("machine.yaml", "fields.json", "lookup.json")
COUNTEREXAMPLES_SHOWN = 20


def _m(value_m: float | None, digits: int = 3) -> str | None:
    return None if value_m is None else f"{value_m:.{digits}f} m"


def _fmt(value: object) -> object:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def hash_rows(certificate_doc: dict, actual: dict[str, str]) -> list[list[object]]:
    """One row per hashed file: the certificate's sha256 and whether the file has it."""
    named = certificate_doc.get("hashes") or {}
    rows = []
    for name in HASHED:
        want = named.get(name)
        have = actual.get(name)
        if want is None:
            status: object = span("bad", "not in the certificate")
        elif have is None:
            status = span("muted", "not checked")
        elif have == want:
            status = span("ok", "matches the file")
        else:
            status = span("bad", f"differs: the file has {have}")
        rows.append([code(name), Html(f'<span class="mono hash">{want}</span>'), status])
    return rows


def hashes_match(certificate_doc: dict, actual: dict[str, str]) -> bool:
    named = certificate_doc.get("hashes") or {}
    return all(named.get(n) is not None and named.get(n) == actual.get(n) for n in HASHED)


def tolerance(certificate_doc: dict, asked_m: float) -> object:
    reached = certificate_doc.get("tolerance_reached_m")
    if reached is None:
        return span("bad", "none (nothing proved)")
    text = f"{reached * 1000:.1f} mm (asked {asked_m * 1000:.0f} mm)"
    if reached > asked_m * (1 + 1e-6):
        depth = certificate_doc.get("depth_limited_cells")
        why = f": {depth} cells stopped at the depth limit" if depth else ""
        return span("warn", f"{text}, above the tolerance{why}; the fields are sound but loose")
    return text


def inputs_table(
    machine: Machine, fields_doc: dict, certificate_doc: dict, lookup_doc: dict
) -> Html:
    sc = fields_doc["scanner"]
    spec = machine.fields
    model = machine.scanner.model
    inputs = certificate_doc.get("inputs", {})
    last = float(sc["start_deg"]) + (int(sc["beams"]) - 1) * float(sc["resolution_deg"])
    footprint = inputs.get("footprint", spec.footprint)
    wedge = float(sc.get("footprint_deg", 0.0))
    latency = machine.switching.latency_s
    rows: list[tuple[str, object]] = [
        ("machine", machine.name),
        (
            "machine.yaml sha256",
            Html(
                f'<span class="mono hash">'
                f"{(certificate_doc.get('hashes') or {}).get('machine.yaml', '—')}</span>"
            ),
        ),
        (
            "scanner model",
            f"{sc['model']} (range {model.range_min_m:g} to {model.range_max_m:g} m)"
            if not model.safety_rated
            else f"{sc['model']} (certified safety scanner, protective range "
            f"{model.figure('protective_range_m')} m; fields go through the "
            f"{model.vendor_tool} via fieldc export)",
        ),
        (
            "mount",
            f"position ({sc['position'][0]:g}, {sc['position'][1]:g}) m, "
            f"rotation {sc['rotation_deg']:g}°, "
            + ("mirrored (upside down)" if sc["mirrored"] else "not mirrored"),
        ),
        (
            "beams",
            f"{sc['beams']} at {float(sc['resolution_deg']):.6g}°, device angles "
            f"{float(sc['start_deg']):g}° to {last:.6g}°",
        ),
        (
            "footprint",
            f"{footprint}: "
            + (
                f"every point within ±{wedge / 2:.6g}° of a beam counts"
                if wedge > 0
                else "single rays (points between rays are unseen)"
            ),
        ),
        ("margin", f"{float(fields_doc['margin_m']):g} m around the arm, in every direction"),
        ("measurement error", f"{float(sc['measurement_error_m']):g} m added along each beam"),
        ("tolerance reached", tolerance(certificate_doc, spec.tolerance_m)),
        (
            "fields",
            f"{len(fields_doc['fields'])} built (at most {spec.count}); "
            f"selection {lookup_doc.get('selection', machine.scanner.selection)}",
        ),
        (
            "clustering",
            f"{inputs.get('clustering', machine.clustering.method)}, "
            f"seed {inputs.get('seed', machine.clustering.seed)}",
        ),
        (
            "switching latency",
            f"{latency:g} s (cells widened by max_speed × latency)" if latency > 0 else "none",
        ),
        ("outside the joint box", _outside(lookup_doc)),
    ]
    return key_values(rows)


def _outside(lookup_doc: dict) -> str:
    out = lookup_doc.get("outside") or {}
    if out.get("policy") == "fallback":
        return f"fallback: field {out.get('field')} covers the whole box"
    return "stop: poses outside the box get no field (the machine stops)"


def joints_table(machine: Machine, lookup_doc: dict) -> Html:
    rows = []
    for joint, doc in zip(machine.arm.joints, lookup_doc["joints"], strict=True):
        link = joint.link
        body = (
            f"capsule, length {link.length_m:g} m, width {link.width_m:g} m"
            if link.outline_m is None
            else f"outline of {len(link.outline_m)} vertices, length {link.length_m:g} m"
        )
        rows.append(
            [
                joint.name,
                f"{doc['min_deg']:g} to {doc['max_deg']:g}",
                f"{doc['step_deg']:g}",
                doc["cells"],
                None if joint.max_speed_deg_s is None else f"{joint.max_speed_deg_s:g}",
                body,
            ]
        )
    return table(
        ["joint", "range [deg]", "step [deg]", "cells", "max speed [deg/s]", "link body"],
        rows,
        numeric=[False, True, True, True, True, False],
    )


def fields_table(
    fields_doc: dict,
    certificate_doc: dict,
    lookup_doc: dict,
    colours: list[str],
    verify_slack_mm: list | None,
) -> Html:
    per_field = {f["index"]: f for f in certificate_doc.get("fields", [])}
    n = len(fields_doc["fields"])
    in_lookup = np.bincount(np.asarray(lookup_doc["field_of_cell"], dtype=np.int64), minlength=n)
    total = int(in_lookup.sum())
    fallback = (lookup_doc.get("outside") or {}).get("field")
    header = ["field", "lookup cells", "beams in use", "largest distance", "min slack (build)"]
    numeric = [False, True, True, True, True]
    if verify_slack_mm is not None:
        header.append("min slack (verify)")
        numeric.append(True)
    header.append("area")
    numeric.append(True)
    rows = []
    for k in range(n):
        cert = per_field.get(k, {})
        d = np.asarray(fields_doc["fields"][k]["distances_mm"])
        label = f"field {k}" + (" (fallback)" if k == fallback else "")
        cells = (
            f"all {total} (outside the box)"
            if k == fallback
            else f"{int(in_lookup[k])} ({100.0 * in_lookup[k] / max(total, 1):.1f} %)"
        )
        slack = cert.get("min_slack_mm")
        row: list[object] = [
            swatch(colours[k], label),
            cells,
            f"{int((d > 0).sum())} of {len(d)}",
            _m(cert.get("max_distance_mm", int(d.max())) / 1000.0),
            _slack(slack),
        ]
        if verify_slack_mm is not None:
            v = verify_slack_mm[k] if k < len(verify_slack_mm) else None
            row.append(_slack(v))
        area = cert.get("area_m2")
        row.append(None if area is None else f"{area:.3f} m²")
        rows.append(row)
    return table(header, rows, numeric)


def _slack(value_mm: float | None) -> object:
    """Slack in mm; negative (the field is short of its requirement) in red."""
    if value_mm is None:
        return None
    text = f"{float(value_mm):.3f} mm"
    return span("bad", text) if value_mm < 0 else text


def certificate_table(certificate_doc: dict) -> Html:
    proved = certificate_doc.get("proved")
    tol = certificate_doc.get("tolerance_reached_m")
    rows: list[tuple[str, object]] = [
        ("tool", certificate_doc.get("tool")),
        ("method", certificate_doc.get("method")),
        ("proved", span("ok", "yes") if proved else span("bad", "no")),
        ("claim", certificate_doc.get("claim")),
        ("tolerance reached", None if tol is None else f"{tol * 1000:.3f} mm"),
        ("proved sub-cells", certificate_doc.get("proved_sub_cells")),
        ("cells stopped at the depth limit", certificate_doc.get("depth_limited_cells")),
    ]
    for key, value in (certificate_doc.get("inputs") or {}).items():
        if key in ("footprint", "margin_m", "measurement_error_m", "tolerance_m", "latency_s"):
            rows.append((f"inputs.{key}", _fmt(value)))
    return key_values(rows)


STATUS_CLASS = {"ok": "ok", "measured": "ok", "failed": "bad", "not proved": "bad"}


def verify_table(
    verify_doc: dict, certificate_doc: dict, extra: Sequence[tuple[str, object]] = ()
) -> Html:
    ok = verify_doc.get("ok")
    method = verify_doc.get("method")
    certified = certificate_doc.get("method")
    rows: list[tuple[str, object]] = [
        ("result", span("ok", "every check holds") if ok else span("bad", "not verified")),
        (
            "method verified",
            method
            if method == certified
            else span("warn", f"{method} (the certificate says {certified}: verify.json is stale)"),
        ),
    ]
    for name, status in (verify_doc.get("checks") or {}).items():
        shown = "measured" if name == "tightness" and status == "ok" else str(status)
        rows.append((f"check: {name}", span(STATUS_CLASS.get(shown, "warn"), shown)))
    seconds = ((verify_doc.get("details") or {}).get("seconds") or {}).get("total")
    if isinstance(seconds, (int, float)):
        rows.append(("time", f"{seconds:.1f} s"))
    for w in verify_doc.get("warnings") or []:
        rows.append(("warning", span("warn", w)))
    return key_values(rows + list(extra))


def found_table(verify_doc: dict) -> Html | None:
    """What verify tested and found outside the fields, per route (details of
    verify.json); None when it holds no details."""
    details = verify_doc.get("details") or {}
    fal = details.get("falsification") or {}
    proof = details.get("proof") or {}
    rows = []
    names = {"random": "random continuous poses", "corners": "cell corners"}
    for kind, label in names.items():
        tested = (fal.get("tested") or {}).get(kind)
        if tested is None:
            continue
        bad = int((fal.get("uncovered") or {}).get(kind) or 0)
        worst = (fal.get("worst_excess_mm") or {}).get(kind)
        rows.append(
            [
                f"falsification: {label}",
                tested,
                span("bad" if bad else "ok", f"{bad} ({100.0 * bad / max(tested, 1):.1f} %)"),
                None if worst is None else f"{worst:.1f} mm",
            ]
        )
    if proof:
        bad = int(proof.get("counterexamples") or 0)
        undecided = int(proof.get("not_proved") or 0)
        what = f"{bad} counterexamples" + (f", {undecided} not proved" if undecided else "")
        rows.append(
            [
                "proof: cells (sub-cells)",
                f"{proof.get('cells')} ({proof.get('sub_cells')})",
                span("bad" if bad or undecided else "ok", what),
                None,
            ]
        )
    if not rows:
        return None
    return table(
        ["route", "tested", "arm outside its field", "worst excess"],
        rows,
        numeric=[False, True, True, True],
    )


CEX_COLUMNS = ("check", "pose", "field", "beam", "excess_mm")
CEX_HIDDEN = ("angles_deg", "what")  # the pose and excess columns say it


def counterexample_table(counterexamples: list[dict]) -> Html:
    """The worst counterexamples first (by excess), at most COUNTEREXAMPLES_SHOWN rows."""
    rows = worst_first(counterexamples)[:COUNTEREXAMPLES_SHOWN]
    keys = [k for k in CEX_COLUMNS if any(k in c for c in rows)]
    for c in rows:
        keys.extend(k for k in c if k not in keys and k not in CEX_HIDDEN)
    numeric = [k in ("field", "beam", "excess_mm") for k in keys]
    return table(
        [k.replace("_mm", " [mm]").replace("_", " ") for k in keys],
        [[_show(c.get(k)) for k in keys] for c in rows],
        numeric,
    )


def worst_first(counterexamples: list[dict]) -> list[dict]:
    return sorted(counterexamples, key=lambda c: -_excess(c))


def _excess(c: dict) -> float:
    value = c.get("excess_mm")
    return float(value) if isinstance(value, (int, float)) else float("inf")


def _show(value: object) -> object:
    if isinstance(value, list):
        return ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value)
    if isinstance(value, dict):
        return ", ".join(f"{k} {_show(v)}" for k, v in value.items())
    if isinstance(value, float):
        return f"{value:.3f}"
    return _fmt(value)
