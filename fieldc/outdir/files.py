"""Reading a build folder's files without trusting them (docs/runtime-input.md).

A build folder may have been copied, edited or tampered with. Its files are read only
when they are regular files (a symlink to one is fine; a device, a named pipe, a socket
or a folder is refused without reading from it), at most `limit_bytes` long, and JSON is
decoded only within bounds: UTF-8, nesting at most MAX_DEPTH deep, integers within
+-MAX_INT (exactly representable as doubles), no NaN or infinities. Every failure is an
InputError naming the file (and the line and column where known): exit 1, never a
traceback, never a hang, never gigabytes of memory.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fieldc.errors import InputError, Problem

if TYPE_CHECKING:
    from fieldc.machine import Machine

MiB = 1024 * 1024
# lookup.json holds one field index per cell: at most MAX_CELLS (5 million) of them, a few
# bytes each; the other files are far smaller (certificate.json, fields.json: kilobytes
# to a few MiB). A build never writes more than these.
MAX_LOOKUP_BYTES = 64 * MiB
MAX_JSON_BYTES = 16 * MiB
MAX_DEPTH = 32  # fieldc writes at most 5 levels
MAX_INT = 2**53  # larger integers are not exact as doubles; no build writes one
_MAX_INT_DIGITS = len(str(MAX_INT))
_DIGITS_AS_ZERO = bytes.maketrans(b"123456789E", b"000000000e")
_RISKY = (b"0" * 16, b"e000", b"e+000", b"e-000")


def limit_of(name: str) -> int:
    """The size limit of a build folder's file, bytes: machine.yaml has the machine
    loader's (MAX_FILE_BYTES), lookup.json MAX_LOOKUP_BYTES, any other MAX_JSON_BYTES."""
    if name == "machine.yaml":
        from fieldc.machine.check import MAX_FILE_BYTES

        return MAX_FILE_BYTES
    return MAX_LOOKUP_BYTES if name == "lookup.json" else MAX_JSON_BYTES


