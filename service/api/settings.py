"""Settings of the REST API (SPEC §8): database, token, and every limit, as one pydantic-settings model.

Each limit is a named, documented, overridable default (a field here, an ``MCATUNE_API_*``
environment variable read by :meth:`ApiSettings.from_env`, a ``mcatune serve`` option) and is
listed in :meth:`ApiSettings.assumptions`, which ``GET /api/health`` returns.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import AliasChoices, Field, ValidationError, field_validator
from pydantic_settings import BaseSettings, EnvSettingsSource, NoDecode, SettingsConfigDict

from mcas.errors import McatuneError
from studies.config import MAX_BATCH, MAX_BUDGET, field_errors


class SettingsError(McatuneError):
    """A bad setting; the message names the field (and its environment variable)."""


ENV_PREFIX = "MCATUNE_API_"
"""``MCATUNE_API_MAX_BUDGET=5000`` overrides ``max_budget``, and so on for every int/float field."""
ENV_NAMES = {"db_url": "MCATUNE_DB", "token": "MCATUNE_TOKEN", "cors_origins": "MCATUNE_CORS_ORIGINS"}
MIN_TOKEN_CHARS = 16
MIN_TOKEN_DISTINCT = 8
"""A token needs at least 16 characters, no whitespace, and 8 distinct characters ('aaaa…' or
'0123012301230123' are refused): a generated one (``secrets.token_urlsafe(32)``) has 43 and ~30."""

PositiveInt = Annotated[int, Field(ge=1)]
Seconds = Annotated[float, Field(gt=0, allow_inf_nan=False)]


def check_token(token: str) -> str:
    """``token`` if it is long and varied enough to be a bearer secret, else :class:`SettingsError`."""
    if not token.strip():
        raise SettingsError("blank (MCATUNE_TOKEN); unset it and 'mcatune serve' generates one",
                            field="token")
    if any(c.isspace() for c in token):
        raise SettingsError("must not contain whitespace (MCATUNE_TOKEN)", field="token")
    if len(token) < MIN_TOKEN_CHARS:
        raise SettingsError(f"use at least {MIN_TOKEN_CHARS} characters (MCATUNE_TOKEN)", field="token")
    if len(set(token)) < MIN_TOKEN_DISTINCT:
        raise SettingsError(f"too predictable, fewer than {MIN_TOKEN_DISTINCT} distinct characters "
                            "(MCATUNE_TOKEN); generate one with "
                            "python -c 'import secrets; print(secrets.token_urlsafe(32))'", field="token")
    return token


class ApiSettings(BaseSettings):
    """Everything the app factory needs; the defaults are the documented choices of the API.

    ``token``: the bearer token every write needs (``MCATUNE_TOKEN``); ``create_app`` refuses
    to start without one (``mcatune serve`` generates and stores one when it is unset).
    ``max_body_bytes`` (1 MiB) bounds every request body; ``max_csv_bytes`` (256 KiB, about
    8000 samples of t, f_y, omega_x — 100 s at Ts = 0.0125 s) bounds an uploaded track CSV.
    ``max_budget`` (100 000 evaluations, a few hours of the slowest MCA on one core) and
    ``max_workers`` (64 parallel evaluations per batch) bound a submitted study;
    ``max_batch_size`` is the store's limit (256). ``max_sweep_cells`` (12 MCAs × 7 scales =
    84, the Tab. 5.11 grid) bounds a sweep. ``max_page_size`` bounds ``limit`` of the paged
    lists. ``max_concurrent_simulations`` (2, the machine's cores) bounds the CPU that
    ``POST /api/simulate`` may take at once; further requests wait their turn.
    ``sse_poll_s`` (0.5 s) is the store poll period of the event stream, ``sse_heartbeat_s``
    (15 s) the keep-alive comment period, ``sse_max_duration_s`` (1 h) closes a stream with a
    ``timeout`` event (the client reconnects). ``list_cache_s`` (0.25 s): pollers asking for the
    same page of ``GET /api/studies`` within it share one store read; this server's own writes
    clear it at once, a worker's progress shows after at most this long (0: no cache).
    ``cors_origins`` empty: no CORS headers at all.
    """

    model_config = SettingsConfigDict(env_prefix=ENV_PREFIX, frozen=True, extra="forbid",
                                      populate_by_name=True)

    db_url: str | None = Field(None, validation_alias=AliasChoices("db_url", ENV_NAMES["db_url"]))
    token: str | None = Field(None, validation_alias=AliasChoices("token", ENV_NAMES["token"]))
    token_source: str = "MCATUNE_TOKEN"
    """Where the token came from, as a 401 names it (``mcatune serve``: the token file's path)."""
    max_body_bytes: PositiveInt = 1 << 20
    max_csv_bytes: PositiveInt = 256 << 10
    max_budget: Annotated[int, Field(ge=1, le=MAX_BUDGET)] = 100_000
    max_workers: PositiveInt = 64
    max_batch_size: Annotated[int, Field(ge=1, le=MAX_BATCH)] = MAX_BATCH
    max_sweep_cells: PositiveInt = 84
    max_page_size: PositiveInt = 1000
    max_concurrent_simulations: PositiveInt = 2
    sse_poll_s: Seconds = 0.5
    sse_heartbeat_s: Seconds = 15.0
    sse_max_duration_s: Seconds = 3600.0
    list_cache_s: Annotated[float, Field(ge=0, le=60, allow_inf_nan=False)] = 0.25
    cors_origins: Annotated[tuple[str, ...], NoDecode] = Field(
        (), validation_alias=AliasChoices("cors_origins", ENV_NAMES["cors_origins"]))

    def __init__(self, **values: Any) -> None:
        try:
            super().__init__(**values)
        except ValidationError as exc:
            err = field_errors(exc)[0]
            env = ENV_NAMES.get(err.field, ENV_PREFIX + err.field.upper())
            raise SettingsError(f"{err.field} ({env}): {err.message}") from None
        if self.max_csv_bytes > self.max_body_bytes:
            raise SettingsError("must not exceed max_body_bytes", field="max_csv_bytes")
        if self.token is not None:
            check_token(self.token)

    @classmethod
    def settings_customise_sources(cls, settings_cls, init_settings, **_sources):
        """Only the given values: :meth:`from_env` reads the environment, from the mapping it is given."""
        return (init_settings,)

    @field_validator("cors_origins", mode="before")
    @classmethod
    def _origins(cls, value: Any) -> Any:
        return tuple(o.strip() for o in value.split(",") if o.strip()) if isinstance(value, str) else value

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides: Any) -> ApiSettings:
        """Defaults ← MCATUNE_DB, MCATUNE_TOKEN, MCATUNE_CORS_ORIGINS, MCATUNE_API_* ← keyword overrides.

        A set but blank MCATUNE_TOKEN is refused (an unset one lets ``mcatune serve`` generate one)."""
        env = dict(os.environ if environ is None else environ)
        if ENV_NAMES["token"] in env:
            check_token(env[ENV_NAMES["token"]])
        return cls(**{**_EnvironSource(cls, env)(), **{k: v for k, v in overrides.items() if v is not None}})

    def assumptions(self) -> tuple[str, ...]:
        """The limits in force, as human-readable strings (returned by ``GET /api/health``)."""
        return (
            f"request bodies limited to {self.max_body_bytes} bytes (413 beyond; max_body_bytes)",
            f"uploaded track CSV limited to {self.max_csv_bytes} bytes (413 beyond; max_csv_bytes)",
            f"study budget at most {self.max_budget} evaluations (max_budget)",
            f"at most {self.max_workers} parallel evaluations per batch requested by a study (max_workers)",
            f"a sweep creates at most {self.max_sweep_cells} studies (max_sweep_cells)",
            f"paged lists return at most {self.max_page_size} rows per request (max_page_size)",
            f"at most {self.max_concurrent_simulations} simulations run at once "
            "(max_concurrent_simulations; others wait)",
            f"GET /api/studies shares one store read among pollers for {self.list_cache_s:g} s; this "
            "server's writes clear it (list_cache_s)",
            f"event streams poll the store every {self.sse_poll_s} s and close after "
            f"{self.sse_max_duration_s} s with a 'timeout' event (sse_poll_s, sse_max_duration_s)",
            "writes (every POST) need the bearer token; reads are open",
            "studies over the API use built-in tracks and the packaged plant only (no server file paths)",
            "CORS " + (f"allowed for {', '.join(self.cors_origins)}" if self.cors_origins else "disabled"),
        )


class _EnvironSource(EnvSettingsSource):
    """pydantic-settings' environment source over a given mapping (``from_env(environ)``), not os.environ."""

    def __init__(self, settings_cls: type[BaseSettings], environ: Mapping[str, str]) -> None:
        self._environ = {k.lower(): v for k, v in environ.items()}
        super().__init__(settings_cls, case_sensitive=False)

    def _load_env_vars(self) -> Mapping[str, str | None]:
        return self._environ
