"""``mount_dashboard(app)``: the dashboard pages, the plotly.js bundle and the dashboard's endpoints.

The pages are static HTML/CSS/ES modules (package data under ``static/``; each page's body behind
one shared head and site header, :mod:`service.dashboard.pages`) that talk to the REST API from
the browser; plotly.js is served from the installed ``plotly`` Python package
(``plotly/package_data/plotly.min.js``), so nothing is fetched from a CDN — the lab's browser
may have no internet.  Mounting twice is a no-op.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from fastapi import FastAPI
from fastapi.responses import FileResponse, HTMLResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles

from service.dashboard.pages import PAGES, render_page
from service.dashboard.rides import router as rides_router
from service.dashboard.routes import router
from service.dashboard.settings import DashboardSettings


class PlotlyMissing(RuntimeError):
    """The ``plotly`` package (its bundled plotly.min.js) is not installed."""


def plotly_js_path() -> Path:
    """plotly.min.js of the installed ``plotly`` package."""
    try:
        path = Path(str(resources.files("plotly").joinpath("package_data", "plotly.min.js")))
    except ModuleNotFoundError:
        raise PlotlyMissing("plotly: the dashboard needs the 'plotly' package (pip install plotly)") from None
    if not path.is_file():
        raise PlotlyMissing(f"plotly: {path} is missing from the installed plotly package")
    return path


def static_dir() -> Path:
    return Path(str(resources.files("service.dashboard").joinpath("static")))


def _add_pages(app: FastAPI, path: str) -> None:
    """The pages (:mod:`service.dashboard.pages`), rendered once; ``<path>/`` is the overview."""
    for name in PAGES:
        endpoint = _page_endpoint(render_page(static_dir(), name))
        urls = (f"{path}/{name}", f"{path}/") if name == "index.html" else (f"{path}/{name}",)
        for url in urls:
            app.add_api_route(url, endpoint, methods=["GET", "HEAD"], include_in_schema=False)


def _page_endpoint(html: str):
    def page() -> HTMLResponse:
        return HTMLResponse(html)
    return page


def mount_dashboard(app: FastAPI, settings: DashboardSettings | None = None) -> FastAPI:
    """Add the dashboard to an app built by ``service.api.app.create_app`` (uses ``app.state.store``)."""
    if getattr(app.state, "dashboard", None) is not None:
        return app
    settings = settings or DashboardSettings()
    app.state.dashboard = settings
    plotly_js = plotly_js_path()
    app.include_router(router, prefix=settings.api_prefix)
    app.include_router(rides_router, prefix=settings.api_prefix)

    @app.get(f"{settings.path}/vendor/plotly.min.js", include_in_schema=False)
    def plotly_bundle() -> FileResponse:
        return FileResponse(plotly_js, media_type="text/javascript",
                            headers={"Cache-Control": "public, max-age=86400"})

    @app.get(settings.path, include_in_schema=False)
    def dashboard_root() -> RedirectResponse:
        return RedirectResponse(f"{settings.path}/")

    if settings.redirect_root and not any(getattr(rt, "path", None) == "/" for rt in app.routes):
        @app.get("/", include_in_schema=False)
        def root() -> RedirectResponse:
            return RedirectResponse(f"{settings.path}/")

    _add_pages(app, settings.path)
    app.mount(settings.path, StaticFiles(directory=static_dir(), html=True), name="dashboard")
    return app