def _fail(
    path: str | os.PathLike[str], message: str, line: int | None = None, col: int | None = None
) -> InputError:
    return InputError(Problem(os.fspath(path), line, col, "", message))


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_regular(
    path: str | os.PathLike[str], limit_bytes: int, missing: str = "no such file"
) -> bytes:
    """The bytes of the regular file at path (symlinks followed to a regular file only).

    Raises InputError naming the file when it is missing (with `missing` as the message),
    is not a regular file (nothing is read from it: no device is opened, a named pipe is
    opened non-blocking and never read), is longer than limit_bytes, or cannot be read."""
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(path, info.st_mode)
        _check_size(path, info.st_size, limit_bytes)
        # O_NONBLOCK: should the name have been swapped for a named pipe since the stat,
        # open() returns at once instead of waiting for a writer; fstat then refuses it.
        flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0)
        fd = os.open(path, flags | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise _fail(path, missing) from None
    except OSError as exc:
        raise _fail(path, f"cannot be read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(path, info.st_mode)
        _check_size(path, info.st_size, limit_bytes)
        chunks = []
        left = limit_bytes + 1  # one byte more shows a file that grew past the limit
        while left > 0:
            chunk = os.read(fd, min(left, MiB))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as exc:
        raise _fail(path, f"cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    _check_size(path, len(data), limit_bytes)
    return data


def _not_regular(path, mode: int) -> InputError:
    return _fail(
        path,
        f"is {_kind(mode)}, expected a regular file (a build writes plain files; "
        "nothing was read from it)",
    )


def _check_size(path, size: int, limit_bytes: int) -> None:
    if size > limit_bytes:
        raise _fail(
            path,
            f"is larger than {_size_text(limit_bytes)} ({size} bytes or more), more than a "
            "build writes",
        )


def _size_text(n: int) -> str:
    return f"{n // MiB} MiB" if n % MiB == 0 else f"{n} bytes"


class _Refused(Exception):
    """A number the decoder refuses (raised from its hooks)."""

    def __init__(self, literal: str, message: str):
        super().__init__(message)
        self.literal = literal
        self.message = message


def _risky(data: bytes) -> bool:
    """data holds a run of 16 digits or a 3-digit exponent (in C: bytes.translate)."""
    flat = data.translate(_DIGITS_AS_ZERO)
    return any(pattern in flat for pattern in _RISKY)


def _parse_int(text: str) -> int:
    digits = text.lstrip("-")
    if len(digits) > _MAX_INT_DIGITS or abs(int(text)) > MAX_INT:
        raise _Refused(
            text, f"the integer {_short(text)} is out of range (at most 2**53 in magnitude)"
        )
    return int(text)


def _parse_float(text: str) -> float:
    value = float(text)
    if value - value != 0:  # inf (NaN cannot arise from a JSON number)
        raise _Refused(text, f"the number {_short(text)} is too large for a double")
    return value


def _parse_constant(text: str) -> float:
    raise _Refused(text, f"{text} is not a JSON number (expected a finite number)")


def _short(text: str) -> str:
    return text if len(text) <= 24 else f"{text[:12]}...{text[-6:]} ({len(text)} characters)"


def parse_json(path: str | os.PathLike[str], data: bytes) -> Any:
    """Decode a build folder's JSON file within the bounds of the module docstring.
    Raises InputError naming the file, with line and column where known."""
    import json

    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, col = _line_col_of_byte(data, exc.start)
        raise _fail(path, f"not UTF-8 text: byte 0x{data[exc.start]:02x}", line, col) from None
    # Only a run of 16 digits can make an integer beyond 2**53, and only a 3-digit
    # exponent (or such a run) a float beyond the doubles: without either, json's own
    # C number parsing is exact and the hooks (a Python call per number) are skipped.
    risky = _risky(data)
    try:
        doc = json.loads(
            text,
            parse_int=_parse_int if risky else None,
            parse_float=_parse_float if risky else None,
            parse_constant=_parse_constant,
        )
    except json.JSONDecodeError as exc:
        cut = " (truncated?)" if exc.pos >= len(text.rstrip()) - 1 else ""
        raise _fail(path, f"not valid JSON{cut}: {exc.msg}", exc.lineno, exc.colno) from None
    except RecursionError:
        raise _fail(path, f"nested deeper than {MAX_DEPTH} levels of [ and {{") from None
    except _Refused as exc:
        at_line, at_col = _line_col_of_literal(text, exc.literal)
        raise _fail(path, exc.message, at_line, at_col) from None
    # Nesting needs as many opening brackets: with few in the text (strings included),
    # the walk is skipped.
    if text.count("[") + text.count("{") > MAX_DEPTH and _depth(doc) > MAX_DEPTH:
        raise _fail(path, f"nested deeper than {MAX_DEPTH} levels of [ and {{")
    return doc


def read_json(path: str | os.PathLike[str], missing: str = "no such file") -> Any:
    """read_regular (with the file's size limit) and parse_json in one."""
    return parse_json(path, read_regular(path, limit_of(Path(path).name), missing))


_CONTAINERS = (dict, list)  # what json.loads makes (exact types)


def _depth(doc: Any) -> int:
    """Nesting depth of decoded JSON (a scalar is 0), iteratively; stops past MAX_DEPTH."""
    deepest = 0
    stack = [(doc, 1)]
    while stack:
        node, depth = stack.pop()
        if not isinstance(node, (dict, list)):
            continue
        children = node.values() if isinstance(node, dict) else node
        deepest = max(deepest, depth)
        if deepest > MAX_DEPTH:
            return deepest
        stack += [(c, depth + 1) for c in children if type(c) in _CONTAINERS]
    return deepest


def _line_col_of_byte(data: bytes, index: int) -> tuple[int, int]:
    before = data[:index]
    start = before.rfind(b"\n") + 1
    return before.count(b"\n") + 1, len(before[start:].decode("utf-8", "replace")) + 1


def _line_col_of_literal(text: str, literal: str) -> tuple[int | None, int | None]:
    """Where a refused number first stands on its own in text (None if not found)."""
    match = re.search(r"(?<![\w.+-])" + re.escape(literal) + r"(?![\w.])", text)
    if match is None:
        return None, None
    before = text[: match.start()]
    return before.count("\n") + 1, match.start() - (before.rfind("\n") + 1) + 1


def build_machine(path: str | os.PathLike[str], data: bytes) -> Machine:
    """The machine of a build folder's machine.yaml, from its bytes as read (and hashed):
    checked as `fieldc build` checks it, except that the files it names (a workload) are
    not looked up: they were read at build time and are not copied beside it. Raises
    InputError with the located problems."""
    from fieldc.machine import check_machine_text

    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, col = _line_col_of_byte(data, exc.start)
        raise _fail(path, f"not UTF-8 text: byte 0x{data[exc.start]:02x}", line, col) from None
    return check_machine_text(text, os.fspath(path), look_up_files=False)
