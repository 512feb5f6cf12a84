"""Fuzz: random mutations of the shipped machines through the real CLI (issue 16).

Each example takes machines/paper-3link.yaml or machines/thor.yaml with coarse steps (8 and
16 cells, 1 m tolerance: a build of 1-3 s of CPU), applies one to three mutations (numbers
hostile or plausible, ambiguous YAML integers, keys removed or unknown, extra joints,
polygon outlines, other models, switching...) and runs `fieldc build`. Then:

- exit 1: the message on stderr is located (file:line:col and a key path, or the file
  and a key path for problems of the whole file) and no folder was written;
- exit 0: `fieldc verify` of the folder passes (exit 0);
- exit 3 (not proved): no folder was written;
- never a traceback, never another exit code, never a warning (pytest turns warnings
  into errors, so a RuntimeWarning of numpy shows as an exception here).

Bounded in time: FUZZ_EXAMPLES examples (environment variable FIELDC_FUZZ_EXAMPLES for a
longer campaign, FIELDC_FUZZ_RANDOM=1 for new examples rather than CI's fixed ones), and
no new example starts after FUZZ_SECONDS (FIELDC_FUZZ_SECONDS). The report's HTML is
replaced by a stub while building (matplotlib would take most of the time; verify does
not read the report).
"""

from __future__ import annotations

import math
import os
import re
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import fieldc.report
from fieldc.cli import main

REPO = Path(__file__).resolve().parent.parent
FUZZ_EXAMPLES = int(os.environ.get("FIELDC_FUZZ_EXAMPLES", "14"))
FUZZ_SECONDS = float(os.environ.get("FIELDC_FUZZ_SECONDS", "75"))
_STARTED: list[float] = []

COARSE_STEPS = {  # joint name -> step (deg): 8 and 16 cells
    "boom": 45.0, "arm": 55.0, "tool": 70.0,
    "dipper": 60.0, "stick": 60.0, "bucket": 95.0,
}  # fmt: skip


def coarse(name: str) -> dict:
    doc = yaml.safe_load((REPO / "machines" / name).read_text(encoding="utf-8"))
    for joint in doc["arm"]["joints"]:
        lo, hi = joint["range"]
        joint["step"] = min(COARSE_STEPS[joint["name"]], hi - lo)
    doc.setdefault("fields", {})["tolerance"] = 1.0  # few splits: refine is the cost
    return doc


BASES = {"paper-3link.yaml": coarse("paper-3link.yaml"), "thor.yaml": coarse("thor.yaml")}


class Raw(str):
    """A scalar written into the YAML exactly as given (012, 1_0, .nan, 1e17)."""


HOSTILE = [0, -1, 1, 1e17, -1e17, 1e308, -1e308, 1e-300, 5e-324, 360, 361, -361, 720,
           100, 101, -101, 1000, 1001, 0.001, 0.0009, 2**53, 10**30]  # fmt: skip
RAW = ["012", "1_0", "0x1A", "1:30", ".nan", ".inf", "-.inf", "1e17", "007", "0b11"]
NUMBER = st.one_of(
    st.sampled_from(HOSTILE),
    st.floats(-400, 400, allow_nan=False),
    st.floats(-2, 2, allow_nan=False),
    st.integers(-20, 20),
)
VALUE = st.one_of(
    NUMBER,
    NUMBER,
    st.sampled_from(RAW).map(Raw),
    st.sampled_from(["abc", "", None, True, [], {}, [1], [1, 2, 3], {"a": 1}]),
)


