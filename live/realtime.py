"""What a real-time Python loop needs: the collector kept out of the loop, the process's priority raised
where permitted, and the timing distribution of a ride."""

from __future__ import annotations

import contextlib
import gc
import os

import numpy as np


def raise_priority() -> str:
    """SCHED_FIFO priority 10 where permitted, else nice -10, else nothing; says which (EPERM ignored)."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
        return "SCHED_FIFO 10"
    except (AttributeError, PermissionError, OSError):
        pass
    try:
        os.nice(-10)
        return "nice -10"
    except (AttributeError, PermissionError, OSError):
        return "unchanged (no permission for SCHED_FIFO or a negative nice)"


@contextlib.contextmanager
def collector_out():
    """Collect and freeze what exists, then keep the cyclic collector off for the loop."""
    gc.collect()
    gc.freeze()
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
        gc.unfreeze()


def distribution(values_ns: np.ndarray) -> dict[str, float]:
    """p50, p99, p99.9 and max of a series of nanosecond durations, in ms (None when empty)."""
    v = np.asarray(values_ns, dtype=float)
    if v.size == 0:
        return {"n": 0, "p50_ms": None, "p99_ms": None, "p999_ms": None, "max_ms": None}
    q = np.percentile(v, [50.0, 99.0, 99.9]) / 1e6
    return {"n": int(v.size), "p50_ms": float(q[0]), "p99_ms": float(q[1]), "p999_ms": float(q[2]),
            "max_ms": float(v.max() / 1e6)}


def histogram(values_ns: np.ndarray, bins: int = 40) -> dict[str, list[float]]:
    """Counts over ``bins`` equal bins of the durations in ms (for the ride page)."""
    v = np.asarray(values_ns, dtype=float) / 1e6
    if v.size == 0:
        return {"edges_ms": [], "counts": []}
    counts, edges = np.histogram(v, bins=bins)
    return {"edges_ms": edges.tolist(), "counts": counts.tolist()}
