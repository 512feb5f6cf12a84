"""`fieldc verify`: an independent second opinion on a build folder.

It shares no code with the build's kernel or refinement: its own forward kinematics,
motion bound, subdivision, shapely regions and exact pose evaluator.

The names below are imported on first use: `fieldc.verify.commands` (which every
`fieldc` command loads) does not pull in numba and shapely until verify runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fieldc.verify.result import VerifyResult
    from fieldc.verify.run import verify_build

__all__ = ["VerifyResult", "verify_build"]


def __getattr__(name: str):
    if name == "VerifyResult":
        from fieldc.verify.result import VerifyResult

        return VerifyResult
    if name == "verify_build":
        from fieldc.verify.run import verify_build

        return verify_build
    raise AttributeError(f"module 'fieldc.verify' has no attribute {name!r}")
