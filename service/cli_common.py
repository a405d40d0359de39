"""Shared helpers of the CLI commands: the input-error type; JSON output from :mod:`service.encoding`."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

from live.rsi import CYCLES_S, check_cycle
from mcas.errors import McatuneError
from service.encoding import dump_json

__all__ = ["InputError", "Interrupted", "announce_compile", "dump_json", "rsi_cycle", "writing"]

COMPILE_NOTICE = ("mcatune: compiling numerical kernels (once per install; about 15-30 s on 2 cores, "
                  "later runs load them from numba's cache; `python -m tuner.warm` compiles them ahead) ...")
"""Said on stderr before the first ride of a fresh install, which sits silent while numba compiles."""

EVERY_RIDE_KERNELS = ("mcas.plant.robocoaster", "criteria.kernels")
"""The modules whose kernels every scored ride calls (the plant's and the criteria's; not the robot's
kinematics, which only a robot check runs): when they are not cached, this is the first ride since the
install (or since the cache was cleared)."""


def rsi_cycle(value: float | None, needs: str, given_with: str | None) -> float:
    """The ``--rsi-cycle`` in s: 0.004 or 0.012 (:data:`live.rsi.CYCLES_S`, default 0.012); an error
    naming it when it is neither, or when it is given without the option ``needs`` (its file,
    ``given_with``)."""
    if value is None:
        return CYCLES_S[1]
    if given_with is None:
        raise InputError(f"--rsi-cycle: only applies with {needs} (the RSI file it resamples)")
    return check_cycle(value, "--rsi-cycle")


def announce_compile() -> bool:
    """Print :data:`COMPILE_NOTICE` when the kernels every ride needs are not in numba's disk cache."""
    import criteria.kernels  # noqa: F401 - registers the criteria's kernels
    import mcas.plant.robocoaster  # noqa: F401 - and the plant's
    from mcas.kernels import uncached_kernels

    if not uncached_kernels(EVERY_RIDE_KERNELS):
        return False
    print(COMPILE_NOTICE, file=sys.stderr, flush=True)
    return True


class InputError(McatuneError):
    """A user-input problem of the command line itself (flags that do not go together), reported
    like every :class:`~mcas.errors.McatuneError`: one line, exit code 2."""


class Interrupted(Exception):
    """Ctrl-C (or SIGTERM) stopped a study run; reported as one line with exit code 130."""


@contextmanager
def writing(path: object, flag: str) -> Iterator[None]:
    """Writes an output file the user named (``--plot``, ``--export``, ``--out``): a path that cannot be
    written is bad input naming the flag (``--export: cannot write /no/dir/x.csv: No such file or
    directory``), not an internal error."""
    try:
        yield
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or type(exc).__name__}", field=flag) from None
