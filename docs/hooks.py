"""mkdocs hook: expands the `<!-- fieldc:... -->` markers of every page (docsgen.markers)
at build time, so the generated tables come from the code of this checkout."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from docsgen.markers import expand  # noqa: E402


def on_page_markdown(markdown, page, config, files):  # noqa: ANN001, ANN201
    return expand(markdown, page.file.src_uri)