def leaves(doc, prefix=()):
    """Paths (tuples of keys and indices) of every scalar and list of numbers in doc."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from leaves(v, (*prefix, k))
    elif isinstance(doc, list) and doc and all(isinstance(x, (dict, list)) for x in doc):
        for i, v in enumerate(doc):
            yield from leaves(v, (*prefix, i))
    else:
        yield prefix
        if isinstance(doc, list):
            for i in range(len(doc)):
                yield (*prefix, i)


def get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


def put(doc, path, value):
    get(doc, path[:-1])[path[-1]] = value


@st.composite
def mutation(draw, doc):
    kind = draw(st.sampled_from(
        ["value", "value", "value", "delete", "unknown", "joints", "outline", "choice",
         "switching", "pair"]
    ))  # fmt: skip
    paths = sorted(leaves(doc), key=repr)
    if kind == "value":
        put(doc, draw(st.sampled_from(paths)), draw(VALUE))
    elif kind == "pair":
        path = draw(st.sampled_from([p for p in paths if isinstance(get(doc, p), list)]))
        put(doc, path, [draw(NUMBER), draw(NUMBER)])
    elif kind == "delete":
        path = draw(st.sampled_from([p for p in paths if isinstance(p[-1], str)]))
        del get(doc, path[:-1])[path[-1]]
    elif kind == "unknown":
        section = draw(st.sampled_from([(), ("arm",), ("scanner",), ("arm", "joints", 0)]))
        get(doc, section)["colour"] = "red"
    elif kind == "joints":
        n = draw(st.integers(1, 10))
        width = draw(st.sampled_from([0.0, 0.0, 10.0, 40.0]))
        for i in range(n):
            doc["arm"]["joints"].append(
                {"name": f"z{i}", "range": [0, width], "step": max(width, 1.0),
                 "link": {"length": draw(st.sampled_from([0.1, 0.5, 1e-6])), "width": 0.1}}
            )  # fmt: skip
    elif kind == "outline":
        n = draw(st.sampled_from([3, 5, 12, 40, 64, 65, 300]))
        r = draw(st.sampled_from([0.2, 0.5, 1e-4, 50.0, 1e6]))
        pts = [[round(r * math.cos(2 * math.pi * k / n), 6), round(0.5 * r * math.sin(
            2 * math.pi * k / n), 6)] for k in range(n)]  # fmt: skip
        link = doc["arm"]["joints"][-1]["link"]
        link.pop("width", None)
        link["outline"] = pts
    elif kind == "choice":
        key, options = draw(st.sampled_from([
            (("scanner", "model"), ["LMS111", "LMS151", "LMS511", "TiM781", "LMS999"]),
            (("scanner", "mirrored"), [True, False]),
            (("scanner", "resolution"), [0.25, 0.5, 1, 0.3333, 0.7]),
            (("scanner", "selection"), ["host", "inputs", "telegram"]),
            (("scanner", "fov"), [[-45, 225], [0, 180], [-5, 185], [10, 10], [90, -90]]),
            (("fields", "footprint"), ["wedge", "ray"]),
            (("outside",), ["stop", "fallback"]),
            (("clustering", "method"), ["refine", "kmeans"]),
        ]))  # fmt: skip
        doc.setdefault(key[0], {}) if len(key) > 1 else None
        put(doc, key, draw(st.sampled_from(options)))
    elif kind == "switching":
        doc["switching"] = {"latency": draw(st.sampled_from([0.01, 0.05, 0.5, 1.0, 2.0]))}
        for joint in doc["arm"]["joints"]:
            joint["max_speed"] = draw(st.sampled_from([10, 40, 200, 1000]))
    return kind


def dump(doc) -> str:
    raws: list[str] = []

    def plain(x):
        if isinstance(x, Raw):
            raws.append(str(x))
            return f"RAW{len(raws) - 1}X"
        if isinstance(x, dict):
            return {k: plain(v) for k, v in x.items()}
        if isinstance(x, list):
            return [plain(v) for v in x]
        return x

    text = yaml.safe_dump(plain(doc), sort_keys=False, default_flow_style=None, width=200)
    return re.sub(r"RAW(\d+)X", lambda m: raws[int(m[1])], text)


LOCATED = re.compile(r"^fieldc: error: (?P<path>[^\n:]+)(:\d+:\d+)?: [a-z_]+[a-z_.\[\]0-9]*: ")


def check_one(tmp: Path, text: str, note=lambda what: None) -> None:
    """Build text's machine in tmp and check the outcome; note(event) counts outcomes."""
    path = tmp / "m.yaml"
    path.write_text(text, encoding="utf-8")
    out = tmp / "out"
    runner = CliRunner()
    built = runner.invoke(main, ["build", str(path), "-o", str(out), "--quiet"])
    where = f"\n--- machine ---\n{text}\n--- stderr ---\n{built.stderr}"
    assert isinstance(built.exception, (SystemExit, type(None))), (
        f"exception {built.exception!r}{where}"
    )
    assert "Traceback" not in built.stderr, where
    assert built.exit_code in (0, 1, 3), f"exit {built.exit_code}{where}"
    note(f"build exit {built.exit_code}")
    if built.exit_code == 1:
        first = built.stderr.splitlines()[0] + " "
        assert LOCATED.match(first), f"not located{where}"
        assert str(path) in first, where
    if built.exit_code != 0:
        assert not out.exists(), f"a folder after exit {built.exit_code}{where}"
        return
    checked = runner.invoke(main, ["verify", str(out), "--samples", "3000"])
    assert checked.exit_code == 0, f"verify exit {checked.exit_code}{where}\n{checked.stderr}"


@pytest.fixture
def stub_report(monkeypatch):
    monkeypatch.setattr(fieldc.report, "render_report_from_docs", lambda *a, **k: b"<html/>")


@pytest.mark.slow
@settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize="FIELDC_FUZZ_RANDOM" not in os.environ,  # CI: the same examples each run
)
@given(data=st.data())
def test_mutated_machines_are_refused_or_build_and_verify(data, tmp_path_factory, stub_report):
    if not _STARTED:
        _STARTED.append(time.monotonic())
    if time.monotonic() - _STARTED[0] > FUZZ_SECONDS:
        return  # the time bound: no new build after FUZZ_SECONDS
    name = data.draw(st.sampled_from(sorted(BASES)))
    doc = yaml.safe_load(yaml.safe_dump(BASES[name]))  # a deep copy
    for _ in range(data.draw(st.integers(1, 3))):
        data.draw(mutation(doc))
    check_one(tmp_path_factory.mktemp("fuzz"), dump(doc), event)


@pytest.mark.parametrize("name", sorted(BASES))
def test_the_coarse_bases_build_and_verify(name, tmp_path, stub_report):
    check_one(tmp_path, dump(BASES[name]))
