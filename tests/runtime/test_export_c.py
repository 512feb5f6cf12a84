"""The C export, compiled with the system C compiler, agrees with the Python runtime on
100,000 random poses (boundary values, values just outside, NaN and inf included)."""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from runtimehelpers import write_folder

from fieldc.errors import InputError
from fieldc.runtime import load
from fieldc.runtime.export_c import export_c

CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (cc, gcc, clang) on PATH")
CFLAGS = ["-O2", "-std=c99", "-Wall", "-Werror", "-Wextra", "-Wpedantic", "-Wconversion"]
N_POSES = 100_000

DRIVER = r"""
#include <stdio.h>
#include "fieldc_select.h"

/* reads FIELDC_JOINTS doubles per pose (native byte order) from argv[1];
   prints the selected field, its activation and LFErec field per pose */
int main(int argc, char **argv)
{
    double pose[FIELDC_JOINTS];
    FILE *f;
    if (argc != 2 || (f = fopen(argv[1], "rb")) == NULL) {
        return 2;
    }
    while (fread(pose, sizeof pose[0], FIELDC_JOINTS, f) == FIELDC_JOINTS) {
        int field = fieldc_select(pose);
        printf("%d %d %d\n", field, fieldc_activation(field), fieldc_lferec_field(field));
    }
    fclose(f);
    return 0;
}
"""


def random_poses(rt, rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, n_joints) float64 degrees: uniform over the box widened by 5 % each side, with
    a third of the angles replaced by edges (exact, one ulp off, 1e-9 off), range ends
    and values just outside; the last 200 rows hold a NaN or an infinity."""
    joints = rt.build.joints
    poses = np.empty((n, len(joints)))
    for j, joint in enumerate(joints):
        span = joint.max_deg - joint.min_deg
        poses[:, j] = rng.uniform(joint.min_deg - 0.05 * span, joint.max_deg + 0.05 * span, n)
        e = np.array(rt.edges_deg[j])
        special = np.concatenate(
            [
                e,
                np.nextafter(e, -np.inf),
                np.nextafter(e, np.inf),
                e - 1e-9,
                e + 1e-9,
                [joint.min_deg - 1e-12, joint.max_deg + 1e-12, -0.0, 0.0],
            ]
        )
        pick = rng.random(n) < 1 / 3
        poses[pick, j] = rng.choice(special, size=int(pick.sum()))
    bad = rng.choice([np.nan, np.inf, -np.inf], size=200)
    poses[-200:, :][np.arange(200), rng.integers(0, len(joints), 200)] = bad
    return poses


def compile_and_run(folder: Path, work: Path, poses: np.ndarray) -> np.ndarray:
    """(n, 3) int: C's field, activation and LFErec field per pose."""
    header, source = export_c(folder, work / "c")
    driver = work / "driver.c"
    driver.write_text(DRIVER)
    exe = work / "driver"
    subprocess.run(
        [CC, *CFLAGS, "-I", str(header.parent), str(source), str(driver), "-o", str(exe)],
        check=True,
        capture_output=True,
    )
    data = work / "poses.bin"
    np.ascontiguousarray(poses, dtype=np.float64).tofile(data)
    out = subprocess.run([str(exe), str(data)], check=True, capture_output=True, text=True)
    return np.array(out.stdout.split(), dtype=np.int64).reshape(-1, 3)


def python_answers(rt, poses: np.ndarray) -> np.ndarray:
    """(n, 3) int: the Python runtime's field (-1 for stop and for a broken reading, as
    the C code answers those), activation and LFErec field."""
    out = np.empty((len(poses), 3), dtype=np.int64)
    for i, pose in enumerate(poses.tolist()):
        if not all(math.isfinite(a) for a in pose):
            with pytest.raises(InputError):
                rt.select(pose)
            out[i] = (-1, -1, -1)
            continue
        sel = rt.select(pose)
        a = sel.activation
        out[i] = (-1, -1, -1) if sel.stop else (sel.field, a.value, a.lferec_field)
    return out


CASES = {
    "host-stop": dict(model="LMS111", selection="host", outside="stop", n_fields=10),
    "inputs-fallback": dict(model="LMS111", selection="inputs", outside="fallback", n_fields=4),
    "telegram-tim": dict(
        model="TiM781",
        selection="telegram",
        outside="fallback",
        n_fields=16,
        beams=811,
        joints=(("boom", -20.0, 70.0, 2.0), ("stick", -150.0, -30.0, 3.7), ("j", 0.0, 0.1, 0.1)),
    ),
}


@needs_cc
@pytest.mark.parametrize("case", CASES)
def test_c_and_python_agree_on_100000_poses(tmp_path, case):
    folder = write_folder(tmp_path / case, **CASES[case])
    rt = load(folder)
    poses = random_poses(rt, np.random.default_rng(7), N_POSES)
    c = compile_and_run(folder, tmp_path, poses)
    py = python_answers(rt, poses)
    mismatch = np.flatnonzero((c != py).any(axis=1))
    assert mismatch.size == 0, [(poses[i].tolist(), c[i], py[i]) for i in mismatch[:5]]
    # the sample really exercised every kind of answer
    assert (py[:, 0] == -1).sum() >= 200
    inside = np.array([rt.cell_of(p) is not None for p in poses[:-200].tolist()])
    assert 0.2 < inside.mean() < 0.95
    assert len(np.unique(py[:, 0])) >= min(rt.build.n_fields, 4)


def test_export_is_deterministic_and_refuses_a_changed_folder(tmp_path, small_folder):
    h1, s1 = export_c(small_folder, tmp_path / "a")
    h2, s2 = export_c(small_folder, tmp_path / "b")
    assert h1.read_bytes() == h2.read_bytes() and s1.read_bytes() == s2.read_bytes()
    text = h1.read_text()
    assert "#define FIELDC_JOINTS 3" in text and "#define FIELDC_FIELDS 10" in text
    assert load(small_folder).build.hashes["lookup.json"] in text
    default_header, _ = export_c(small_folder)
    assert default_header.parent == small_folder / "c"
    lookup = small_folder / "lookup.json"
    lookup.write_text(lookup.read_text().replace('"selection": "host"', '"selection": "inputs"'))
    with pytest.raises(InputError, match="lookup.json: its sha256 does not match"):
        export_c(small_folder, tmp_path / "c")
    assert not (tmp_path / "c").exists()
