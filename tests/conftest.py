"""Suite-wide settings. Under CI (CI=true, as .ci/run is run) hypothesis is
derandomized: every run of a commit draws the same examples, so a submission's result
does not depend on luck; locally each run explores new examples (and keeps failures in
.hypothesis/, to be turned into explicit @example cases)."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
