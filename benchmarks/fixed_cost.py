"""Benchmark: what of one evaluation is fixed per call and what grows with the ride.

Times one full evaluation (MCA + plant + criteria) on the s-curve cut to 10 %, 50 % and 100 % of
its samples and fits time = fixed + per_sample·N.  The fixed part is the per-call work (Python
glue, argument checks, the parameter-dependent design: filters, Riccati, QP); it is the most that
evaluating several candidates in one batched call could save, since the per-sample recursions
stay.  The process takes the tuner workers' malloc setting (``tuner.allocator``).  Prints JSON
per MCA (medians of ``--rounds`` rounds of ``--calls`` evaluations, ms).

    python benchmarks/fixed_cost.py [--mcas CLRN,ZyRo] [--rounds 7] [--calls 40]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import time

from provenance import stamp
from threadpoolctl import threadpool_limits

import criteria
from mcas.pipeline import simulate_ride
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track
from tuner.allocator import keep_freed_memory


def cut(track, n: int):
    """The first n samples of a track (no XY path: the evaluation does not need it)."""
    return dataclasses.replace(track, t=track.t[:n].copy(), f_y=track.f_y[:n].copy(),
                               omega_x=track.omega_x[:n].copy(), omega_z=track.omega_z[:n].copy(), path=None)


def median_ms(fn, rounds: int, calls: int) -> float:
    for _ in range(3):
        fn()
    per_round = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        per_round.append((time.perf_counter() - t0) / calls * 1e3)
    return statistics.median(per_round)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mcas", default="all")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--calls", type=int, default=40)
    args = ap.parse_args()
    names = mca_names() if args.mcas == "all" else [get_mca(n).name for n in args.mcas.split(",")]
    keep_freed_memory()  # as in the tuner's evaluating processes
    full, profile = get_track("s-curve"), criteria.get_profile("default")
    sizes = (full.n // 10, full.n // 2, full.n)
    out = {}
    with threadpool_limits(limits=1, user_api="blas"):
        for name in names:
            spec = get_mca(name)
            p = spec.preset("default")
            ms = {}
            for n in sizes:
                track = cut(full, n)

                def ride(spec=spec, p=p, track=track):
                    return criteria.evaluate(simulate_ride(spec, p, track, 0.4), profile)
                ms[n] = median_ms(ride, args.rounds, args.calls)
            slope = (ms[sizes[-1]] - ms[sizes[0]]) / (sizes[-1] - sizes[0])
            fixed = ms[sizes[0]] - slope * sizes[0]
            out[name] = {"ms_by_samples": {str(n): round(v, 3) for n, v in ms.items()},
                         "fixed_ms": round(fixed, 3), "per_sample_us": round(1e3 * slope, 4),
                         "fixed_share": round(fixed / ms[full.n], 3)}
    print(json.dumps(stamp({"benchmark": "fixed_cost", "track": full.name, "samples": list(sizes),
                            "mcas": out}), indent=2))


if __name__ == "__main__":
    main()
