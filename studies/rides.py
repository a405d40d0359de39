"""Recorded live rides in the store (table ``ride``): created when a ride starts, its progress updated
while it runs (the dashboard's live page), its summary and per-cycle arrays written when it ends.

The arrays (commanded axes in deg, phase, compute and answer times in ns, the controller's IPOC) are
stored as one zlib-compressed ``numpy.savez`` blob: a 10-minute ride at 4 ms is 150,000 cycles.
"""

from __future__ import annotations

import io
import uuid
import zlib
from collections.abc import Mapping
from typing import Any

import numpy as np
from sqlalchemy import insert, select, update

from mcas.errors import FieldError
from studies.schema import ride
from studies.store import Store, now

ARRAYS = ("axes", "phases", "compute_ns", "answer_ns", "ipoc")
LIST_COLUMNS = tuple(c for c in ride.c if c.name not in ("data", "summary", "progress"))


def create_ride(store: Store, *, mca: str, source: str, input: str, cycle_ms: float,
                study_id: str | None = None, summary: Mapping[str, Any] | None = None) -> str:
    """A ``running`` ride row; returns its id."""
    rid, t = str(uuid.uuid4()), now()
    with store.transaction() as conn:
        conn.execute(insert(ride), {"id": rid, "status": "running", "mca": mca, "source": source[:200],
                                    "study_id": study_id, "input": input[:200], "cycle_ms": cycle_ms,
                                    "summary": dict(summary or {}), "progress": None, "data": None,
                                    "created_at": t, "updated_at": t})
    return rid


def set_progress(store: Store, ride_id: str, progress: Mapping[str, Any]) -> None:
    with store.transaction() as conn:
        conn.execute(update(ride).where(ride.c.id == ride_id).values(progress=dict(progress),
                                                                     updated_at=now()))


def pack_arrays(arrays: Mapping[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **{name: np.asarray(arrays[name]) for name in ARRAYS})
    return zlib.compress(buf.getvalue(), 6)


def unpack_arrays(blob: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(zlib.decompress(blob))) as npz:
        return {name: npz[name] for name in npz.files}


def finish_ride(store: Store, ride_id: str, status: str, summary: Mapping[str, Any],
                arrays: Mapping[str, np.ndarray], progress: Mapping[str, Any] | None = None) -> None:
    with store.transaction() as conn:
        conn.execute(update(ride).where(ride.c.id == ride_id).values(
            status=status[:16], summary=dict(summary), data=pack_arrays(arrays), updated_at=now(),
            **({"progress": dict(progress)} if progress is not None else {})))


def list_rides(store: Store, limit: int = 100) -> list[dict[str, Any]]:
    """The newest rides first, without their arrays."""
    q = select(*LIST_COLUMNS, ride.c.summary).order_by(ride.c.created_at.desc()).limit(limit)
    with store.engine.connect() as conn:
        rows = conn.execute(q).mappings().all()
    out = []
    for r in rows:
        row = {k: v for k, v in r.items() if k != "summary"}
        s = r["summary"] or {}
        row.update({"cycles": s.get("cycles"), "counts": s.get("counts"),
                    "compute_p999_ms": (s.get("compute") or {}).get("p999_ms")})
        out.append(row)
    return out


def find_ride(store: Store, prefix: str) -> str:
    """The ride id starting with ``prefix``; a FieldError on ``ride`` when none or several match."""
    with store.engine.connect() as conn:
        ids = conn.execute(select(ride.c.id).where(ride.c.id.startswith(prefix)).limit(2)).scalars().all()
    if len(ids) != 1:
        raise FieldError("ride", f"ride id {prefix!r} is ambiguous" if ids else f"no ride with id {prefix!r}")
    return ids[0]


def get_ride(store: Store, ride_id: str, arrays: bool = False) -> dict[str, Any]:
    """A ride's row (summary, progress) and, with ``arrays``, its per-cycle arrays."""
    with store.engine.connect() as conn:
        r = conn.execute(select(ride).where(ride.c.id == ride_id)).mappings().first()
    if r is None:
        raise FieldError("ride", f"no ride with id {ride_id!r}")
    out = {k: v for k, v in r.items() if k != "data"}
    if arrays:
        out["arrays"] = unpack_arrays(r["data"]) if r["data"] else None
    return out
