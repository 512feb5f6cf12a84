"""The command line: a thin click layer. Each command turns options into one call and
prints the result; heavy imports live inside the commands.

Exit codes: 0 ok, 1 bad input, 2 usage, 3 not proved / verification failed,
4 device or connection failure.
"""

from __future__ import annotations

import json
import sys

import click

from fieldc import __version__
from fieldc.errors import FieldcError

EXIT_CODES_HELP = """\b
Exit codes:
  0  ok
  1  bad input (the message names file, line, key and what was expected)
  2  usage error
  3  not proved / verification failed
  4  device or connection failure
"""


class FieldcGroup(click.Group):
    """Turns every FieldcError into its message on stderr and its exit code, in one place."""

    def invoke(self, ctx: click.Context):  # type: ignore[override]
        try:
            return super().invoke(ctx)
        except FieldcError as exc:
            click.echo(f"fieldc: error: {exc}", err=True)
            sys.exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("fieldc: interrupted", err=True)
            sys.exit(130)


@click.group(cls=FieldcGroup, epilog=EXIT_CODES_HELP)
@click.version_option(__version__, prog_name="fieldc")
def main() -> None:
    """fieldc compiles a machine description (YAML: a planar arm and a laser scanner)
    into scanner fields that provably cover the arm, a pose-to-field lookup and a
    certificate.

    The LMS/TiM scanners it targets are measurement sensors, not certified safety
    devices: fieldc's fields are a "last line of defence" demonstrator on such a device.
    """
    from fieldc.memory import keep_freed_memory

    keep_freed_memory()  # freed arrays are reused, not handed back (fieldc.memory)


def emit_json(data: object) -> None:
    """Data goes to stdout as JSON, one document, sorted keys."""
    click.echo(json.dumps(data, indent=2, sort_keys=True))


@main.command(epilog=EXIT_CODES_HELP)
@click.argument("machine_file", type=click.Path(dir_okay=False))
@click.option(
    "-o",
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder (default: out/<name>/). Replaced atomically.",
)
@click.option(
    "--method",
    type=click.Choice(["fieldc", "paper"]),
    default="fieldc",
    show_default=True,
    help="fieldc: proved fields. paper: the paper's section 4 (sampled poses, single rays, "
    "bare centre lines); proves nothing, for comparison.",
)
@click.option("--quiet", "-q", is_flag=True, help="No summary or progress on stderr.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
def build(machine_file: str, out_dir: str | None, method: str, quiet: bool, as_json: bool):
    """Build MACHINE_FILE into an output folder: machine.yaml, fields.json, lookup.json,
    certificate.json, fields.cola (LMS/TiM models only) and report.html; the summary goes to
    stderr (--json: stdout)."""
    from fieldc.build import build_machine_file
    from fieldc.progress import Progress

    progress = Progress(enabled=not quiet)
    summary = build_machine_file(machine_file, out_dir, method=method, progress=progress)
    if not quiet:
        for line in summary.warnings:
            click.echo(f"fieldc: warning: {line}", err=True)
        click.echo(summary.text(), err=True)
    if as_json:
        emit_json(summary.as_dict())


from fieldc.sick.commands import emulate, upload  # noqa: E402

main.add_command(upload)
main.add_command(emulate)


from fieldc.runtime.commands import export_c, monitor, select  # noqa: E402

main.add_command(select)
main.add_command(export_c)
main.add_command(monitor)


from fieldc.verify.commands import verify  # noqa: E402

main.add_command(verify)


from fieldc.report.commands import report  # noqa: E402

main.add_command(report)


from fieldc.export.commands import export  # noqa: E402

main.add_command(export)

from fieldc.mounts.commands import mounts  # noqa: E402

main.add_command(mounts)

if __name__ == "__main__":  # pragma: no cover
    main()
