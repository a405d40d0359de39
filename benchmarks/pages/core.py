"""Named renderings of results files, and the markers in the pages that hold them.

A page (``docs/results/*.md``, ``docs/*.md``, ``README.md``, ``benchmarks/RESULTS.md``) holds a rendering
between two HTML comments, which Markdown does not show::

    <!-- speed.simulate -->
    | MCA | ... |            <- written by the generator, never by hand
    <!-- /speed.simulate -->

    ... **<!-- main_job.wall -->13<!-- /main_job.wall --> s wall** ...   (a figure inside a sentence)

Each name is registered once with :func:`rendering`: the results file(s) it reads and a function from
their parsed JSON to the text.  :func:`refresh` rewrites every marked span from the files; a page is
stale when that changes it.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"
PAGES_DIR = ROOT / "docs" / "results"

MARK = re.compile(r"<!-- ([a-z0-9_.]+) -->(.*?)<!-- /\1 -->", re.DOTALL)


@dataclass(frozen=True)
class Rendering:
    """``render(*parsed files)`` gives the text of the span named ``name``."""

    name: str
    files: tuple[str, ...]
    render: Callable[..., str]
    block: bool  # a table or list on lines of its own (True) or a figure inside a sentence (False)


REGISTRY: dict[str, Rendering] = {}


def rendering(
    name: str, *files: str, block: bool = True
) -> Callable[[Callable[..., str]], Callable[..., str]]:
    """Register ``fn(*json_of_files)`` as the rendering of the span ``name``."""

    def register(fn: Callable[..., str]) -> Callable[..., str]:
        if name in REGISTRY:
            raise ValueError(f"rendering {name!r} registered twice")
        REGISTRY[name] = Rendering(name, files, fn, block)
        return fn

    return register


class PageError(Exception):
    """A page names a rendering that does not exist, or a results file is missing or unreadable."""


def load(name: str, results: Path = RESULTS) -> Any:
    """The parsed JSON of ``results/name`` (a ``.jsonl`` file: the list of its lines)."""
    path = results / name
    if not path.is_file():
        raise PageError(f"results file missing: {path}")
    text = path.read_text()
    if name.endswith(".jsonl"):
        return [json.loads(line) for line in text.splitlines() if line.strip()]
    return json.loads(text)


def render(name: str, results: Path = RESULTS) -> str:
    """The text of span ``name`` as its results files give it now."""
    if name not in REGISTRY:
        raise PageError(f"no rendering named {name!r} (benchmarks/pages registers {sorted(REGISTRY)})")
    r = REGISTRY[name]
    text = r.render(*(load(f, results) for f in r.files)).strip("\n")
    return f"\n{text}\n" if r.block else text


def refresh(text: str, results: Path = RESULTS) -> str:
    """``text`` with every marked span rewritten from the results files."""
    return MARK.sub(lambda m: f"<!-- {m[1]} -->{render(m[1], results)}<!-- /{m[1]} -->", text)


def names_in(text: str) -> list[str]:
    return [m[1] for m in MARK.finditer(text)]


def pages() -> list[Path]:
    """Every file that may hold marked spans."""
    docs = ROOT / "docs"
    return [ROOT / "README.md", ROOT / "benchmarks" / "RESULTS.md", *sorted(docs.glob("*.md")),
            *sorted(PAGES_DIR.glob("*.md"))]


# --- Markdown building blocks --------------------------------------------------------------------------


def table(head: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    """A Markdown table; cells are ``str()``-ed as given (format them first)."""
    head = list(head)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def sourced_table(
    head: Iterable[str],
    rows: Iterable[Iterable[Any]],
    *docs: Mapping[str, Any],
    intro: str = "",
    note: str = "",
) -> str:
    """The usual block of a results page: the paragraph ``intro`` (if any), the table of ``rows`` under
    ``head``, the paragraph ``note`` (if any) and the provenance lines of the results files ``docs``."""
    text = table(head, rows) + (f"\n\n{note}" if note else "") + "\n\n" + provenance(*docs)
    return f"{intro}\n\n{text}" if intro else text


def fmt(x: float | None, digits: int = 3) -> str:
    """``digits`` significant digits (whole numbers below 1e6 in full), '–' for a missing value."""
    if x is None:
        return "–"
    return f"{x:.0f}" if 10**digits <= abs(x) < 1e6 else f"{x:.{digits}g}"


def fixed(x: float | None, decimals: int = 2) -> str:
    return "–" if x is None else f"{x:.{decimals}f}"


def span(values: Iterable[float], decimals: int = 2, unit: str = "") -> str:
    """'lo–hi' of ``values`` (one value when they agree at that precision)."""
    vals = sorted(values)
    lo, hi = f"{vals[0]:.{decimals}f}", f"{vals[-1]:.{decimals}f}"
    return (lo if lo == hi else f"{lo}–{hi}") + unit


def median(values: Iterable[float]) -> float:
    vals = sorted(values)
    n = len(vals)
    return vals[n // 2] if n % 2 else 0.5 * (vals[n // 2 - 1] + vals[n // 2])


def sampler_cells(
    results: Mapping[str, Any],
    samplers: Iterable[str],
    text: Callable[[Any], str],
    median: Callable[[Any], float],
) -> list[str]:
    """``text`` of each sampler's result ("–" where it has none), bold where its ``median`` is the best."""
    best = min((median(r) for r in results.values()), default=None)
    cells = []
    for name in samplers:
        if name not in results:
            cells.append("–")
            continue
        cell = text(results[name])
        cells.append(f"**{cell}**" if median(results[name]) == best else cell)
    return cells


def machine_text(m: str | Mapping[str, Any]) -> str:
    """A results file's ``machine``: as written, or from its fields (cores, CPU, Python, load average)."""
    if isinstance(m, str):
        return m
    parts = [f"{m['nproc']} cores" if "nproc" in m else None, m.get("cpu"),
             f"Python {m['python']}" if "python" in m else None]
    loads = [(key, v[0] if isinstance(v, list) else v) for key, v in m.items() if key.startswith("load")]
    if loads:
        parts.append("load average " + ", ".join(
            f"{v:.1f}" + (" at the end" if key.endswith("end") else "") for key, v in loads))
    if any("shared" in str(v) for key, v in m.items() if key in ("shared", "note")):
        parts.append("a box shared with other jobs")
    return ", ".join(p for p in parts if p)


def provenance(*docs: Mapping[str, Any]) -> str:
    """'command / machine / date / source' lines from the ``provenance`` blocks of results files."""
    lines = []
    for d in docs:
        p = d.get("provenance", d)  # older files carry command/machine at the top level
        if "date" not in p and isinstance(p.get("machine"), Mapping) and "date" in p["machine"]:
            p = {**p, "date": p["machine"]["date"]}
        for key in ("command", "machine", "date", "source"):
            if key in p:
                if key == "machine":
                    value = machine_text(p[key])
                else:
                    value = p[key] if isinstance(p[key], str) else "; ".join(p[key])
                lines.append(f"- {key}: {value}")
    return "\n".join(lines)
