"""``mcatune serve``: the REST API under uvicorn (SPEC §8).

Binds 127.0.0.1 by default (pass ``--host 0.0.0.0`` deliberately to serve a lab network).
The bearer token is ``MCATUNE_TOKEN``; when unset, the token stored in ``--token-file``
(default ``~/.config/mcatune/token``) is used, generated with mode 0600 on first start and
printed once, on that start only — and only after the database has opened and passed its
health check, so a bad ``--db`` is one line and exit 2, with no token written or shown.  Every
limit of :class:`ApiSettings` and :class:`service.api.guards.Limits` can be set by an
``MCATUNE_API_*`` variable; the common ones have options here.  Connections run uvicorn's httptools
protocol with a request deadline (:mod:`service.api.protocol`).
"""

from __future__ import annotations

import argparse
import os
import sys

from service.cli_common import InputError

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8000
WILDCARD_HOSTS = ("0.0.0.0", "::", "")


def _limits(args: argparse.Namespace):
    from service.api.guards import LOOPBACK_HOSTS, Limits, LimitsError

    hosts = tuple(args.allowed_host or ())
    if not hosts and args.host not in WILDCARD_HOSTS and args.host not in LOOPBACK_HOSTS:
        hosts = (*LOOPBACK_HOSTS, args.host)  # the address it binds is a name clients will use
    try:
        return Limits.from_env(request_timeout_s=args.request_timeout, allowed_hosts=hosts or None,
                               limit_concurrency=args.limit_concurrency,
                               max_event_streams=args.max_event_streams)
    except LimitsError as exc:
        raise InputError(str(exc)) from None


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from service.api import ApiSettings, SettingsError, create_app
    from service.api.protocol import deadline_protocol
    from service.api.security import TokenFileError, default_token_path, ensure_token_file
    from studies.store import Store, StoreUnavailable, display_url

    if not 0 < args.port < 65536:
        raise InputError(f"--port: must be in 1..65535, got {args.port}")
    limits = _limits(args)
    try:
        store = Store(args.db, busy_timeout_s=limits.db_busy_timeout_s)
    except StoreUnavailable as exc:
        raise InputError(f"--db: {exc}") from None
    try:
        store.check()
    except Exception as exc:  # noqa: BLE001 - a database that fails its health check: one line, exit 2
        raise InputError(f"--db: the study database {display_url(store.url)} fails its health check: "
                         f"{str(getattr(exc, 'orig', None) or exc).strip().splitlines()[0]}") from None
    token, source = os.environ.get("MCATUNE_TOKEN"), "MCATUNE_TOKEN"
    if not token:
        path = default_token_path() if args.token_file is None else args.token_file
        try:
            token, created = ensure_token_file(path)
        except TokenFileError as exc:
            raise InputError(str(exc)) from None
        if created:
            print(f"mcatune: generated an API token (stored in {path}, mode 0600); writes need\n"
                  f"  Authorization: Bearer {token}", file=sys.stderr, flush=True)
        else:
            print(f"mcatune: API token read from {path}", file=sys.stderr, flush=True)
        source = f"the token in {path}"
    try:
        settings = ApiSettings.from_env(db_url=args.db, token=token, token_source=source,
                                        max_budget=args.max_budget,
                                        max_body_bytes=args.max_body_bytes)
    except SettingsError as exc:
        raise InputError(str(exc)) from None
    app = create_app(settings, store=store, limits=limits)
    if args.host in WILDCARD_HOSTS and "*" not in limits.allowed_hosts and not args.allowed_host:
        print("mcatune: note: only the Host names " + ", ".join(limits.allowed_hosts) + " are accepted; "
              "add the names lab clients use with --allowed-host NAME", file=sys.stderr, flush=True)
    print(f"mcatune: serving {display_url(store.url)} on http://{args.host}:{args.port} "
          f"(docs at /docs)", file=sys.stderr, flush=True)
    uvicorn.run(app, host=args.host, port=args.port, log_level=args.log_level,
                limit_concurrency=limits.limit_concurrency, access_log=args.access_log,
                http=deadline_protocol(limits.request_timeout_s, limits.max_header_bytes),
                timeout_keep_alive=5)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    sv = sub.add_parser("serve", help="the REST API (FastAPI + uvicorn); workers run the studies",
                        description="Serve the REST API (docs at /docs). Submitted studies are "
                                    "only queued: run 'mcatune worker' processes on the same database.")
    sv.add_argument("--host", default=DEFAULT_HOST, help=f"bind address (default {DEFAULT_HOST})")
    sv.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT})")
    sv.add_argument("--db", default=None, metavar="URL",
                    help="study database URL (default: $MCATUNE_DB, else sqlite:///mcatune.db)")
    sv.add_argument("--token-file", default=None, metavar="FILE",
                    help="where the generated token is kept when MCATUNE_TOKEN is unset "
                         "(default: $MCATUNE_TOKEN_FILE, else ~/.config/mcatune/token)")
    sv.add_argument("--max-budget", type=int, default=None,
                    help="largest study budget accepted (default 100000)")
    sv.add_argument("--max-body-bytes", type=int, default=None, help="request body limit (default 1 MiB)")
    sv.add_argument("--limit-concurrency", type=int, default=None,
                    help="open connections before uvicorn answers 503 (default 2048)")
    sv.add_argument("--max-event-streams", type=int, default=None,
                    help="open event streams before /events answers 503 (default 1024; 64 per client)")
    sv.add_argument("--request-timeout", type=float, default=None, metavar="S",
                    help="a request must arrive complete within S seconds, else the connection closes "
                         "(default 10)")
    sv.add_argument("--allowed-host", action="append", default=None, metavar="NAME",
                    help="a Host name clients may use (repeat; '*' for any; default: the loopback names, "
                         "$MCATUNE_ALLOWED_HOSTS)")
    sv.add_argument("--log-level", default="warning",
                    choices=("critical", "error", "warning", "info", "debug"))
    sv.add_argument("--access-log", action="store_true", help="log every request")
    sv.set_defaults(func=cmd_serve)
