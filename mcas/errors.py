"""The errors every layer raises for a bad input: the field it names travels as data.

:class:`McatuneError` is the one root of every user-caused problem the packages raise; its
``.field`` is the dotted path of the input at fault (``params.gamma``, ``sampler_options.popsize``;
empty when the input as a whole is at fault, which the caller then names) and ``.message`` says
what is wrong. The faces map exactly this family to a bad-input answer (CLI exit 2, API 422) and
read ``.field`` and ``.message``; they never parse the text. Any other exception is a bug of the
program: an internal error with an id, logged with its traceback.

``FieldError("params.gamma", "-1.0 outside its admissible range [0.0, inf]")`` prints as
``params.gamma: -1.0 outside ...``. A domain error (``TrackCSVError``, ``MVMOSettingsError`` ...) is
a subclass raised with its message and, when it knows it, the field:
``MVMOSettingsError("must be an integer >= 1, got -3", field="archive_size")``: its field is
relative to what the raiser was given, and the caller that knows where that came from puts it in
place with :meth:`McatuneError.within` (``sampler_options.archive_size``). A :class:`FieldError`'s
field is already the full path (its raiser knows it) and is passed on unchanged.

The family is not a ``ValueError``: ``except ValueError`` anywhere catches numpy's and the standard
library's errors (a bug) and never a user's, so the two cannot be confused again.
"""

from __future__ import annotations

import os
from pathlib import Path


class McatuneError(Exception):
    """A user-caused problem; ``field`` is the dotted path of the input at fault ("" for the whole)."""

    field: str = ""

    def __init__(self, message: str, *, field: str | None = None) -> None:
        if field is not None:
            self.field = field
        self.message = message
        super().__init__(f"{self.field}: {message}" if self.field else message)

    def __reduce__(self) -> tuple:
        """Pickled whole (a process-pool worker's error reaches the parent with its field)."""
        return _restore, (type(self), self.message, self.field, dict(self.__dict__))

    def within(self, prefix: str) -> FieldError:
        """The same error one level down, e.g. ``mca`` of sweep cell 2 as ``mcas.2``, or an MVMO
        setting as ``sampler_options.archive_size``."""
        parts = [p for p in (prefix, self.field) if p not in ("", "study")]
        return FieldError(".".join(parts) or "study", self.message)


class FieldError(McatuneError):
    """A bad input value; ``field`` is its dotted path (``params.gamma``, ``sampler_options.popsize``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message, field=field)


def _restore(cls: type[McatuneError], message: str, field: str, state: dict) -> McatuneError:
    err = cls.__new__(cls)
    McatuneError.__init__(err, message, field=field)
    err.__dict__.update(state)
    return err


def read_input_file(path: str | os.PathLike, encoding: str = "utf-8") -> str:
    """The text of a file the user named; a missing or unreadable file is a :class:`McatuneError`
    (``no such file nofile.csv``), the caller names the field it came from."""
    try:
        return Path(path).read_text(encoding=encoding)
    except FileNotFoundError:
        raise McatuneError(f"no such file {path}") from None
    except IsADirectoryError:
        raise McatuneError(f"{path} is a directory, not a file") from None
    except UnicodeDecodeError as exc:
        raise McatuneError(f"not UTF-8 text (byte {exc.start})", field=f"{path}") from None
    except OSError as exc:
        raise McatuneError(f"cannot read {path}: {exc.strerror or type(exc).__name__}") from None


def names(items: object) -> str:
    """``a, b, c``: the valid choices as an error message lists them (not a Python list's repr)."""
    return ", ".join(str(item) for item in items)  # type: ignore[attr-defined]
