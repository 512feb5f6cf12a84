"""Each export format read back by the test's own means and compared with fields.json:
OS32C zone files in the documented layout, the DXF with ezdxf, the CSV tables, the SVG
drawings, the monitoring-case table and the manifest."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import re
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import shapely
from exporthelpers import region_area_mm2, region_points
from shapely.geometry import Polygon

from fieldc.export import os32c
from fieldc.export.polygon import field_polygon
from fieldc.verify.export import field_region


def _fields(build):
    doc = json.loads((build / "fields.json").read_text())
    sc = doc["scanner"]
    rows = [np.array(f["distances_mm"]) for f in doc["fields"]]
    return rows, sc["start_deg"], sc["resolution_deg"]


def _manifest(folder):
    return json.loads((folder / "manifest.json").read_text())


def _assert_holds_field(vertices, d, start, res, gain_m2):
    polygon = Polygon(vertices)
    assert polygon.is_valid
    assert shapely.covers(polygon, shapely.points(region_points(d, start, res))).all()
    assert polygon.covers(field_region(d, start, res))
    excess = polygon.area - region_area_mm2(d, res)
    assert 0 <= excess <= gain_m2 * 1e6 + 1.0  # the manifest's gain, 1 mm2 for its rounding
    assert excess < 0.05 * region_area_mm2(d, res)


def test_os32c_files_follow_the_documented_layout(tiny_build):
    rows, start, res = _fields(tiny_build)
    folder = tiny_build / "export-os32c"
    gains = {f["index"]: f["gain_m2"] for f in _manifest(folder)["fields"]}
    for k, d in enumerate(rows):
        data = (folder / f"zoneset{k + 1:02d}_safety.txt").read_bytes()
        assert data.endswith(b"\r\n") and b"\n" not in data.replace(b"\r\n", b"")
        lines = data.decode("ascii").split("\r\n")[:-1]
        assert lines[:5] == ["32001", "0", "1", f"{k + 1},1", "0"]  # id, mm, polygon, set,zone
        vertices = [tuple(int(t) for t in line.split(",")) for line in lines[5:]]
        assert 3 <= len(vertices) <= 677
        assert all(re.fullmatch(r"-?\d+,-?\d+", line) for line in lines[5:])
        _assert_holds_field(np.array(vertices), d, start, res, gains[k])
        # +Y is the depth: the arm is ahead of the scanner (device angle 90 = +y)
        assert np.mean(np.array(vertices)[:, 1]) > 0


def test_os32c_warning_zone_and_vertex_limit(tmp_path, tiny_build):
    from fieldc.export.run import export_build

    export_build(tiny_build, "os32c", tmp_path / "w", zone="warning2")
    assert (tmp_path / "w" / "zoneset01_warning2.txt").read_text().splitlines()[3] == "1,3"
    # a field on every one of the OS32C's 676 beams needs reduction to 677 vertices
    d = (2000 + 500 * np.sin(np.linspace(0, 40, 676))).astype(np.int64)
    p = field_polygon(d, -45.0, 0.4, os32c.MAX_VERTICES)
    zone = os32c.parse(os32c.render(p.vertices_mm, 70, "safety"), "z.txt")
    assert (zone.unit, zone.shape, zone.zone_set, zone.zone) == (0, 1, 70, 1)
    assert len(zone.vertices_mm) <= 677
    _assert_holds_field(zone.vertices_mm, d, -45.0, 0.4, p.gain_m2)


def test_dxf_read_back_with_ezdxf_matches_fields_json(tiny_build):
    rows, start, res = _fields(tiny_build)
    folder = tiny_build / "export-dxf"
    doc = ezdxf.readfile(folder / "fields.dxf")
    assert doc.header["$INSUNITS"] == 4  # millimetres
    gains = {f["index"]: f["gain_m2"] for f in _manifest(folder)["fields"]}
    msp = doc.modelspace()
    layers = {e.dxf.layer for e in msp.query("LWPOLYLINE")}
    assert layers == {f"FIELD_{k:02d}" for k in range(len(rows))}
    for k, d in enumerate(rows):
        (poly,) = msp.query(f'LWPOLYLINE[layer=="FIELD_{k:02d}"]')
        assert poly.closed
        _assert_holds_field(np.array(list(poly.get_points("xy"))), d, start, res, gains[k])
    texts = " ".join(t.dxf.text for t in msp.query("TEXT"))
    assert "device angle 90" in texts and "millimetres" in texts and "origin" in texts


def test_dxf_bytes_are_deterministic(tmp_path, tiny_build):
    from fieldc.export.run import export_build

    export_build(tiny_build, "dxf", tmp_path / "again")
    assert (tmp_path / "again" / "fields.dxf").read_bytes() == (
        tiny_build / "export-dxf" / "fields.dxf"
    ).read_bytes()


def test_csv_vertices_and_beam_table(tiny_build):
    rows, start, res = _fields(tiny_build)
    folder = tiny_build / "export-csv"
    table = list(csv.reader(io.StringIO((folder / "beams.csv").read_text())))
    assert table[0] == ["beam", "device_angle_deg"] + [f"field_{k}_mm" for k in range(len(rows))]
    assert len(table) == 1 + len(rows[0])
    for i, row in enumerate(table[1:]):
        assert math.isclose(float(row[1]), start + i * res, abs_tol=1e-6)
        assert [int(x) for x in row[2:]] == [int(d[i]) for d in rows]
    verts = list(csv.DictReader(io.StringIO((folder / "vertices.csv").read_text())))
    gains = {f["index"]: f["gain_m2"] for f in _manifest(folder)["fields"]}
    for k, d in enumerate(rows):
        pts = np.array(
            [(float(r["x_mm"]), float(r["y_mm"])) for r in verts if r["field"] == str(k)]
        )
        _assert_holds_field(pts, d, start, res, gains[k])


def test_svg_has_scale_bar_and_two_reference_points(tiny_build):
    rows, start, res = _fields(tiny_build)
    ns = {"s": "http://www.w3.org/2000/svg"}
    for k, d in enumerate(rows):
        root = ET.fromstring((tiny_build / "export-svg" / f"field_{k:02d}.svg").read_bytes())
        scale = int(root.get("data-scale"))
        view_w = float(root.get("viewBox").split()[2])
        assert math.isclose(float(root.get("width").removesuffix("mm")), view_w / scale)
        bar = root.find("s:g[@id='scale-bar']", ns)
        assert float(bar.find("s:rect", ns).get("width")) == float(bar.get("data-length-mm"))
        refs = root.findall("s:g[@class='reference']", ns)
        assert len(refs) == 2
        (xa, ya), (xb, yb) = ((float(r.get("data-x-mm")), float(r.get("data-y-mm"))) for r in refs)
        assert (xa, ya) == (0.0, 0.0) and xb == 0.0 and yb >= 1000.0
        text = " ".join(t.text or "" for t in root.iter("{http://www.w3.org/2000/svg}text"))
        assert f"1:{scale}" in text and f"{yb:g} mm apart" in text
        poly = root.find(f"s:polygon[@id='field-{k:02d}']", ns)
        assert poly.get("transform") == "scale(1,-1)"
        pts = np.array([float(t) for t in re.split(r"[ ,]+", poly.get("points"))]).reshape(-1, 2)
        assert Polygon(pts).covers(field_region(d, start, res))


def test_case_table_names_every_cell_and_its_inputs(tiny_build):
    lookup = json.loads((tiny_build / "lookup.json").read_text())
    for fmt in ("os32c", "csv", "dxf", "svg"):
        folder = tiny_build / f"export-{fmt}"
        cells = list(csv.DictReader(io.StringIO((folder / "cases.csv").read_text())))
        assert [int(c["field"]) for c in cells] == lookup["field_of_cell"]
        for c in cells:
            assert int(c["case"]) == int(c["field"]) + 1  # OS32C zone set = field + 1
            levels = [int(t.split("=")[1]) for t in c["inputs"].split()]
            assert len(levels) == 8 and sum(levels) == 4  # 4 of the 8 zone-set inputs on
        assert float(cells[0]["lift_min_deg"]) == 0.0 and float(cells[-1]["lift_max_deg"]) == 40
        summary = (folder / "case_inputs.csv").read_text()
        assert summary.startswith("# OS32C: selection inputs, 8 static inputs\n")


def test_manifest_hashes_every_file_and_the_certificate(tiny_build):
    cert = (tiny_build / "certificate.json").read_bytes()
    for fmt in ("os32c", "csv", "dxf", "svg"):
        folder = tiny_build / f"export-{fmt}"
        doc = _manifest(folder)
        assert doc["format"] == "fieldc.export/1" and doc["export_format"] == fmt
        assert doc["build"]["certificate.json"] == "sha256:" + hashlib.sha256(cert).hexdigest()
        on_disk = {p.name for p in folder.iterdir()} - {"manifest.json"}
        assert set(doc["files"]) == on_disk
        for name, sha in doc["files"].items():
            assert sha == "sha256:" + hashlib.sha256((folder / name).read_bytes()).hexdigest()
        assert "device angle 90" in doc["frame"] and doc["units"] == "mm"
