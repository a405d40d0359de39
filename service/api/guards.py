"""What keeps one client, one bad page or one sick database from taking the API down for everyone.

* :class:`Limits` — the connection-level limits, named, documented, overridable defaults (an
  ``MCATUNE_API_*`` variable each, ``mcatune serve`` options for the common ones), listed by
  :meth:`Limits.assumptions` in ``GET /api/health``.
* Database faults (locked, down, corrupt, deleted: :func:`studies.store.is_unavailable`) answer
  503 with ``Retry-After`` instead of a 500; a real 500 answers ``Connection: close`` so the
  client does not reuse a connection the server is about to drop.
* A request whose request line and headers exceed ``max_header_bytes`` is a 431, from the
  server's protocol (:mod:`service.api.protocol`, before the head is buffered whole) and again in
  the app (:class:`HeaderLimit`, whatever server runs it).
* Every response carries ``Content-Security-Policy``, ``X-Frame-Options: DENY`` and
  ``X-Content-Type-Options: nosniff``; a request whose ``Host`` is not an allowed name is a 400
  (a DNS-rebinding page in the lab's browser then cannot read the open API).
* :class:`StreamSlots` caps the open event streams, in total (503) and per client address (429).
* :class:`ResponseDeadline` answers 503 when a request has not begun its answer within
  ``response_timeout_s``: a stalled database (a PostgreSQL server that stopped answering keeps its
  TCP connection open, so no client-side timeout fires) costs its own requests a bounded wait.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import os
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from fastapi import FastAPI, HTTPException, Request
from sqlalchemy.exc import SQLAlchemyError
from starlette.middleware.trustedhost import TrustedHostMiddleware

from mcas.errors import McatuneError
from service.api.errors import problem
from studies.store import StoreError, is_unavailable

log = logging.getLogger("mcatune.api")

LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "[::1]", "testserver")
"""Hosts allowed by default: the loopback names, and the name Starlette's TestClient sends
(single-label, so no public DNS name can be rebound to it)."""

CSP = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'")
"""The dashboard loads only its own modules and the packaged plotly.js (which sets inline styles)."""
DOCS_CSP = CSP.replace("script-src 'self'", "script-src 'self' 'unsafe-inline'")
"""Swagger UI's page starts itself with one inline script."""


class LimitsError(McatuneError):
    """A bad limit; the message names the field (or its environment variable)."""


