"""The search's report page: one map per rotation, mirroring, model and resolution of
the estimated mean field area over the positions, infeasible positions marked by their
reason, the machine's current mount circled with its rank. With slew, one map per offset
as well, and beside each a second map of the estimated slowest permitted slew speed.
Plain HTML with inline SVG, no scripts; same input, same bytes."""

from __future__ import annotations

import html
from collections import defaultdict

from fieldc.machine.values import fmt
from fieldc.mounts.ranking import Row

MARKS = {
    "fov": ("V", "#9e9e9e", "the arm leaves the field of view"),
    "scanner": ("S", "#d32f2f", "the dilated arm reaches the scanner"),
    "range": ("R", "#f57c00", "a distance beyond the model's range"),
    "not-proved": ("P", "#7b1fa2", "not proved (refine's depth limit)"),
    "input": ("I", "#5d4037", "not a valid machine (e.g. a resolution the model lacks)"),
    "error": ("E", "#000000", "the evaluation failed"),
}
SLEW_MARKS = {
    "plane": ("W", "#1565c0", "the dilated arm reaches the scan plane"),
    "side": ("A", "#00838f", "the scan plane holds the slew axis or is on its other side"),
}
ALL_MARKS = {**MARKS, **SLEW_MARKS}
SIZE = 360  # px, the map's plotting square
PAD = 46


def _colour(t: float) -> str:
    """Small areas dark blue, large ones yellow (t in [0, 1])."""
    stops = ((0.0, (13, 8, 135)), (0.5, (204, 71, 120)), (1.0, (240, 249, 33)))
    for (t0, c0), (t1, c1) in zip(stops, stops[1:], strict=False):
        if t <= t1:
            u = 0.0 if t1 == t0 else (t - t0) / (t1 - t0)
            rgb = [round(a + (b - a) * u) for a, b in zip(c0, c1, strict=True)]
            return "#{:02x}{:02x}{:02x}".format(*rgb)
    return "#f0f921"


def _spacing(values: list[float]) -> float:
    u = sorted(set(values))
    gaps = [b - a for a, b in zip(u, u[1:], strict=False) if b - a > 1e-12]
    return min(gaps) if gaps else 0.2


def _area(q) -> float:
    return q.mean_area_m2


def _map(
    rows: list[Row],
    lo: float,
    hi: float,
    title: str,
    value=_area,
    shown: str = "{:.3f} m2",
) -> str:
    """value(quality): what the colour shows (the mean field area by default); shown: its
    format in the tooltips."""
    xs = [r.outcome.candidate.x_m for r in rows]
    ys = [r.outcome.candidate.y_m for r in rows]
    dx, dy = _spacing(xs), _spacing(ys)
    x0, x1 = min(xs) - dx / 2, max(xs) + dx / 2
    y0, y1 = min(ys) - dy / 2, max(ys) + dy / 2
    scale = SIZE / max(x1 - x0, y1 - y0)

    def px(x: float) -> float:
        return PAD + (x - x0) * scale

    def py(y: float) -> float:
        return PAD + (y1 - y) * scale

    w, h = dx * scale, dy * scale
    width, height = 2 * PAD + (x1 - x0) * scale, 2 * PAD + (y1 - y0) * scale
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" '
        f'height="{height:.0f}" font-family="sans-serif" font-size="11">',
        f'<text x="{PAD}" y="16" font-weight="bold">{html.escape(title)}</text>',
        f'<text x="{width - PAD:.0f}" y="{height - 8:.0f}" text-anchor="end">x (m)</text>',
        f'<text x="8" y="{PAD - 8}">y (m)</text>',
    ]
    for r in rows:
        c = r.outcome.candidate
        f = r.outcome.feasibility
        x, y = px(c.x_m) - w / 2, py(c.y_m) - h / 2
        tip = f"{c.label}: "
        if r.rank is not None and r.outcome.quality is not None:
            a = value(r.outcome.quality)
            t = 0.0 if hi <= lo else (a - lo) / (hi - lo)
            tip += f"rank {r.rank}, {shown.format(a)}"
            out.append(
                f'<rect x="{x:.1f}" y="{y:.1f}" width="{w:.1f}" height="{h:.1f}" '
                f'fill="{_colour(t)}"><title>{html.escape(tip)}</title></rect>'
            )
            if r.rank <= 3:
                out.append(
                    f'<text x="{px(c.x_m):.1f}" y="{py(c.y_m) + 4:.1f}" text-anchor="middle" '
                    f'fill="white" font-weight="bold">{r.rank}</text>'
                )
        else:
            letter, colour, _ = ALL_MARKS.get(f.reason, MARKS["error"])
            tip += f.message or f.reason
            out.append(
                f'<rect x="{x:.1f}" y="{y:.1f}" width="{w:.1f}" height="{h:.1f}" fill="#eeeeee" '
                f'stroke="white"><title>{html.escape(tip)}</title></rect>'
                f'<text x="{px(c.x_m):.1f}" y="{py(c.y_m) + 4:.1f}" text-anchor="middle" '
                f'fill="{colour}">{letter}</text>'
            )
        if r.current:
            rank = f"rank {r.rank}" if r.rank is not None else f.reason
            out.append(
                f'<circle cx="{px(c.x_m):.1f}" cy="{py(c.y_m):.1f}" r="{0.45 * min(w, h):.1f}" '
                f'fill="none" stroke="#00c853" stroke-width="3"/>'
                f'<text x="{px(c.x_m):.1f}" y="{py(c.y_m) - 0.5 * h - 3:.1f}" '
                f'text-anchor="middle" fill="#00a040">current ({rank})</text>'
            )
    # axes: x along the bottom, y along the left, metres
    below = py(y0) + 14
    for v in sorted(set(xs)):
        out.append(f'<text x="{px(v):.1f}" y="{below:.1f}" text-anchor="middle">{fmt(v)}</text>')
    for v in sorted(set(ys)):
        out.append(f'<text x="{PAD - 4}" y="{py(v) + 4:.1f}" text-anchor="end">{fmt(v)}</text>')
    out.append("</svg>")
    return "\n".join(out)


