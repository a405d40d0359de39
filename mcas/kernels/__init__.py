"""Compiled per-sample recursions of the MCAs (numba ``@njit(cache=True)``).

Each module holds the inner loop of one MCA, on plain floats and arrays, called by the MCA's
``run`` over a whole track and by its stepper one sample at a time (one implementation, so
``run`` ≡ ``step``).  The MCA modules keep the design (filters, Riccati, tables) and the
parameter checks; these kernels only do the arithmetic of the loop.
"""

from __future__ import annotations

from collections.abc import Callable

import numba


def compiled(fn: Callable | None = None, *, fastmath: bool = False) -> Callable:
    """``numba.njit`` with the machine code cached on disk (``cache=True``).

    numba writes the cache next to the source (``__pycache__``), else in ``NUMBA_CACHE_DIR`` or the
    user's cache directory, so every process after the first loads instead of compiling.  Where
    none of these is writable (a read-only install and home) numba refuses ``cache=True``; the
    kernel is then compiled in memory by each process (slower start, same code).
    ``@compiled(fastmath=True)`` lets LLVM reassociate and contract floating-point arithmetic (for
    loops whose results need no bit-for-bit order, e.g. the robot's inverse kinematics).
    """
    if fn is None:
        return lambda f: compiled(f, fastmath=fastmath)
    try:
        kernel = numba.njit(cache=True, fastmath=fastmath)(fn)
    except RuntimeError:
        return numba.njit(fastmath=fastmath)(fn)
    KERNELS.append(kernel)
    return kernel


def inlined(fn: Callable) -> Callable:
    """:func:`compiled` for a small helper of compiled loops: inlined into its callers at numba's IR
    level (``inline="always"``), so a per-sample call costs no call frame.  An array handed to it is
    still reference-counted at every call (an atomic increment and decrement each): helpers called per
    sample take scalars and tuples (``mcas.plant.kinematics``: the IK's constants are a tuple)."""
    try:
        return numba.njit(cache=True, inline="always")(fn)
    except RuntimeError:
        return numba.njit(inline="always")(fn)


KERNELS: list[Callable] = []
"""Every disk-cached kernel of the modules imported so far (:func:`compiled` registers it)."""


def uncached_kernels(modules: tuple[str, ...] = ("",)) -> int:
    """How many of :data:`KERNELS` (those defined in a module whose name starts with one of
    ``modules``) have no fresh machine code on disk, i.e. will compile on their first call (numba's
    cache index is absent, of another numba version, or older than the source).

    Reads numba's cache index the way numba does on a first call (``IndexDataCacheFile._load_index``,
    a private API); a numba whose internals differ counts every kernel as cached, so the only effect
    of a mismatch is a missing notice.
    """
    missing = 0
    for kernel in (k for k in KERNELS if k.py_func.__module__.startswith(modules)):
        try:
            fresh = bool(kernel._cache._cache_file._load_index())
        except Exception:  # noqa: BLE001 - another numba version's internals: say nothing
            fresh = True
        missing += not fresh
    return missing
