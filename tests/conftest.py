"""Suite-wide settings. Under CI (CI=true, as .ci/run is run) hypothesis is
derandomized: every run of a commit draws the same examples, so a submission's result
does not depend on luck; locally each run explores new examples (and keeps failures in
.hypothesis/, to be turned into explicit @example cases).

Ctrl-C as a user presses it: a shell starts a background job (`make test &`, nohup)
with SIGINT ignored, and an ignored signal stays ignored in every child, so the tests
that send SIGINT to a command would see it ignored. The suite restores Python's own
handler; children then start with the default action, as from a terminal."""

import os
import signal

from hypothesis import settings

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
