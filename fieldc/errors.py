"""The one small tree of errors the core raises; the CLI maps them to exit codes.

FieldcError          base
├── InputError       bad input (exit 1): carries every problem found, as Problem rows
├── CoverageError    not proved / verification failed (exit 3)
└── DeviceError      device or connection failure (exit 4)
"""

from __future__ import annotations

from dataclasses import dataclass

MAX_PROBLEMS = 20


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input, located as precisely as known."""

    path: str  # file name as the user gave it
    line: int | None  # 1-based
    col: int | None  # 1-based
    key: str  # key path, e.g. "arm.joints[1].range"; "" for the whole file
    message: str  # what was expected, what arrived

    def __str__(self) -> str:
        where = self.path
        if self.line is not None:
            where += f":{self.line}"
            if self.col is not None:
                where += f":{self.col}"
        key = f" {self.key}:" if self.key else ""
        return f"{where}:{key} {self.message}"


class FieldcError(Exception):
    """Base of every error fieldc reports to a user without a traceback."""

    exit_code = 1


class InputError(FieldcError):
    """Bad input: one or more problems, reported together (capped at MAX_PROBLEMS)."""

    exit_code = 1

    def __init__(self, problems: list[Problem] | Problem | str):
        if isinstance(problems, (Problem, str)):
            problems = [problems]  # type: ignore[list-item]
        self.problems: list[Problem | str] = list(problems)  # type: ignore[arg-type]
        super().__init__(self.render())

    def render(self) -> str:
        shown = [str(p) for p in self.problems[:MAX_PROBLEMS]]
        more = len(self.problems) - len(shown)
        if more > 0:
            shown.append(f"... and {more} more problem{'s' if more > 1 else ''}")
        return "\n".join(shown)


class CoverageError(FieldcError):
    """A field does not provably cover its poses, or a check of a build failed."""

    exit_code = 3


class DeviceError(FieldcError):
    """The scanner or the connection to it failed."""

    exit_code = 4
