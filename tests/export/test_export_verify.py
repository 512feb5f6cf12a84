"""`fieldc verify` checks an existing export by its own route: the manifest, and every
polygon read back from the files contains its field's region."""

from __future__ import annotations

import hashlib
import json

from click.testing import CliRunner

from fieldc.cli import main
from fieldc.verify.export import check_exports


def _reseal(folder, name):
    """Record a changed file's sha256 in the manifest, so only the geometry can tell."""
    doc = json.loads((folder / "manifest.json").read_text())
    doc["files"][name] = "sha256:" + hashlib.sha256((folder / name).read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(doc))


def _shrink_os32c(path, factor):
    lines = path.read_bytes().decode().split("\r\n")
    for i in range(5, len(lines) - 1):
        x, y = (int(t) for t in lines[i].split(","))
        lines[i] = f"{round(x * factor)},{round(y * factor)}"
    path.write_bytes("\r\n".join(lines).encode())


def test_every_export_of_a_fresh_build_passes(tiny_build):
    status, problems, details = check_exports(tiny_build)
    assert (status, problems) == ("ok", [])
    assert details["polygons_checked"] == 4 * 3  # four formats, three fields


def test_a_shrunken_polygon_is_caught_even_with_a_resealed_manifest(tiny_copy):
    folder = tiny_copy / "export-os32c"
    _shrink_os32c(folder / "zoneset02_safety.txt", 0.995)  # ~10 mm at 2 m
    _reseal(folder, "zoneset02_safety.txt")
    status, problems, _ = check_exports(tiny_copy)
    assert status == "failed"
    assert len(problems) == 1
    assert (
        "zoneset02_safety.txt: field 1: its polygon does not contain the field's region"
        in (problems[0])
    )


def test_a_polygon_cut_by_one_millimetre_on_one_vertex_is_caught(tiny_copy):
    folder = tiny_copy / "export-csv"
    text = (folder / "vertices.csv").read_text().splitlines()
    rows = [r.split(",") for r in text]
    # the vertex of field 0 farthest out, pulled 3 mm towards the scanner
    best = max(
        (i for i, r in enumerate(rows[1:], 1) if r[0] == "0"),
        key=lambda i: int(rows[i][2]) ** 2 + int(rows[i][3]) ** 2,
    )
    x, y = int(rows[best][2]), int(rows[best][3])
    norm = (x * x + y * y) ** 0.5
    rows[best][2:] = [str(round(x - 3 * x / norm)), str(round(y - 3 * y / norm))]
    (folder / "vertices.csv").write_text("\n".join(",".join(r) for r in rows) + "\n")
    _reseal(folder, "vertices.csv")
    status, problems, _ = check_exports(tiny_copy)
    assert status == "failed" and "field 0: its polygon does not contain" in problems[0]


def test_manifest_mismatches_are_caught(tiny_copy):
    dxf = tiny_copy / "export-dxf"
    (dxf / "fields.dxf").write_bytes((dxf / "fields.dxf").read_bytes() + b"\n")
    (tiny_copy / "export-svg" / "notes.txt").write_text("added later\n")
    doc = json.loads((tiny_copy / "export-csv" / "manifest.json").read_text())
    doc["build"]["fields.json"] = "sha256:" + "0" * 64
    (tiny_copy / "export-csv" / "manifest.json").write_text(json.dumps(doc))
    status, problems, _ = check_exports(tiny_copy)
    text = "\n".join(problems)
    assert status == "failed"
    assert "fields.dxf: its sha256 does not match the manifest's: changed after the export" in text
    assert "export-svg/notes.txt: not in the manifest" in text
    assert "build.fields.json: records sha256:000000000000..., but" in text
    assert "the export belongs to another build" in text


def test_verify_cli_fails_with_exit_3_on_a_bad_export(tiny_copy):
    folder = tiny_copy / "export-os32c"
    _shrink_os32c(folder / "zoneset01_safety.txt", 0.99)
    _reseal(folder, "zoneset01_safety.txt")
    result = CliRunner().invoke(main, ["verify", str(tiny_copy), "-n", "50", "-q"])
    assert result.exit_code == 3
    assert "verification failed (export)" in result.stderr
    assert "zoneset01_safety.txt: field 0: its polygon does not contain" in result.stderr
    report = json.loads((tiny_copy / "verify.json").read_text())
    assert report["checks"]["export"] == "failed" and not report["ok"]


def test_verify_cli_checks_an_export_elsewhere(tiny_copy, tmp_path):
    runner = CliRunner()
    out = tmp_path / "elsewhere"
    assert (
        runner.invoke(main, ["export", str(tiny_copy), "--format", "csv", "-o", str(out)]).exit_code
        == 0
    )
    (out / "beams.csv").write_text("changed\n")
    result = runner.invoke(main, ["verify", str(tiny_copy), "-n", "20", "-q", "--export", str(out)])
    assert result.exit_code == 3
    assert "beams.csv: its sha256 does not match the manifest's" in result.stderr
