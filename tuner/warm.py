"""Compile or load every numba kernel a tuner worker needs, once: ``python -m tuner.warm``.

The first process on a fresh install compiles the kernels — the MCAs', the plant's and the
criteria's — and numba caches the machine code; later processes load it in well under a second.
Running this once after installing (or before starting many tuner workers at the same time) moves
the compile out of the first study.  Prints JSON: seconds per MCA for its first evaluation (ride +
criteria; compile or load) and a second one.
"""

from __future__ import annotations

import json
import sys
import time

import criteria
from mcas.pipeline import simulate_ride
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track


def warm(names: list[str] | None = None) -> dict[str, dict[str, float]]:
    """One scored ride (and one stepper sample) per MCA on the default track; seconds per MCA."""
    track, profile = get_track("s-curve"), criteria.get_profile("default")
    out = {}
    for name in names or mca_names():
        spec = get_mca(name)
        p = spec.preset("default")
        t0 = time.perf_counter()
        criteria.evaluate(simulate_ride(spec, p, track, 0.4), profile)
        if spec.causal:
            spec.stepper(p, track.Ts).step(0.1)
        t1 = time.perf_counter()
        criteria.evaluate(simulate_ride(spec, p, track, 0.4), profile)
        out[name] = {"first_s": round(t1 - t0, 3), "second_s": round(time.perf_counter() - t1, 4)}
    return out


if __name__ == "__main__":
    print(json.dumps(warm(sys.argv[1].split(",") if len(sys.argv) > 1 else None), indent=2))
