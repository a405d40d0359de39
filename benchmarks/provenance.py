"""Where a results file comes from: the command, the machine and the date, and its writing.

Two layouts: :func:`stamp` puts a ``provenance`` block (all three as text) first; the scripts with
their own keys take :func:`command_line`, :func:`machine_info` and :func:`utc_now` and, at the end,
:func:`write_result`.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import shlex
import sys
from pathlib import Path
from typing import Any


def cpu_model() -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``), else the machine type."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.machine()


def command_line() -> str:
    """How this process was started: ``python SCRIPT ARGS`` (quoted for a shell)."""
    return "python " + shlex.join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]])


def utc_now() -> str:
    """The time now in UTC, to the second (ISO 8601)."""
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def machine_info(note: str, **loads: Any) -> dict[str, Any]:
    """The ``machine`` of a results file: cores, CPU model, Python, the load readings ``loads`` under
    their keys (e.g. ``loadavg_start=os.getloadavg()``; add an end reading to the dict afterwards) and
    ``note`` (how busy the box was)."""
    return {"nproc": os.cpu_count(), "cpu": cpu_model(), "python": platform.python_version(), **loads,
            "note": note}


def write_result(payload: dict, out: str | Path | None) -> None:
    """Print ``payload`` as JSON (indent 2) and, when ``out`` is given, write the same text there."""
    text = json.dumps(payload, indent=2)
    print(text)
    if out:
        Path(out).write_text(text + "\n")


def stamp(doc: dict) -> dict:
    """``doc`` with a ``provenance`` block first: how this process was started, on what, when."""
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    machine = (f"{os.cpu_count()} cores, {cpu_model()}, Python {platform.python_version()}, "
               f"load average {load} when written")
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d")
    return {"provenance": {"command": command_line(), "machine": machine, "date": when}, **doc}
