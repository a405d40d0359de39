"""The study list's answers kept for a fraction of a second: many pollers, one store read.

The dashboard (every 3 s per open page) and lab scripts poll ``GET /api/studies``; twenty of them
asking for the same page each cost a thread-pool hop and two queries.  :class:`ListCache` keeps
each page's answer for ``ttl_s`` (``ApiSettings.list_cache_s``, 0.25 s; 0 turns it off).  Every
request of this server that is not a read clears it when it starts and when it ends, so a client
sees its own writes at once; a worker (another process) shows its progress after at most ``ttl_s``.
"""

from __future__ import annotations

import time
from collections.abc import Hashable
from typing import Any

READS = ("GET", "HEAD", "OPTIONS")


class ListCache:
    def __init__(self, ttl_s: float, max_entries: int = 256) -> None:
        self.ttl_s, self.max_entries = ttl_s, max_entries
        self.entries: dict[Hashable, tuple[float, Any]] = {}

    def get(self, key: Hashable) -> Any | None:
        hit = self.entries.get(key)
        return hit[1] if hit is not None and time.monotonic() - hit[0] < self.ttl_s else None

    def put(self, key: Hashable, value: Any) -> None:
        if self.ttl_s > 0:
            if len(self.entries) >= self.max_entries:
                self.entries.clear()
            self.entries[key] = (time.monotonic(), value)

    def clear(self) -> None:
        self.entries.clear()


class ClearOnWrite:
    """Pure ASGI middleware: a request that is not a read clears the cache as it starts and ends."""

    def __init__(self, app, cache: ListCache) -> None:
        self.app, self.cache = app, cache

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http" or scope["method"] in READS:
            await self.app(scope, receive, send)
            return
        self.cache.clear()
        try:
            await self.app(scope, receive, send)
        finally:
            self.cache.clear()
