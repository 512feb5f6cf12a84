"""The benchmark's one table: rows recorded by the bench tests in order, the targets of
issues 7 and 12 judged from them, printed aligned and written as JSON."""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

SECTIONS = {
    "envelope": "1. envelope stage (fieldc.kernel.envelope.Kernel; cell-beams = cells x 541 beams)",
    "shapely": "2. the paper's recipe with shapely 2 (tests/bench/paper_shapely.py), same cells",
    "c": "   compiled C, single core (tests/bench/c_reference/envelope_ref.c, cc -O2)",
    "build": "3. fieldc build / fieldc verify machines/thor.yaml (subprocess)",
    "stages": "   the thor build by stage (staged_build.py: fieldc build's stages, one by one)",
    "scaling": "4. scaling: build time over grid sizes (in-process, warm)",
    "paper": "5. fieldc build --method paper on the 1.1 M-cell paper-3link grid (subprocess)",
    "mounts": "6. fieldc mounts on machines/thor-mounts.yaml (24 candidates; 1 and 2 workers)",
    "urdf": "7. fieldc import urdf: a 5 MB description; the imported ZX200's build against thor's",
    "first run": "8. the first run: pip install . into a new venv; build and verify thor twice",
}


@dataclass(frozen=True)
class Row:
    section: str
    key: str  # stable name for quoting from bench.json
    label: str
    value: float | None  # None: not measured (see note)
    unit: str
    note: str = ""


@dataclass(frozen=True)
class Target:
    label: str
    measured: float | None
    limit: float
    unit: str
    at_least: bool  # True: measured >= limit is met; False: measured < limit is met
    inclusive: bool = False  # with at_least False: measured <= limit is met

    @property
    def met(self) -> bool | None:
        if self.measured is None or not math.isfinite(self.measured):
            return None
        if self.at_least:
            return self.measured >= self.limit
        return self.measured <= self.limit if self.inclusive else self.measured < self.limit

    def text(self) -> str:
        verdict = {True: "met", False: "NOT met", None: "not measured"}[self.met]
        op = ">=" if self.at_least else ("<=" if self.inclusive else "<")
        got = "-" if self.measured is None else f"{self.measured:.3g}"
        return f"{self.label}: {got} {self.unit} (target {op} {self.limit:g}) {verdict}"


class Table:
    def __init__(self) -> None:
        self.rows: list[Row] = []
        self.context: dict = {}

    def add(self, section, key, label, value, unit, note="") -> None:
        v = None if value is None else float(value)
        self.rows.append(Row(section, key, label, v, unit, note))

    def value(self, key: str) -> float | None:
        for r in self.rows:
            if r.key == key:
                return r.value
        return None

    def ratio(self, num: str, den: str) -> float | None:
        a, b = self.value(num), self.value(den)
        return None if a is None or not b else a / b

    def targets(self) -> list[Target]:
        v = self.value
        return [
            Target(
                "thor envelope (exact, 2 threads) / shapely recipe, same cells",
                v("shapely.thor.ratio_subset"),
                300,
                "x",
                True,
            ),
            Target(
                "  the same with the kernel on 1 thread",
                v("shapely.thor.ratio_subset_1t"),
                300,
                "x",
                True,
            ),
            Target(
                "thor envelope (exact, 2 threads) / compiled C (1 core)",
                v("c.thor.ratio_kernel"),
                0.5,
                "",
                True,
            ),
            Target("fieldc build thor: wall time", v("build.thor.seconds"), 60, "s", False),
            Target("fieldc build thor: peak memory", v("build.thor.peak_mb"), 2048, "MB", False),
            Target("fieldc verify thor: wall time", v("verify.thor.seconds"), 60, "s", False),
            Target(
                "scaling: build time exponent in the cell count",
                v("scaling.exponent"),
                1.15,
                "",
                False,
            ),
            # issue 12: ratios within one run, against the C exact pass timed beside each
            Target(
                "issue 12.1: fieldc build thor / C exact pass",
                v("build.thor.passes"),
                4.0,
                "passes",
                False,
                inclusive=True,
            ),  # fmt: skip
            Target(
                "issue 12.2: fieldc verify thor / C exact pass",
                v("verify.thor.passes"),
                2.0,
                "passes",
                False,
                inclusive=True,
            ),  # fmt: skip
            Target(
                "issue 12.3: shapely recipe / fieldc build --method paper, 1.1 M cells",
                v("paper.fine.ratio"),
                300,
                "x",
                True,
            ),  # fmt: skip
            Target(
                "issue 25: fieldc import urdf of about 5 MB of meshes",
                v("urdf.import_5mb.seconds"),
                30,
                "s",
                False,
                inclusive=True,
            ),  # fmt: skip
            Target(
                "issue 12.4: fieldc build thor: peak memory",
                v("build.thor.peak_mb"),
                1024,
                "MB",
                False,
            ),  # fmt: skip
        ]

    def text(self) -> str:
        def fmt(x: float | None) -> str:
            if x is None:
                return "-"
            if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-2):
                return f"{x:.3e}"
            return f"{x:,.3f}" if abs(x) < 100 else f"{x:,.1f}"

        lines = ["", "fieldc benchmark (make bench)"]
        for k, val in self.context.items():
            lines.append(f"  {k}: {val}")
        w_label = max((len(r.label) for r in self.rows), default=10)
        w_val = max((len(fmt(r.value)) for r in self.rows), default=5)
        w_unit = max((len(r.unit) for r in self.rows), default=4)
        order = list(SECTIONS)
        rows = sorted(self.rows, key=lambda r: order.index(r.section))
        section = None
        for r in rows:
            if r.section != section:
                section = r.section
                lines.append("")
                lines.append(SECTIONS[section])
            cols = f"{r.label:<{w_label}}  {fmt(r.value):>{w_val}}  {r.unit:<{w_unit}}"
            lines.append(f"  {cols}  {r.note}".rstrip())
        lines.append("")
        lines.append("targets (issues 7 and 12; load average in the rows' notes)")
        lines.extend("  " + t.text() for t in self.targets())
        return "\n".join(lines) + "\n"

    def as_dict(self) -> dict:
        return {
            "format": "fieldc.bench/1",
            "context": self.context,
            "rows": [asdict(r) for r in self.rows],
            "targets": [{**asdict(t), "met": t.met} for t in self.targets()],
        }

    def write_json(self, path: Path) -> None:
        """Atomically: a temporary file renamed into place."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(self.as_dict(), indent=2) + "\n")
        os.replace(tmp, path)


TABLE = Table()
