"""What a side-by-side benchmark of two git trees applies to both alike.

The tuner's evaluating processes fix glibc's malloc thresholds (``tuner.allocator``); without that an
evaluation's time depends on what ran before it in the process, so a worker timing an older tree
takes this tree's setting too (loaded by path: the older tree may not have the module).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path


def keep_freed_memory() -> bool:
    """This tree's ``tuner.allocator.keep_freed_memory``, whatever tree is on ``sys.path``: the malloc
    setting of the tuner's evaluating processes."""
    path = Path(__file__).resolve().parents[1] / "tuner" / "allocator.py"
    spec = importlib.util.spec_from_file_location("mcatune_allocator", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.keep_freed_memory()
