"""Bearer-token authentication of writes: one shared secret per server.

The token comes from ``MCATUNE_TOKEN``; when unset, ``mcatune serve`` calls
:func:`ensure_token_file`, which generates one with :func:`secrets.token_urlsafe`, writes it
to a file created with 0600 permissions (default ``$XDG_CONFIG_HOME/mcatune/token``, i.e.
``~/.config/mcatune/token``; ``MCATUNE_TOKEN_FILE`` overrides) and reports that it is new so
that ``serve`` prints it once.  Requests compare tokens with :func:`secrets.compare_digest`.

No ``from __future__ import annotations``: FastAPI must see the dependency's annotation as an object.
"""

import os
import secrets
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated

from fastapi import Depends, HTTPException, Security
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from service.api.deps import get_settings
from service.api.settings import ApiSettings, SettingsError, check_token

TOKEN_BYTES = 32
"""Entropy of a generated token (``secrets.token_urlsafe(32)``: 256 bits, 43 characters)."""


class TokenFileError(OSError):
    """The token file is unreadable, empty or readable by others; the message names the file."""


def default_token_path(environ: Mapping[str, str] | None = None) -> Path:
    env = os.environ if environ is None else environ
    if env.get("MCATUNE_TOKEN_FILE"):
        return Path(env["MCATUNE_TOKEN_FILE"])
    base = Path(env.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    return base / "mcatune" / "token"


def ensure_token_file(path: Path) -> tuple[str, bool]:
    """(token, created): read the token stored at ``path`` or create it (mode 0600) if absent."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        mode = stat.S_IMODE(path.stat().st_mode)
        if mode & 0o077:
            raise TokenFileError(f"token file {path}: permissions {mode:o} let others read it; "
                                 f"run 'chmod 600 {path}'") from None
        token = path.read_text().strip()
        try:
            return check_token(token), False
        except SettingsError as exc:
            raise TokenFileError(f"token file {path}: {exc}") from None
    token = secrets.token_urlsafe(TOKEN_BYTES)
    with os.fdopen(fd, "w") as fh:
        fh.write(token + "\n")
    return token, True


_bearer = HTTPBearer(auto_error=False, description="MCATUNE_TOKEN (printed once by mcatune serve)")


async def require_token(settings: Annotated[ApiSettings, Depends(get_settings)],
                  credentials: Annotated[HTTPAuthorizationCredentials | None, Security(_bearer)]) -> None:
    """The dependency of every write: lets a request through only with ``Authorization: Bearer <token>``
    (``async``: a constant-time compare, no I/O, so no thread-pool hop)."""
    if credentials is None or credentials.scheme.lower() != "bearer":
        raise HTTPException(401, f"Authorization: missing bearer token (writes need {settings.token_source})",
                            headers={"WWW-Authenticate": "Bearer"})
    if not secrets.compare_digest(credentials.credentials.encode(), (settings.token or "").encode()):
        raise HTTPException(401, "Authorization: invalid bearer token",
                            headers={"WWW-Authenticate": "Bearer"})
