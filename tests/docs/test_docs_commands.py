"""Every `fieldc ...` command line in the docs and the README parses with the click
command's own parser: a real command with real options and values.

Checked: every line of a shell block (```sh, bash, console, shell, or no language), every
indented code line, and every inline code span that starts with `fieldc `. In running
text a span may leave out required arguments (`fieldc verify` passes); in a block it may
not.
"""

from __future__ import annotations

import re

import pytest
from docspages import page_paths, shown

from docsgen.cmdline import CommandLineError, check_args, fieldc_invocations
from docsgen.markdown import read_page

SHELL = ("sh", "bash", "console", "shell", "")
INDENTED = re.compile(r"^ {4,}(\$ )?(\S*/)?fieldc( |$)")


def joined_lines(text: str) -> list[tuple[int, str]]:
    """(0-based first line, line) of a shell block, a line ending in `\\` joined with the
    next as the shell joins them."""
    out: list[tuple[int, str]] = []
    pending: tuple[int, str] | None = None
    for k, line in enumerate(text.splitlines()):
        start, head = pending if pending else (k, "")
        if line.endswith("\\"):
            pending = (start, head + line[:-1] + " ")
            continue
        pending = None
        out.append((start, head + line))
    if pending:
        out.append(pending)
    return out


def command_lines() -> list[tuple[str, str, bool]]:
    """(where, line, allow_missing) for every fieldc command line of every page."""
    found = []
    for path in page_paths():
        page = read_page(path)
        for block in page.blocks:
            if block.language not in SHELL:
                continue
            for k, line in joined_lines(block.text):
                found.append((f"{shown(path)}:{block.line + 1 + k}", line, False))
        previous_blank = True
        for n, text in page.prose:
            if previous_blank and INDENTED.match(text):
                found.append((f"{shown(path)}:{n}", text, False))
            previous_blank = not text.strip() or (previous_blank and text.startswith("    "))
        for n, code in page.inline_code():
            if re.match(r"^(\S*/)?fieldc( |$)", code):
                found.append((f"{shown(path)}:{n}", code, True))
    return found


def test_every_command_line_parses():
    checked, failures = 0, []
    for where, line, allow_missing in command_lines():
        for args in fieldc_invocations(line):
            checked += 1
            try:
                check_args(args, allow_missing=allow_missing)
            except CommandLineError as exc:
                failures.append(f"{where}: {exc}")
    assert not failures, "\n".join(failures)
    assert checked >= 40, f"only {checked} fieldc command lines found: is the scan broken?"


def test_every_command_is_shown_somewhere():
    from fieldc.cli import main

    used = set()
    for _, line, _ in command_lines():
        for args in fieldc_invocations(line):
            if args and not args[0].startswith("-"):
                used.add(args[0])
    missing = [name for name in main.commands if name not in used]
    assert not missing, f"commands no page shows an example of: {missing}"


@pytest.mark.parametrize(
    "line, expected",
    [
        ("fieldc biuld machines/thor.yaml", "no such command 'biuld'"),
        ("fieldc build machines/thor.yaml --metod paper", "No such option '--metod'"),
        ("fieldc build machines/thor.yaml --method best", "'best' is not one of"),
        ("fieldc build", "Missing argument 'MACHINE_FILE'"),
        ("fieldc build a.yaml b.yaml", "unexpected extra argument (b.yaml)"),
        ("fieldc upload out/thor --level 7", "7 is not in the range 2<=x<=4"),
        ("fieldc upload out/thor --port", "'--port' requires an argument"),
        ("fieldc --bogus build x.yaml", "unknown option '--bogus'"),
    ],
)
def test_a_wrong_command_line_fails(line, expected):
    (args,) = fieldc_invocations(line)
    with pytest.raises(CommandLineError) as exc:
        check_args(args)
    assert expected in str(exc.value)


@pytest.mark.parametrize(
    "line",
    [
        "fieldc build machines/thor.yaml -o /tmp/x --method paper --json",
        "fieldc upload out/thor --port socket://127.0.0.1:2112",  # the folder need not exist
        "fieldc select out/thor 30 -60 -90 -40 --json",
        "fieldc verify --help",
        "fieldc --version",
    ],
)
def test_a_right_command_line_passes(line):
    (args,) = fieldc_invocations(line)
    check_args(args)


def test_invocations_are_found_in_shell_lines():
    line = "$ FIELDC_PASSWORD=x .venv/bin/fieldc upload out/a --dry-run | head  # note"
    assert fieldc_invocations(line) == [["upload", "out/a", "--dry-run"]]
    assert fieldc_invocations("make run && fieldc verify out/a; echo done") == [["verify", "out/a"]]
    assert fieldc_invocations("some-angle-source | fieldc monitor out/a") == [["monitor", "out/a"]]
    assert fieldc_invocations("fieldcx build") == []


def test_continued_lines_are_joined():
    text = "A=1 \\\n  fieldc build \\\n  m.yaml --json\nfieldc verify out/m\n"
    (first, one), (second, two) = joined_lines(text)
    assert (first, one.split()) == (0, ["A=1", "fieldc", "build", "m.yaml", "--json"])
    assert (second, two) == (3, "fieldc verify out/m")


def test_running_text_may_leave_out_arguments_but_not_add_options():
    check_args(["verify"], allow_missing=True)
    with pytest.raises(CommandLineError):
        check_args(["verify"])
    with pytest.raises(CommandLineError):
        check_args(["verify", "--nope"], allow_missing=True)