def _speed(q) -> float:
    return q.slowest_speed_dps


def page(
    machine: str,
    rows: list[Row],
    builds: list[dict],
    coarsen: float,
    scanner: str | None = None,
) -> bytes:
    """scanner: with slew, the searched scanner's name ("" for `scanner:`): the maps are
    per offset too, each with a map of the slowest permitted slew speed beside it."""
    slewing = scanner is not None
    views: dict[tuple, list[Row]] = defaultdict(list)
    for r in rows:
        views[r.outcome.candidate.view].append(r)
    areas = [r.outcome.quality.mean_area_m2 for r in rows if r.outcome.quality is not None]
    lo, hi = (min(areas), max(areas)) if areas else (0.0, 1.0)
    speeds = [
        r.outcome.quality.slowest_speed_dps
        for r in rows
        if r.outcome.quality is not None and r.outcome.quality.slowest_speed_dps is not None
    ]
    s_lo, s_hi = (min(speeds), max(speeds)) if speeds else (0.0, 1.0)
    n = sum(1 for r in rows if r.outcome.candidate.index >= 0)
    k = sum(1 for r in rows if r.rank is not None and r.outcome.candidate.index >= 0)
    current = next((r for r in rows if r.current), None)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>fieldc mounts: {html.escape(machine)}</title>",
        "<style>body{font-family:sans-serif;margin:2em;max-width:80em}"
        "figure{display:inline-block;margin:0.5em}table{border-collapse:collapse}"
        "td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:right}</style>",
        "</head><body>",
        f"<h1>Scanner mounts for {html.escape(machine)}</h1>",
        f"<p>{n} candidates, {k} feasible ({100 * k / max(n, 1):.0f} %). Colour: the "
        f"estimated mean field area over poses (dark = {lo:.3f} m&sup2;, yellow = "
        f"{hi:.3f} m&sup2;), from exact requirements on the lookup grid coarsened "
        f"{fmt(coarsen)} times. Numbers: the three best ranks.</p>",
    ]
    if slewing:
        who = f"scanner '{html.escape(scanner)}'" if scanner else "the scanner"
        parts.append(
            f"<p>The search moves {who} and its scan plane (offset). Beside each map of the "
            "area, a map of the estimated slowest permitted slew speed over the coarse "
            f"cells (dark = {s_lo:g} deg/s, yellow = {s_hi:g} deg/s: faster is better); "
            "the ranks are by area.</p>"
        )
    if current is not None:
        where = (
            f"ranks {current.rank} of {k}"
            if current.rank is not None
            else f"is infeasible ({html.escape(current.outcome.feasibility.reason)})"
        )
        parts.append(f"<p>The machine's current mount (circled) {where}.</p>")
    marks = ALL_MARKS if slewing else MARKS
    legend = "".join(
        f'<li><b style="color:{c}">{letter}</b> {html.escape(text)}</li>'
        for letter, c, text in marks.values()
    )
    parts.append(f"<ul>{legend}</ul>")
    for view, members in sorted(views.items(), key=lambda kv: kv[0]):
        plane = f"offset {fmt(view[0])} m, " if slewing else ""
        rot, mirrored, model, res = view[1:] if slewing else view
        title = (
            f"{plane}rotation {fmt(rot)} deg{', mirrored' if mirrored else ''}, {model} at "
            f"{fmt(res)} deg"
        )
        parts.append(f"<figure>{_map(members, lo, hi, title)}</figure>")
        if slewing:
            speed_map = _map(members, s_lo, s_hi, f"{title}: slowest slew speed", _speed,
                             "slowest slew speed {:g} deg/s")  # fmt: skip
            parts.append(f"<figure>{speed_map}</figure>")
    if builds:
        parts.append("<h2>Full builds</h2><table><tr>")
        head: tuple[str, ...] = ("rank", "label", "mean_area_m2", "estimate_m2", "estimate_error",
                                 "largest_mm", "verified", "folder")  # fmt: skip
        if slewing:
            head = (*head[:5], "slowest_speed_dps", "estimate_speed_dps", *head[5:])
        parts.append("".join(f"<th>{h}</th>" for h in head) + "</tr>")
        for b in builds:
            cells = "".join(f"<td>{html.escape(str(b[h]))}</td>" for h in head)
            parts.append(f"<tr>{cells}</tr>")
        parts.append("</table>")
    parts.append("</body></html>\n")
    return "\n".join(parts).encode()