@dataclass(frozen=True)
class Limits:
    """Connection-level limits of ``mcatune serve``.

    ``request_timeout_s`` (10 s): a connection must deliver a complete request (headers and
    body) within this of its first byte, else it is closed (slow or half-sent requests cannot
    pin connections).  ``limit_concurrency`` (2048): open connections before uvicorn answers 503.
    ``max_event_streams`` (default half of ``limit_concurrency``) and ``max_event_streams_per_client`` (64 per
    client address) bound ``GET /api/studies/{id}/events``: beyond them 503 / 429 with
    ``Retry-After``, so streams never starve the other endpoints.  ``retry_after_s`` (5 s) is
    the ``Retry-After`` of those answers and of a database that is locked or down.
    ``db_busy_timeout_s`` (5 s): how long a SQLite write of the API waits for the lock before
    answering 503.  ``response_timeout_s`` (30 s): a request whose answer has not begun by then
    gets 503 with ``Retry-After`` (an event stream begins at once and is not cut).
    ``max_header_bytes`` (32 KiB, nginx's default of 4 × 8 KiB header buffers): the request line
    and headers of one request together, counted as sent (``name: value`` and line ends); beyond
    them 431 and the connection closes.
    ``allowed_hosts``: ``Host`` names accepted (``*`` accepts any).
    """

    request_timeout_s: float = 10.0
    limit_concurrency: int = 2048
    max_event_streams: int | None = None
    max_event_streams_per_client: int = 64
    retry_after_s: int = 5
    db_busy_timeout_s: float = 5.0
    response_timeout_s: float = 30.0
    max_header_bytes: int = 32768
    allowed_hosts: tuple[str, ...] = LOOPBACK_HOSTS

    def __post_init__(self) -> None:
        if self.max_event_streams is None and isinstance(self.limit_concurrency, int):
            object.__setattr__(self, "max_event_streams", max(1, self.limit_concurrency // 2))
        ints = ("limit_concurrency", "max_event_streams", "max_event_streams_per_client", "retry_after_s",
                "max_header_bytes")
        for name in ints:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise LimitsError(f"must be a positive integer, got {v!r}", field=f"{name}")
        for name in ("request_timeout_s", "db_busy_timeout_s", "response_timeout_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < float("inf"):
                raise LimitsError(f"must be a positive finite number of seconds, got {v!r}", field=f"{name}")
        if self.max_event_streams >= self.limit_concurrency:
            raise LimitsError(f"must stay below limit_concurrency "
                              f"({self.limit_concurrency}) so that other requests still get a connection",
     field="max_event_streams")
        hosts = tuple(h.strip() for h in self.allowed_hosts if h.strip())
        if not hosts:
            raise LimitsError("give at least one host name (or '*')", field="allowed_hosts")
        object.__setattr__(self, "allowed_hosts", hosts)

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides) -> Limits:
        """Defaults ← ``MCATUNE_API_<FIELD>`` (``MCATUNE_ALLOWED_HOSTS`` comma-separated) ← overrides."""
        env = os.environ if environ is None else environ
        values: dict = {}
        for f in dataclasses.fields(cls):
            key = "MCATUNE_API_" + f.name.upper()
            if f.name == "allowed_hosts":
                if env.get("MCATUNE_ALLOWED_HOSTS"):
                    values["allowed_hosts"] = tuple(env["MCATUNE_ALLOWED_HOSTS"].split(","))
                continue
            if key in env:
                try:
                    values[f.name] = float(env[key]) if f.type == "float" else int(env[key])
                except ValueError:
                    raise LimitsError(f"expected a number, got {env[key]!r}", field=f"{key}") from None
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**values)

    def assumptions(self) -> tuple[str, ...]:
        return (
            f"a request must arrive complete within {self.request_timeout_s:g} s (request_timeout_s)",
            f"at most {self.limit_concurrency} open connections (503 beyond; limit_concurrency)",
            f"at most {self.max_event_streams} event streams, {self.max_event_streams_per_client} per client "
            "address (503 / 429 beyond; max_event_streams, max_event_streams_per_client)",
            f"a locked or unreachable database answers 503 with Retry-After: {self.retry_after_s} "
            f"(SQLite writes wait {self.db_busy_timeout_s:g} s for the lock; db_busy_timeout_s)",
            f"a request not answered within {self.response_timeout_s:g} s gets 503 (response_timeout_s)",
            f"request line and headers at most {self.max_header_bytes} bytes (431 beyond; max_header_bytes)",
            "Host header must be one of " + ", ".join(self.allowed_hosts) + " (allowed_hosts)",
        )


class StreamSlots:
    """Counts the open event streams, in total and per client address (one event loop: no lock)."""

    def __init__(self, limits: Limits) -> None:
        self.limits = limits
        self.open: Counter[str] = Counter()

    def acquire(self, client: str) -> Callable[[], None]:
        """Take a slot for ``client`` or raise 503 (server full) / 429 (this client has too many);
        returns the slot's release function (idempotent: call it however the stream ends)."""
        retry = {"Retry-After": str(self.limits.retry_after_s)}
        if self.open.total() >= self.limits.max_event_streams:
            raise HTTPException(503, f"events: {self.limits.max_event_streams} event streams are open "
                                     "(max_event_streams); retry later", headers=retry)
        if self.open[client] >= self.limits.max_event_streams_per_client:
            raise HTTPException(429, f"events: this client has {self.open[client]} event streams open "
                                     "(max_event_streams_per_client); close some", headers=retry)
        self.open[client] += 1
        held = [True]

        def release() -> None:
            if held:
                held.clear()
                self.open[client] -= 1
                if self.open[client] <= 0:
                    del self.open[client]

        return release


class SecurityHeaders:
    """Pure ASGI middleware (no buffering of event streams): the security headers on every response."""

    def __init__(self, app) -> None:
        self.app = app

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        csp = (DOCS_CSP if scope["path"].startswith("/docs") else CSP).encode()

        async def with_headers(message) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", ())}
                extra = [(k, v) for k, v in ((b"content-security-policy", csp), (b"x-frame-options", b"DENY"),
                                             (b"x-content-type-options", b"nosniff"),
                                             (b"referrer-policy", b"no-referrer")) if k not in present]
                message = {**message, "headers": [*message.get("headers", ()), *extra]}
            await send(message)

        await self.app(scope, receive, with_headers)


def head_bytes(scope) -> int:
    """The size of a request's head as sent: request line and ``name: value`` lines with their CRLFs."""
    line = len(scope.get("raw_path") or scope["path"].encode()) + len(scope.get("query_string", b""))
    return line + 16 + sum(len(k) + len(v) + 4 for k, v in scope.get("headers", ()))


def header_too_large(limit: int) -> tuple[str, str]:
    """(detail, message) of the 431 answer."""
    return ("request header fields too large",
            f"headers: the request line and headers exceed {limit} bytes (max_header_bytes)")


class HeaderLimit:
    """Pure ASGI middleware: 431 for a request whose head exceeds ``max_bytes`` (:func:`head_bytes`)."""

    def __init__(self, app, max_bytes: int) -> None:
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] == "http" and head_bytes(scope) > self.max_bytes:
            await problem(431, *header_too_large(self.max_bytes), headers={"Connection": "close"}
                          )(scope, receive, send)
            return
        await self.app(scope, receive, send)


