"""Shared helpers of the CLI commands: the input-error type; JSON output from :mod:`service.encoding`."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from mcas.errors import McatuneError
from service.encoding import dump_json

__all__ = ["InputError", "Interrupted", "dump_json", "writing"]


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
