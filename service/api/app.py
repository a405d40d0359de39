"""The app factory of the REST API (SPEC §8): ``create_app(settings) -> FastAPI``.

Everything the app needs lives on the app itself (``app.state.settings``, ``.store``,
``.catalog``): no module-level mutable state, so tests build as many apps as they like.
Middleware: the request-body limit (413) always; CORS only for ``settings.cors_origins``; the
guards of :mod:`service.api.guards` (security headers, the Host check, database faults as 503).
``/docs`` serves Swagger UI from the assets of the ``swagger-ui-py`` package when it is
installed (no CDN: the lab's browser may have no internet), else FastAPI's default page.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import anyio
from fastapi import FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.staticfiles import StaticFiles

from service.api.errors import BodySizeLimit, install_error_handlers
from service.api.guards import Limits, install_guards
from service.api.list_cache import ClearOnWrite, ListCache
from service.api.models import build_models
from service.api.routes import analysis, catalog, events, ratings, simulate, studies
from service.api.settings import ApiSettings, SettingsError
from studies.store import Store

DESCRIPTION = """Auto-tuning of motion cueing algorithms for a KUKA Robocoaster.

Reads are open; every POST needs `Authorization: Bearer <MCATUNE_TOKEN>`.
`POST /api/studies` only queues: `mcatune worker` processes run the studies.
Bad input gets a 4xx whose `message` names the field."""


def _swagger_assets() -> Path | None:
    try:
        path = Path(str(resources.files("swagger_ui").joinpath("static")))
    except ModuleNotFoundError:
        return None
    return path if (path / "swagger-ui-bundle.js").is_file() else None


def create_app(settings: ApiSettings, store: Store | None = None, limits: Limits | None = None) -> FastAPI:
    """The FastAPI app on ``settings.db_url`` (or the given store); ``settings.token`` is required;
    ``limits``: the connection-level limits (default :class:`Limits`, i.e. loopback hosts only)."""
    if not settings.token:
        raise SettingsError("the API needs a bearer token (MCATUNE_TOKEN, or let 'mcatune serve' "
                            "generate one)", field="token")
    assets = _swagger_assets()
    app = FastAPI(title="mcatune", version="1", description=DESCRIPTION, openapi_url="/openapi.json",
                  docs_url=None if assets else "/docs", redoc_url=None,
                  responses={431: {"description": "request line and headers over max_header_bytes "
                                                  "(GET /api/health lists the limit)"}})
    app.state.settings = settings
    limits = limits or Limits()
    app.state.store = store = store or Store(settings.db_url, busy_timeout_s=limits.db_busy_timeout_s)
    app.state.catalog = catalog.Catalog()
    app.state.simulation_limiter = anyio.CapacityLimiter(settings.max_concurrent_simulations)
    app.state.list_cache = ListCache(settings.list_cache_s)
    models = build_models(settings)  # the bodies whose bounds are these settings' limits

    install_error_handlers(app)
    app.include_router(catalog.router)
    app.include_router(simulate.router)
    app.include_router(studies.write_router(models))
    app.include_router(studies.router)
    app.include_router(events.router(settings, store))
    app.include_router(ratings.router)
    app.include_router(analysis.router)

    if assets:
        app.mount("/docs/static", StaticFiles(directory=assets), name="docs-static")

        @app.get("/docs", include_in_schema=False)
        def docs():
            return get_swagger_ui_html(openapi_url="/openapi.json", title="mcatune API",
                                       swagger_js_url="/docs/static/swagger-ui-bundle.js",
                                       swagger_css_url="/docs/static/swagger-ui.css",
                                       swagger_favicon_url="/docs/static/favicon-32x32.png")

    from service.dashboard import mount_dashboard  # pages at /dashboard, GET / redirects there

    mount_dashboard(app)

    if settings.cors_origins:
        from fastapi.middleware.cors import CORSMiddleware

        app.add_middleware(CORSMiddleware, allow_origins=list(settings.cors_origins),
                           allow_methods=["GET", "POST"], allow_headers=["Authorization", "Content-Type"])
    app.add_middleware(ClearOnWrite, cache=app.state.list_cache)
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    install_guards(app, limits)
    return app
