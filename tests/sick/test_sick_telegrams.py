"""Login hash, the upload plan from fields.json, and the fields.cola golden file.

Refresh the golden file after a reviewed change with
    FIELDC_REFRESH_GOLDEN=1 .venv/bin/python -m pytest -q tests/sick
and review the diff of tests/sick/golden/ like code.
"""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from sickhelpers import TINY_FIELDS, make_fields_doc

from fieldc.errors import InputError
from fieldc.sick.cola import FrameSplitter, parse_payload
from fieldc.sick.fieldvar import NO_NEAR_LIMIT, decode_field
from fieldc.sick.login import login_telegram, password_hash
from fieldc.sick.telegrams import plan_upload, render_cola_file, render_dry_run

GOLDEN = Path(__file__).parent / "golden"


@pytest.mark.parametrize(
    ("password", "printed"),
    [("client", "F4724744"), ("main", "B21ACE26"), ("SICKSAFE", "6FD62C05")],
)
def test_published_hashes(password, printed):
    assert f"{password_hash(password):08X}" == printed
    t = login_telegram(3, password)
    assert t.body == bytes([3]) + bytes.fromhex(printed)
    assert login_telegram(3, password, "a").body == f"3 {printed}".encode()
    assert printed not in repr(t) and printed.lower() not in repr(t)


def test_segmented_fields_from_fields_json():
    doc = make_fields_doc(TINY_FIELDS)
    plan = plan_upload(doc)
    assert plan.field_count == 3
    assert [n for n, _ in plan.writes] == [f"field{i:03d}" for i in range(10)]
    first = (80.0 - -45.0) / 0.5  # angle index of beam 0
    for k, (_, var) in enumerate(plan.writes[:3]):
        d = TINY_FIELDS[k]
        nz = [i for i, x in enumerate(d) if x]
        assert (var.field_type, var.number, var.name) == (2, k + 1, f"FIELD{k + 1}")
        assert [p.angle_index for p in var.segmented] == [
            first + i for i in range(nz[0], nz[-1] + 1)
        ]
        assert [p.stop for p in var.segmented] == d[nz[0] : nz[-1] + 1]
        assert all(p.start == NO_NEAR_LIMIT for p in var.segmented)
        assert var.header.angle_scale == 5000 and var.header.angle_offset == -450000
    for _, var in plan.writes[3:]:
        assert not var.configured and var.field_type == 2


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 131070), min_size=1, max_size=30))
@example([0, 1])  # the span starts at the first beam with a distance
@example([131069, 131070, 3])  # odd mm round up to the 2-mm raw unit, at the u16 limit
def test_lms511_stops_round_up_never_down(distances):
    """LMS511: 2 mm per raw unit. Brute force: the smallest raw whose mm covers the field."""
    doc = make_fields_doc([distances], model="LMS511", resolution_deg=0.25, start_deg=10.0)
    var = plan_upload(doc).writes[0][1]
    nz = [i for i, x in enumerate(distances) if x] or [0]
    stops = [p.stop for p in var.segmented]
    assert len(stops) == nz[-1] - nz[0] + 1
    for i, stop in zip(range(nz[0], nz[-1] + 1), stops, strict=True):
        mm = distances[i]
        assert stop * 2.0 >= mm  # covers
        assert stop == 0 or (stop - 1) * 2.0 < mm  # and is the smallest that does
    assert var.segmented[0].angle_index == round((10.0 + 5.0) / 0.25) + nz[0]
    assert var.header.distance_scale == 2.0 and var.header.angle_scale == 2500


def test_tim781_third_degree_indices():
    doc = make_fields_doc([[500] * 811], model="TiM781", resolution_deg=1 / 3, start_deg=-45.0)
    plan = plan_upload(doc)
    assert len(plan.writes) == 48
    var = plan.writes[0][1]
    assert [p.angle_index for p in var.segmented] == list(range(811))
    assert var.header.angle_scale == 3333


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.update(format="x"), "fields.json: format: expected 'fieldc.fields/1'"),
        (lambda d: d["scanner"].update(model="S3000"), "scanner.model: unknown model 'S3000'"),
        (lambda d: d["scanner"].update(model="S300"), "the S300 is a certified safety scanner"),
        (lambda d: d["scanner"].update(resolution_deg=0.3), "scanner.resolution_deg: 0.3 is"),
        (lambda d: d["scanner"].update(start_deg=80.1), "scanner.start_deg: 80.1 deg is not"),
        (lambda d: d["scanner"].update(start_deg=-50.0), "scanner.start_deg: -50 deg is not"),
        (lambda d: d["fields"][1].update(index=5), "fields[1].index: expected 1"),
        (lambda d: d["fields"][2]["distances_mm"].pop(), "fields[2].distances_mm: expected 7"),
        (lambda d: d["fields"][0]["distances_mm"].__setitem__(1, -3), "fields[0].distances_mm"),
        (lambda d: d["fields"][0]["distances_mm"].__setitem__(1, 70000), "raw distance range"),
        (lambda d: d["fields"].extend([d["fields"][0]] * 8), "11 fields, LMS111 holds 10"),
    ],
)
def test_bad_fields_json_is_input_error(mutate, message):
    doc = copy.deepcopy(make_fields_doc(TINY_FIELDS))
    mutate(doc)
    with pytest.raises(InputError) as info:
        plan_upload(doc)
    assert message in str(info.value)


def test_field_without_distances_gets_one_stop_zero_point():
    var = plan_upload(make_fields_doc([[0, 0, 0]])).writes[0][1]
    assert [(p.angle_index, p.stop) for p in var.segmented] == [(250, 0)]


def _frames(text: str) -> list[tuple[str, str]]:
    out = []
    for line in text.splitlines():
        if line.startswith("#"):
            continue
        hexpart, _, comment = line.partition("  # ")
        out.append((hexpart, comment))
    return out


def test_cola_file_golden():
    doc = json.loads((GOLDEN / "fields.json").read_text())
    text = render_cola_file(doc)
    assert render_cola_file(copy.deepcopy(doc)) == text  # deterministic
    golden = GOLDEN / "fields.cola"
    if os.environ.get("FIELDC_REFRESH_GOLDEN"):
        golden.write_text(text)
    assert text == golden.read_text()


def test_cola_file_frames_decode_to_the_plan():
    doc = json.loads((GOLDEN / "fields.json").read_text())
    text = render_cola_file(doc)
    plan = plan_upload(doc)
    frames = _frames(text)
    assert [c for _, c in frames][-2:] == ["sMN mEEwriteall", "sMN Run"]
    assert "SetAccessMode" not in "".join(h for h, _ in frames)
    assert "hash of your password" in text
    for (hexframe, comment), (name, var) in zip(frames, plan.writes, strict=False):
        s = FrameSplitter("b")
        s.feed(bytes.fromhex(hexframe))
        t = parse_payload(s.take())
        assert (t.command, t.name) == ("sWN", name)
        assert decode_field(t.body) == var
        assert comment.startswith(f"sWN {name} (")
    assert len(frames) == len(plan.writes) + 2


def test_dry_run_hides_the_hash_and_lists_everything():
    plan = plan_upload(make_fields_doc(TINY_FIELDS))
    for dialect in ("b", "a"):
        text = render_dry_run(plan, dialect)
        assert "F4724744" not in text.upper()
        assert "<hash of your password>" in text
        assert text.count("# sWN field") == 10
    a = render_dry_run(plan, "a")
    assert "<STX>sWN field002 3F800000 00000000 1388 FFF92230 2 3 1 1 " in a
