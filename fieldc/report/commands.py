"""`fieldc report OUTDIR`: rewrite OUTDIR/report.html from the folder's files."""

from __future__ import annotations

import click

REPORT_EPILOG = """\b
Reads machine.yaml, fields.json, lookup.json, certificate.json and, when
`fieldc verify OUTDIR` has written it, verify.json; writes OUTDIR/report.html
atomically (or the file given with --output).

\b
Exit codes:
  0  report written
  1  the folder cannot be read (a file missing, no regular file, too large, or
     not decodable; see docs/runtime-input.md), or --map names no joint
  2  usage error
"""


def _map_option(ctx, param, value: str | None) -> tuple[str, str] | None:
    if value is None:
        return None
    names = tuple(n.strip() for n in value.split(","))
    if len(names) != 2 or not all(names):
        raise click.BadParameter(f"expected two joint names, JOINT,JOINT; got {value!r}")
    return names  # type: ignore[return-value]


@click.command(epilog=REPORT_EPILOG)
@click.argument("outdir", type=click.Path(file_okay=False))
@click.option(
    "--map",
    "map_joints",
    metavar="JOINT,JOINT",
    callback=_map_option,
    default=None,
    help="The two joints of the lookup map (default: the first two).",
)
@click.option(
    "--output",
    "-o",
    "output",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the report here instead of OUTDIR/report.html.",
)
@click.option("--quiet", "-q", is_flag=True, help="No message on stderr.")
def report(outdir: str, map_joints: tuple[str, str] | None, output: str | None, quiet: bool):
    """Draw the build in OUTDIR as one self-contained HTML page (figures and tables),
    e.g. after `fieldc verify OUTDIR` to include its result."""
    from pathlib import Path

    from fieldc.report.render import render_report
    from fieldc.report.write import write_atomically

    data = render_report(Path(outdir), map_joints=map_joints)
    target = Path(output) if output else Path(outdir) / "report.html"
    write_atomically(target, data)
    if not quiet:
        click.echo(f"fieldc: wrote {target} ({len(data) / 1e6:.2f} MB)", err=True)
