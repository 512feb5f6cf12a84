"""The docs tests read the pages with docsgen.markdown (the repository's root on the path
for it); the pages themselves: docspages.py."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
