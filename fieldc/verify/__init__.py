"""`fieldc verify`: an independent second opinion on a build folder.

It shares no code with the build's kernel or refinement: its own forward kinematics,
motion bound, subdivision, shapely regions and exact pose evaluator.
"""

from fieldc.verify.result import VerifyResult
from fieldc.verify.run import verify_build

__all__ = ["VerifyResult", "verify_build"]
