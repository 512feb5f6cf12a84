"""Selection modes: each field's activation, and the count each model allows."""

from __future__ import annotations

import pytest
from runtimehelpers import write_folder

from fieldc.catalog import MODELS
from fieldc.errors import InputError
from fieldc.runtime import load
from fieldc.runtime.activation import activations, input_count


def test_host_acts_on_lferec_field_k_plus_1():
    acts = activations("host", MODELS["LMS151"], 10, "lookup.json")
    assert [a.value for a in acts] == list(range(1, 11))
    assert [a.lferec_field for a in acts] == list(range(1, 11))
    assert acts[0].describe() == "act on LFErec field 1"


@pytest.mark.parametrize("model, n_inputs", [("LMS111", 2), ("LMS511", 4), ("TiM781", 4)])
def test_inputs_use_n_inputs_bit_i_is_input_i_plus_1(model, n_inputs):
    m = MODELS[model]
    assert input_count(m) == n_inputs
    acts = activations("inputs", m, m.max_fields("inputs"), "lookup.json")
    for a in acts:
        assert len(a.inputs) == n_inputs
        assert sum(int(b) << i for i, b in enumerate(a.inputs)) == a.value


@pytest.mark.parametrize("model", ["LMS111", "LMS511"])
def test_evaluation_cases_give_each_field_its_own_combination(model):
    m = MODELS[model]
    n = m.max_fields("inputs")
    acts = activations("inputs", m, n, "lookup.json")
    assert [a.value for a in acts] == list(range(n))
    assert [a.lferec_field for a in acts] == list(range(1, n + 1))
    assert activations("inputs", MODELS["LMS111"], 4, "x")[2].describe() == (
        "set inputs IN1=0 IN2=1 (combination 2), act on LFErec field 3"
    )


def test_tim_field_sets_of_three_consecutive_variables():
    """Field k is variable field00k: set k // 3 + 1 (1-based), LFErec field k % 3 + 1."""
    acts = activations("telegram", MODELS["TiM781"], 16, "lookup.json")
    assert [(a.value, a.lferec_field) for a in acts[:7]] == [
        (1, 1), (1, 2), (1, 3), (2, 1), (2, 2), (2, 3), (3, 1)
    ]  # fmt: skip
    for a in acts:  # sick_scan_xd's map: variable = lferec - 1 + 3 * (set - 1)
        assert a.lferec_field - 1 + 3 * (a.value - 1) == a.field
    assert acts[5].describe() == "sWN ActiveFieldSet 2, act on LFErec field 3"
    by_inputs = activations("inputs", MODELS["TiM781"], 16, "lookup.json")
    assert [a.value for a in by_inputs] == [a.value - 1 for a in acts]


@pytest.mark.parametrize(
    "mode, model, n, message",
    [
        ("inputs", "LMS111", 5, "5 fields, but LMS111 selects at most 4 by inputs"),
        ("host", "LMS111", 11, "11 fields, but LMS111 selects at most 10 by host"),
        ("telegram", "LMS151", 2, "LMS151 does not offer selection 'telegram'"),
        ("host", "TiM781", 2, "TiM781 does not offer selection 'host'"),
    ],
)
def test_counts_and_modes_the_model_does_not_allow(mode, model, n, message):
    with pytest.raises(InputError, match=message):
        activations(mode, MODELS[model], n, "out/x/lookup.json")


def test_loading_checks_the_mode_against_the_model(tmp_path):
    folder = write_folder(tmp_path / "x", selection="inputs", n_fields=5)
    with pytest.raises(InputError, match=r"lookup\.json: selection: 5 fields, but LMS111"):
        load(folder)
    rt = load(write_folder(tmp_path / "y", selection="inputs", n_fields=4))
    sel = rt.select([0.0, -60.0, 0.0])
    assert sel.activation.mode == "inputs" and sel.activation.value == sel.field
    assert sel.as_dict()["activation"]["inputs"] == [sel.field & 1, sel.field >> 1 & 1]
