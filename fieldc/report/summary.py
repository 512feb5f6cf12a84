"""The report's verdict, its headline numbers, and the verification section (verify.json,
the latest result of `fieldc verify`; "run fieldc verify" where there is none)."""

from __future__ import annotations

import numpy as np

from fieldc.report import tables
from fieldc.report.html import Html, code, esc, key_values, paragraph, problems_list
from fieldc.report.html import verdict as banner

RUN_VERIFY = Html(f"run {code('fieldc verify OUTDIR')}, then {code('fieldc report OUTDIR')}")


def unproved(certificate_doc: dict) -> bool:
    return certificate_doc.get("method") == "paper" or not certificate_doc.get("proved")


def verdict(certificate_doc: dict, verify_doc: dict | None, hashes_ok: bool) -> Html:
    """The one-line answer a safety engineer looks for first, worst finding first."""
    if not hashes_ok:
        return banner(
            "bad",
            "The files do not match the certificate",
            "machine.yaml, fields.json or lookup.json differ from what the certificate names "
            "(see Certificate): these are not the fields that were proved.",
        )
    if unproved(certificate_doc):
        found = ""
        if verify_doc is not None:
            fal = (verify_doc.get("details") or {}).get("falsification") or {}
            tested, uncovered = fal.get("tested") or {}, fal.get("uncovered") or {}
            if tested.get("random"):
                found = (
                    f" fieldc verify found part of the arm outside the field at "
                    f"{uncovered.get('random', 0)} of {tested['random']} random poses "
                    "(see Verification)."
                )
        return banner(
            "bad",
            "Not proved: these fields do not protect the arm",
            f"{certificate_doc.get('claim', '')}{found}",
        )
    if verify_doc is None:
        return banner(
            "warn",
            "Proved by the build; not yet verified independently",
            Html(
                "The certificate claims that every continuous pose is covered; no "
                f"independent check has been run on this folder: {RUN_VERIFY.text}."
            ),
        )
    if not verify_doc.get("ok"):
        problems = [str(p) for p in verify_doc.get("problems") or []]
        return banner(
            "bad",
            "fieldc verify failed",
            f"{len(problems)} problem{'' if len(problems) == 1 else 's'}"
            + (f"; first: {problems[0]}" if problems else "")
            + " (see Verification).",
        )
    return banner(
        "ok",
        "Proved, and verified independently",
        "fieldc verify re-checked the certificate's claim by its own route (integrity, "
        "proof, falsification): " + str(certificate_doc.get("claim", "")),
    )


def tightness(verify_doc: dict | None) -> object:
    value = (verify_doc or {}).get("tightness")
    if value is None:
        return Html(f"not measured: {RUN_VERIFY.text}")
    return (
        f"{float(value):.3f}: mean area of the selected field over mean area of the exact "
        "star hull of the arm, over verify's random poses (1.0 would be a field per pose)"
    )


def headline(fields_doc: dict, certificate_doc: dict, verify_doc: dict | None, asked_m) -> Html:
    mm = np.array([f["distances_mm"] for f in fields_doc["fields"]], dtype=np.int64)
    return key_values(
        [
            ("fields", f"{mm.shape[0]}"),
            ("beams in use", f"{int((mm > 0).any(axis=0).sum())} of {mm.shape[1]}"),
            ("largest distance", f"{mm.max() / 1000:.3f} m"),
            ("tolerance reached", tables.tolerance(certificate_doc, asked_m)),
            ("tightness", tightness(verify_doc)),
        ]
    )


def verification(
    certificate_doc: dict, verify_doc: dict | None, figure: Html | None
) -> tuple[Html, ...]:
    if verify_doc is None:
        return (
            paragraph(
                Html(
                    f"{code('fieldc verify')} has not been run on this folder, so nothing "
                    f"here is checked independently yet: {RUN_VERIFY.text}."
                )
            ),
            key_values([("tightness", tightness(None))]),
        )
    parts: list[Html] = [
        paragraph(
            Html(f"The latest result of {code('fieldc verify')} on this folder (verify.json).")
        ),
        tables.verify_table(verify_doc, certificate_doc, [("tightness", tightness(verify_doc))]),
    ]
    found = tables.found_table(verify_doc)
    if found is not None:
        title = "What verify found missing" if unproved(certificate_doc) else "What verify tested"
        parts += [Html(f"<h3>{esc(title)}</h3>"), found]
    if figure is not None:
        parts.append(figure)
    counterexamples = list(verify_doc.get("counterexamples") or [])
    if counterexamples:
        shown = min(len(counterexamples), tables.COUNTEREXAMPLES_SHOWN)
        parts += [
            Html("<h3>Counterexamples</h3>"),
            paragraph(
                f"Poses at which part of the arm lies outside the selected field; the {shown} "
                f"worst of the {len(counterexamples)} verify reported."
            ),
            tables.counterexample_table(counterexamples),
        ]
    problems = [str(p) for p in verify_doc.get("problems") or []]
    if problems:
        parts += [Html("<h3>Problems verify reported</h3>"), problems_list(problems)]
    return tuple(parts)
