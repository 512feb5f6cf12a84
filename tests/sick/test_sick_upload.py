"""Upload to the emulator over loopback TCP and over a pty: afterwards the emulator's stored
fields are the build's (checked against fields.json by brute force, not only against the
plan), also after the emulator restarts from its state file."""

from __future__ import annotations

import json

import pytest
from sickhelpers import TINY_FIELDS, make_fields_doc, write_build

from fieldc.catalog import MODELS
from fieldc.sick.backup import load_backup
from fieldc.sick.device import EmulatedScanner, factory_variables
from fieldc.sick.fieldvar import FieldVariable, decode_field
from fieldc.sick.login import password_hash
from fieldc.sick.telegrams import plan_upload
from fieldc.sick.upload import upload_build


def assert_device_holds_build(variables: dict[str, bytes], doc: dict) -> None:
    """Independent check: every beam's device threshold covers the build's distance, is the
    smallest raw value that does, and sits at the beam's own angle; unused variables clear."""
    model = MODELS[doc["scanner"]["model"]]
    res, start = doc["scanner"]["resolution_deg"], doc["scanner"]["start_deg"]
    for k, f in enumerate(doc["fields"]):
        var = decode_field(variables[f"field{k:03d}"])
        assert isinstance(var, FieldVariable) and var.segmented is not None
        assert (var.number, var.name) == (k + 1, f"FIELD{k + 1}")
        by_beam = {}
        for p in var.segmented:
            angle_deg = (p.angle_index * var.header.angle_scale + var.header.angle_offset) / 1e4
            beam = (angle_deg - start) / res
            # TiM: 3333 per index drifts by up to 0.08 beams from exact 1/3 deg at 225 deg
            assert abs(beam - round(beam)) < 0.25, "a point between two beams"
            by_beam[round(beam)] = p
            assert p.start == 0xFFFF
        for i, mm in enumerate(f["distances_mm"]):
            p = by_beam.get(i)
            if mm == 0:
                assert p is None or p.stop == 0
                continue
            assert p is not None, f"field {k} beam {i} missing"
            scale = var.header.distance_scale
            assert p.stop * scale >= mm and (p.stop - 1) * scale < mm
    for k in range(len(doc["fields"]), 10 if model.field_variables == 30 else 48):
        var = decode_field(variables[f"field{k:03d}"])
        assert isinstance(var, FieldVariable) and not var.configured


@pytest.mark.parametrize("over", ["tcp", "pty"])
def test_upload_and_restart(over, emulators, connect, tmp_path):
    doc = make_fields_doc(TINY_FIELDS)
    build = write_build(tmp_path / "b", doc)
    state = tmp_path / "state.json"
    emu, url = emulators.start(state=state, pty=over == "pty")
    before = emu.scanner.snapshot()
    messages: list[str] = []
    report = upload_build(build, connect(url), "client", verify=False, log=messages.append)
    after = emu.scanner.snapshot()
    assert_device_holds_build(after, doc)
    assert [n for n, _ in report.written][:3] == ["field000", "field001", "field002"]
    assert "segmented, 5 points, FIELD1" in report.text()
    # variables without a field structure are left alone
    assert {k: v for k, v in after.items() if v == b"\x00"} == {
        k: v for k, v in before.items() if v == b"\x00"
    }
    # the backup holds exactly what the device had before
    dialect, saved = load_backup(report.backup)
    assert dialect == "b" and saved == before
    # restart from the state file: the same fields
    emulators.stop_all()
    restarted = EmulatedScanner(MODELS["LMS111"], state)
    assert restarted.snapshot() == after
    assert_device_holds_build(restarted.snapshot(), doc)
    # the password and its hash appear nowhere
    secret = f"{password_hash('client'):08x}"
    for text in [*messages, report.text(), report.backup.read_text(), state.read_text()]:
        assert "client" not in text and secret not in text.lower()


def test_upload_cola_a(emulators, connect, tmp_path):
    doc = make_fields_doc(TINY_FIELDS)
    build = write_build(tmp_path / "b", doc)
    emu, url = emulators.start(state=tmp_path / "state.json", dialect="a")
    report = upload_build(build, connect(url, dialect="a"), "client", verify=False)
    assert_device_holds_build(emu.scanner.snapshot(), doc)
    dialect, saved = load_backup(report.backup)
    assert dialect == "a" and saved["field000"].startswith(b"3F800000 00000000 1388 FFF92230")


def test_second_upload_clears_fields_of_the_first(emulators, connect, tmp_path):
    first = make_fields_doc(TINY_FIELDS)
    second = make_fields_doc(TINY_FIELDS[:1])
    emu, url = emulators.start(state=tmp_path / "state.json")
    upload_build(write_build(tmp_path / "one", first), connect(url), "client", verify=False)
    upload_build(write_build(tmp_path / "two", second), connect(url), "client", verify=False)
    assert_device_holds_build(emu.scanner.snapshot(), second)
    assert not decode_field(emu.scanner.snapshot()["field001"]).configured


def test_tim781_all_48_variables(emulators, connect, tmp_path):
    doc = make_fields_doc([[700] * 811], model="TiM781", resolution_deg=1 / 3, start_deg=-45.0)
    emu, url = emulators.start(model="TiM781", state=tmp_path / "state.json")
    upload_build(write_build(tmp_path / "b", doc), connect(url), "client", verify=False)
    assert_device_holds_build(emu.scanner.snapshot(), doc)
    assert len(decode_field(emu.scanner.snapshot()["field000"]).segmented) == 811


def test_device_of_another_model_is_refused_before_writing(emulators, connect, tmp_path):
    doc = make_fields_doc([[800, 900]], model="LMS511", resolution_deg=0.5, start_deg=0.0)
    emu, url = emulators.start(model="LMS111", state=tmp_path / "state.json")
    from fieldc.errors import DeviceError

    with pytest.raises(DeviceError) as info:
        upload_build(write_build(tmp_path / "b", doc), connect(url), "client", verify=False)
    message = str(info.value)
    assert "uses distance scale 1 and angle offset -45 deg; a LMS511 uses 2 and -5 deg" in message
    assert "nothing had been written" in message
    assert emu.scanner.snapshot() == factory_variables(MODELS["LMS111"])
    assert not (tmp_path / "state.json").exists()


def test_real_build_uploads(real_build, emulators, connect, tmp_path):
    doc = json.loads((real_build / "fields.json").read_text())
    plan_upload(doc)
    state = tmp_path / "state.json"
    emu, url = emulators.start(model=doc["scanner"]["model"], state=state)
    upload_build(real_build, connect(url), "client", verify=False)
    assert_device_holds_build(emu.scanner.snapshot(), doc)
    restarted = EmulatedScanner(MODELS[doc["scanner"]["model"]], state)
    assert restarted.snapshot() == emu.scanner.snapshot()
