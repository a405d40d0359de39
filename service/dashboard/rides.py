"""The dashboard's ride endpoints (recorded live rides, ``studies.rides``), under ``/api/dashboard``:

* ``GET /rides`` — the newest rides;
* ``GET /rides/{id}`` — one ride: summary, the commanded axes (every cycle up to ``MAX_POINTS``, else
  evenly thinned) with their limits, the compute-time histogram;
* ``GET /rides/{id}/events`` — server-sent ``progress`` events (the ride's latest cycle, phase, axes,
  counts) every ``sse_poll_s`` while it runs, then one event named after its final status; the
  framing and stream slots of the study event streams (``service.api.routes.events``).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import AsyncIterator
from typing import Annotated, Any

import anyio
import numpy as np
from fastapi import APIRouter, Depends, HTTPException, Request
from fastapi import Path as PathParam
from fastapi.responses import StreamingResponse

from mcas.errors import FieldError
from service.api.deps import get_store
from service.api.routes.events import sse
from studies import rides
from studies.store import Store

MAX_POINTS = 5000
"""Most cycles a ride page plots per axis (a 10-minute ride at 4 ms has 150,000)."""
RideId = Annotated[str, PathParam(min_length=1, max_length=64, pattern=r"^[0-9a-f-]+$",
                                  description="ride id")]
NOT_FOUND = {404: {"description": "unknown ride; `message` names the field"}}
StoreDep = Annotated[Store, Depends(get_store)]
router = APIRouter(tags=["dashboard"])


def _ride(store: Store, ride_id: str, arrays: bool = False) -> dict[str, Any]:
    try:
        return rides.get_ride(store, rides.find_ride(store, ride_id), arrays=arrays)
    except FieldError as exc:
        raise HTTPException(404, str(exc)) from None


def ride_view(row: dict[str, Any]) -> dict[str, Any]:
    """What the ride page draws: summary, thinned axes per cycle with phases, limits, histogram."""
    arrays = row.pop("arrays", None)
    out = {**row, "series": None}
    if arrays is not None:
        n = arrays["axes"].shape[0]
        idx = np.unique(np.linspace(0, n - 1, min(n, MAX_POINTS)).round().astype(int)) if n else np.arange(0)
        cycle_s = row["cycle_ms"] / 1e3
        out["series"] = {"t_s": (idx * cycle_s).tolist(), "axes_deg": arrays["axes"][idx].T.tolist(),
                         "phase": arrays["phases"][idx].tolist(), "thinned": bool(idx.size < n)}
    return out


@router.get("/rides")
def list_rides(store: StoreDep) -> list[dict[str, Any]]:
    return rides.list_rides(store)


@router.get("/rides/{ride_id}", responses=NOT_FOUND)
def get_ride(ride_id: RideId, store: StoreDep) -> dict[str, Any]:
    return ride_view(_ride(store, ride_id, arrays=True))


@router.get("/rides/{ride_id}/events", responses={**NOT_FOUND, 200: {"content": {"text/event-stream": {}}}},
            response_class=StreamingResponse)
async def ride_events(ride_id: RideId, request: Request, store: StoreDep) -> StreamingResponse:
    """``progress`` events of a running ride, then its final status (``done``, ``stopped``, ...)."""
    first = await anyio.to_thread.run_sync(_ride, store, ride_id)
    settings = request.app.state.settings
    release = request.app.state.stream_slots.acquire(request.client.host if request.client else "?")

    def snapshot(row: dict[str, Any]) -> dict[str, Any]:
        return {"id": row["id"], "status": row["status"], "progress": row["progress"]}

    async def stream() -> AsyncIterator[str]:
        try:
            row, last = first, None
            t_end = time.monotonic() + settings.sse_max_duration_s
            while True:
                snap = snapshot(row)
                if snap != last:
                    yield sse("progress", snap)
                    last = snap
                if row["status"] != "running":
                    yield sse(row["status"], snap)
                    return
                if time.monotonic() >= t_end:
                    yield sse("timeout", {"id": row["id"], "after_s": settings.sse_max_duration_s})
                    return
                await anyio.sleep(settings.sse_poll_s)
                row = await anyio.to_thread.run_sync(rides.get_ride, store, row["id"])
        finally:
            release()

    body = stream()
    weakref.finalize(body, release)  # a stream that never started still gives its slot back
    return StreamingResponse(body, media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
