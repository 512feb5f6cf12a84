"""A candidate's machine is the machine file edited in place: comments kept, and the
checked result has exactly the candidate's scanner."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mountshelpers import TINY

from fieldc.machine import check_machine_text
from fieldc.mounts.candidates import Candidate, current_mount, machine_text

FLOW = """name: flow
arm:
  joints:
    - {name: a, range: [0, 10], step: 5, link: {length: 1, width: 0.2}}
scanner: {model: LMS151, position: [-1, 1]}   # flow style, most keys missing
"""
BLOCK = """name: block
arm:
  joints:
    - name: a
      range: [0, 10]
      step: 5
      link: {length: 1, width: 0.2}
scanner:
  # where it sits
  position:
    - -1
    - 1        # metres
  model: LMS151
  rotation: -90   # backwards
"""


@pytest.mark.parametrize("text", [TINY.read_text(), FLOW, BLOCK], ids=["tiny", "flow", "block"])
@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(-20, 20, allow_nan=False).map(lambda v: round(v, 3)),
    y=st.floats(-20, 20, allow_nan=False).map(lambda v: round(v, 3)),
    rot=st.sampled_from([-180.0, -90.0, -12.5, 0.0, 45.0, 90.0]),
    mirrored=st.booleans(),
    model=st.sampled_from(["LMS111", "LMS151", "LMS511"]),
)
def test_edited_text_checks_to_the_candidate(text, x, y, rot, mirrored, model):
    cand = Candidate(0, x, y, rot, mirrored, model, 0.5)
    edited = machine_text(text, cand)
    m = check_machine_text(edited, "c.yaml")
    assert current_mount(m).key == cand.key
    # everything else unchanged, every comment kept
    base = check_machine_text(text, "m.yaml")
    assert m.arm == base.arm and m.name == base.name
    # (the measurement error's default is the model's)
    assert replace(m.fields, measurement_error_m=0) == replace(base.fields, measurement_error_m=0)
    comments = [line.split("#", 1)[1] for line in text.splitlines() if "#" in line]
    for c in comments:
        assert c in edited


def test_the_current_mount_edits_nothing_but_what_was_missing():
    text = TINY.read_text()
    m = check_machine_text(text, "t.yaml")
    edited = machine_text(text, current_mount(m))
    # tiny_mounts.yaml does not write `mirrored`: it is added, the rest is the same text
    assert edited.replace("  mirrored: false\n", "", 1) == text
