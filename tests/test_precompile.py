"""The first run: fieldc.precompile's machines are valid and shaped like the shipped ones,
and the build backend adds files to a wheel with RECORD lines that match them (checked
as pip checks them: urlsafe base64 sha256 without padding, and the size)."""

from __future__ import annotations

import base64
import csv
import hashlib
import io
import sys
import zipfile
from pathlib import Path

from fieldc.machine.check import load_machine
from fieldc.precompile import SIDE_VIEW, SLEWING

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "backend"))
import fieldc_backend  # noqa: E402


def test_the_precompile_machines_load_like_the_examples(tmp_path):
    side = tmp_path / "side.yaml"
    side.write_text(SIDE_VIEW)
    m = load_machine(side)
    thor = load_machine(REPO / "machines" / "thor.yaml")
    assert [j.link.length_m for j in m.arm.joints] == [j.link.length_m for j in thor.arm.joints]
    cells = 1
    for j in m.arm.joints:
        cells *= round((j.max_deg - j.min_deg) / j.step_deg)
    assert cells > 65_536  # the cluster search's blocks, as on thor
    slewing = tmp_path / "slewing.yaml"
    slewing.write_text(SLEWING)
    s = load_machine(slewing)
    assert s.slew is not None
    assert [sc.name for sc in s.all_scanners()] == ["left", "right"]


def test_files_added_to_a_wheel_are_in_its_record(tmp_path):
    wheel = tmp_path / "demo-1.0-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as zf:
        zf.writestr("demo/__init__.py", "x = 1\n")
        zf.writestr("demo-1.0.dist-info/METADATA", "Name: demo\n")
        record = "demo/__init__.py,,\ndemo-1.0.dist-info/METADATA,,\n"
        zf.writestr("demo-1.0.dist-info/RECORD", record)
    root = tmp_path / "unpacked"
    added = root / "demo" / "__pycache__" / "mod.f-12.py311.nbi"
    added.parent.mkdir(parents=True)
    added.write_bytes(b"\x00index\xff" * 100)
    fieldc_backend._append(wheel, root, [added])
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        rows = list(csv.reader(io.StringIO(zf.read("demo-1.0.dist-info/RECORD").decode())))
        contents = {n: zf.read(n) for n in names}
    assert "demo/__pycache__/mod.f-12.py311.nbi" in names
    listed = {r[0]: r for r in rows}
    assert set(listed) == set(names)  # every file listed once, RECORD itself too
    for name, data in contents.items():
        if name.endswith("RECORD") or not listed[name][1]:
            continue
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        assert listed[name][1] == f"sha256={digest}"
        assert int(listed[name][2]) == len(data)
    assert listed["demo-1.0.dist-info/RECORD"][1:] == ["", ""]