class ResponseDeadline:
    """Pure ASGI middleware: 503 + ``Retry-After`` when the answer has not begun within ``timeout_s``.

    A timer per request (no extra task): when it fires before the handler has started its answer,
    the 503 is sent and closes the connection; the late handler keeps running (a thread blocked on
    a socket cannot be interrupted) and whatever it sends or raises afterwards is dropped.
    """

    def __init__(self, app, timeout_s: float, retry_after_s: int) -> None:
        self.app, self.timeout_s, self.retry_after_s = app, timeout_s, retry_after_s
        self.answering: set[asyncio.Task] = set()

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        state = {"started": False, "late": False}

        async def guarded_send(message) -> None:
            if not state["late"]:
                state["started"] = state["started"] or message["type"] == "http.response.start"
                await send(message)

        async def answer_late() -> None:
            if state["started"]:
                return
            state["late"] = True
            log.warning("%s %s: no answer within %g s (response_timeout_s); answered 503", scope["method"],
                        scope["path"], self.timeout_s)
            await problem(503, "no answer in time",
                          f"server: no answer within {self.timeout_s:g} s (response_timeout_s; a stalled "
                          f"database?); retry in {self.retry_after_s} s",
                          headers={"Retry-After": str(self.retry_after_s), "Connection": "close"},
                          )(scope, receive, send)

        def fire() -> None:
            task = asyncio.ensure_future(answer_late())
            self.answering.add(task)
            task.add_done_callback(self.answering.discard)

        timer = asyncio.get_running_loop().call_later(self.timeout_s, fire)
        try:
            await self.app(scope, receive, guarded_send)
        except Exception as exc:
            if not state["late"]:
                raise
            log.warning("%s %s, answered 503 after response_timeout_s, failed later: %r", scope["method"],
                        scope["path"], exc)
        finally:
            timer.cancel()


def _database_faults(app: FastAPI, limits: Limits) -> None:
    unexpected = app.exception_handlers.get(Exception)

    async def closing(request: Request, exc: Exception):
        response = await unexpected(request, exc)
        response.headers["Connection"] = "close"
        return response

    async def database(request: Request, exc: Exception):
        if not is_unavailable(exc):
            return await closing(request, exc)
        text = str(getattr(exc, "orig", None) or exc).strip()
        reason = text.splitlines()[0] if text else type(exc).__name__
        return problem(503, f"database unavailable: {reason}",
                       f"database: unavailable ({reason}); retry in {limits.retry_after_s} s",
                       headers={"Retry-After": str(limits.retry_after_s)})

    if unexpected is not None:
        app.add_exception_handler(Exception, closing)
    app.add_exception_handler(SQLAlchemyError, database)
    app.add_exception_handler(StoreError, database)


def install_guards(app: FastAPI, limits: Limits) -> None:
    """Database faults as 503, 500 with ``Connection: close``, security headers, the head limit, the
    Host check."""
    app.state.limits = limits
    app.state.stream_slots = StreamSlots(limits)
    _database_faults(app, limits)
    if "*" not in limits.allowed_hosts:
        app.add_middleware(TrustedHostMiddleware, allowed_hosts=list(limits.allowed_hosts))
    app.add_middleware(ResponseDeadline, timeout_s=limits.response_timeout_s,
                       retry_after_s=limits.retry_after_s)
    app.add_middleware(HeaderLimit, max_bytes=limits.max_header_bytes)
    app.add_middleware(SecurityHeaders)
