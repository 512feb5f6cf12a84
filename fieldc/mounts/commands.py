"""`fieldc mounts`: the click layer (one call, its result printed)."""

from __future__ import annotations

import click

MOUNTS_EPILOG = """\b
Exit codes:
  0  ok
  1  bad input: the machine or search file (file:line:col, key, what was expected)
  2  usage error
  3  a full build of a best mount was not proved or failed verification
  4  the dask scheduler cannot be reached, or the cluster lost every worker
"""


@click.command(epilog=MOUNTS_EPILOG)
@click.argument("machine_file", type=click.Path(dir_okay=False))
@click.option(
    "--search",
    "search_file",
    type=click.Path(dir_okay=False),
    default=None,
    help="A file with the search's mounts: section (default: the machine file's own).",
)
@click.option(
    "-o",
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder (default: out/<name>-mounts/). Replaced atomically, only when the "
    "search has finished.",
)
@click.option(
    "--top",
    type=click.IntRange(min=0),
    default=3,
    show_default=True,
    help="Full proved and verified builds of the best N, in OUTDIR/<rank>-<label>/.",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes of the local Dask cluster (default: one per core).",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on an existing Dask cluster, e.g. tcp://host:8786 (its workers need fieldc "
    "installed; they get the machine as text, no file).",
)
@click.option("--quiet", "-q", is_flag=True, help="No summary or progress on stderr.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
def mounts(
    machine_file: str,
    search_file: str | None,
    out_dir: str | None,
    top: int,
    workers: int | None,
    scheduler: str | None,
    quiet: bool,
    as_json: bool,
) -> None:
    """Search where to mount the scanner: every candidate of the search space (positions,
    rotations, mirroring, models, resolutions; with slew, one scanner's scan plane offset)
    is checked exactly as `fieldc build` would check it (field of view, the arm reaching
    the scanner, range) and ranked by its estimated mean field area (with slew, the
    slowest permitted slew speed beside it). Writes ranking.csv, ranking.json, best.yaml
    (the machine file with the best mount, comments kept), report.html (maps of the
    ranking) and full builds of the best mounts and of the current one."""
    from fieldc.mounts.run import search_mounts
    from fieldc.output import emit_json
    from fieldc.progress import Progress

    if workers is not None and scheduler is not None:
        raise click.UsageError("give --workers or --scheduler, not both")
    result = search_mounts(
        machine_file,
        search_file,
        out_dir,
        top=top,
        workers=workers,
        scheduler=scheduler,
        progress=Progress(enabled=not quiet),
    )
    if not quiet:
        click.echo(result.text(), err=True)
    if as_json:
        emit_json(result.as_dict())
