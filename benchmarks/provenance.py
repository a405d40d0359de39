"""The ``provenance`` block every results file carries: the command, the machine and the date."""

from __future__ import annotations

import datetime
import os
import platform
import shlex
import sys
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``), else the machine type."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.machine()


def stamp(doc: dict) -> dict:
    """``doc`` with a ``provenance`` block first: how this process was started, on what, when."""
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    machine = (f"{os.cpu_count()} cores, {cpu_model()}, Python {platform.python_version()}, "
               f"load average {load} when written")
    command = "python " + shlex.join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]])
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d")
    return {"provenance": {"command": command, "machine": machine, "date": when}, **doc}
