"""Expand the generated parts of a docs page.

A marker is an HTML comment alone on a line, replaced by what its generator returns:

    <!-- fieldc:reference machine -->   the machine-file reference table
    <!-- fieldc:catalog -->             the scanner catalog table (every model, every field)
    <!-- fieldc:catalog FAMILY -->      one family's models, for reading (measurement, safety)
    <!-- fieldc:options NAME -->        usage, options and exit codes of `fieldc NAME`
    <!-- fieldc:commands -->            every registered command, one section each
    <!-- fieldc:commands-table PAGE -->  one row per registered command, linked into PAGE

The markers `yaml-fragment`, `yaml-search` and `yaml-error` (above a YAML block) are read
by the docs tests and left in place (an HTML comment shows nothing). Any other marker is
an error.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from docsgen import catalog, commands, machine_ref

MARKER = re.compile(r"^<!--\s*fieldc:(?P<name>[a-z][a-z0-9-]*)(?P<args>[^>]*?)\s*-->[ \t]*$", re.M)
FOR_TESTS = ("yaml-fragment", "yaml-error", "yaml-search")


def _reference(args: str) -> str:
    if args != "machine":
        raise ValueError(f"fieldc:reference knows 'machine', got {args!r}")
    return machine_ref.reference_table()


def _catalog(args: str) -> str:
    return catalog.family_section(args) if args else catalog.catalog_table()


def _no_args(make: Callable[[], str]) -> Callable[[str], str]:
    def generate(args: str) -> str:
        if args:
            raise ValueError(f"this marker takes no arguments, got {args!r}")
        return make()

    return generate


GENERATORS: dict[str, Callable[[str], str]] = {
    "reference": _reference,
    "catalog": _catalog,
    "options": commands.options_section,
    "commands": _no_args(commands.all_commands),
    "commands-table": commands.commands_table,
}


def expand(markdown: str, where: str = "") -> str:
    """markdown with every generator marker replaced by its output."""

    def replace(m: re.Match[str]) -> str:
        name, args = m.group("name"), m.group("args").strip()
        if name in FOR_TESTS:
            return m.group(0)
        generate = GENERATORS.get(name)
        if generate is None:
            known = ", ".join([*GENERATORS, *FOR_TESTS])
            raise ValueError(f"{where}: unknown marker fieldc:{name} (known: {known})")
        return generate(args)

    return MARKER.sub(replace, markdown)
