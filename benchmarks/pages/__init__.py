"""The results pages (docs/results/*.md), their tables generated from benchmarks/results/*.json.

    python -m benchmarks.pages            # rewrite every marked span of the pages and README.md
    python -m benchmarks.pages --check    # exit 1 and name the stale spans; nothing written

One module per page registers its renderings (``core.rendering``); importing this package registers
them all.  Adding a section: put its JSON in benchmarks/results/, register a rendering that turns it
into Markdown, and put the markers ``<!-- name -->`` ``<!-- /name -->`` where the page shows it.
"""

from . import fidelity, hardening, live, optimiser, rides, robot, speed, tuning  # noqa: F401  (they register their renderings)
from .core import REGISTRY, PageError, names_in, pages, refresh, render

__all__ = ["REGISTRY", "PageError", "names_in", "pages", "refresh", "render"]
