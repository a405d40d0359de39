"""Shared helpers of the CLI commands: the input-error type; JSON output from :mod:`service.encoding`."""

from __future__ import annotations

from mcas.errors import McatuneError
from service.encoding import dump_json

__all__ = ["InputError", "Interrupted", "dump_json"]


class InputError(McatuneError):
    """A user-input problem of the command line itself (flags that do not go together), reported
    like every :class:`~mcas.errors.McatuneError`: one line, exit code 2."""


class Interrupted(Exception):
    """Ctrl-C (or SIGTERM) stopped a study run; reported as one line with exit code 130."""
