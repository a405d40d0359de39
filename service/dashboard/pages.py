"""The dashboard's HTML pages: one head and site header (``static/layout.html``) for all of them.

Each page file under ``static/`` holds only its body (from ``<main>`` on); :data:`PAGES` gives its
title and scripts, and :func:`render_page` puts the shared layout before it, so the navigation is
written once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from string import Template


@dataclass(frozen=True)
class Page:
    """What a page adds to the shared head: its title and its scripts (deferred classic ones first)."""

    title: str
    modules: tuple[str, ...]
    deferred: tuple[str, ...] = ()

    def scripts(self) -> str:
        return "\n".join([*(f'  <script src="{src}" defer></script>' for src in self.deferred),
                          *(f'  <script type="module" src="{src}"></script>' for src in self.modules)])


PAGES = {
    "index.html": Page("overview", ("js/overview.js",)),
    "jobs.html": Page("jobs", ("js/jobs.js",)),
    "study.html": Page("study", ("js/study.js", "js/analysis.js", "js/ratings.js"),
                       deferred=("vendor/plotly.min.js",)),
    "rides.html": Page("rides", ("js/rides.js",)),
    "ride.html": Page("ride", ("js/ride.js",), deferred=("vendor/plotly.min.js",)),
}


def render_page(static: Path, name: str) -> str:
    """The whole document of page ``name``: the layout with its title and scripts, then its body."""
    page = PAGES[name]
    layout = Template((static / "layout.html").read_text(encoding="utf-8"))
    return (layout.substitute(title=page.title, scripts=page.scripts())
            + (static / name).read_text(encoding="utf-8"))
