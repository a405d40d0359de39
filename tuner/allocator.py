"""glibc's malloc told to keep freed memory in an evaluating process (``mallopt``).

An evaluation allocates and frees the same few dozen track-length arrays every time (a 3571-sample
ride: 28 KB per series, up to ~0.3 MB per state history).  With glibc's defaults the heap top is
trimmed back to the system once more than 128 KB is free there, and the trim threshold moves with
every large block freed, so whether the next evaluation finds its memory in place or faults it in
again page by page depends on what ran before in the process: MPC* took 2.5 ms after one MCA and
4.0–4.5 ms after another, in the same worker (``docs/results/speed.md``).  Fixed
thresholds — freed memory trimmed only beyond ``TRIM_THRESHOLD``, blocks below ``MMAP_THRESHOLD``
from the heap — make an evaluation's cost independent of its neighbours.  The process keeps at most
its peak heap, which for a tuner worker is tens of MB.

Standalone (no package imports): ``benchmarks/simulate.py`` applies it to the trees it compares.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
"""glibc's mallopt parameter numbers (malloc.h)."""

TRIM_THRESHOLD = 128 << 20
MMAP_THRESHOLD = 32 << 20
"""Bytes: glibc's largest mmap threshold on 64-bit systems is 32 MiB."""


@functools.cache
def keep_freed_memory() -> bool:
    """Set the fixed thresholds once per process; False where the C library has no ``mallopt``
    (not glibc: musl, macOS), which then keeps its own policy."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD)) and bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD))
