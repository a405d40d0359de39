"""The app's objects as FastAPI dependencies (``Depends(get_store)`` ...): every route reads what it
needs from here, so a test swaps any of them with ``app.dependency_overrides``.

``create_app`` puts them on ``app.state``; nothing lives at module level.  No ``from __future__
import annotations``: FastAPI must see the annotations as objects.  They are ``async def`` because
they only read ``app.state``: FastAPI runs a plain ``def`` dependency in its thread pool, a hop per
dependency per request.
"""

from typing import Any

from fastapi import Request

from service.api.settings import ApiSettings
from studies.store import Store


async def get_settings(request: Request) -> ApiSettings:
    return request.app.state.settings


async def get_store(request: Request) -> Store:
    return request.app.state.store


async def get_catalog(request: Request) -> Any:
    return request.app.state.catalog


async def get_list_cache(request: Request) -> Any:
    """The app's :class:`service.api.list_cache.ListCache` of ``GET /api/studies`` answers."""
    return request.app.state.list_cache


async def get_simulation_limiter(request: Request) -> Any:
    """The app's bound on concurrent ``POST /api/simulate`` rides (``max_concurrent_simulations``)."""
    return request.app.state.simulation_limiter
