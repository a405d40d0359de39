"""Worst-ride MF of one MCA tuned on a ride set, over the outer scale k (why a set cannot be met at some k).

    python benchmarks/ride_set_frontier.py --mca CLRN --scales 0.3,0.35,0.4,0.45,0.5 --budget 150
    python benchmarks/ride_set_frontier.py --weights mf-first --tracks double-lane-change --out dlc.json

Each k: the ``default`` tuning preset at that fixed k, MVMO from the shipped default, ``worst``
aggregate over the tracks (default: the Done-when set); the best parameter set's MF, G bits,
failing criterion components and k_S per ride.  ``--weights preset`` keeps the preset's eq. 5.18
weights; ``mf-first`` drops the exponential penalties and keeps w_MF = 1000 (target 14) and the
violation term (w = 100), as benchmarks/retune_defaults.py does.  Prints JSON and writes
``benchmarks/results/<--out>``.  Scores use today's criteria (the fixed-k
C4* rule in force).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from provenance import stamp  # noqa: E402

from service.simulation import score_ride  # noqa: E402
from tuner.backends import ProcessPoolBackend  # noqa: E402
from tuner.presets import load_tuning_preset  # noqa: E402
from tuner.ride_set import MF_FIRST_WEIGHTS, RideSet, tune_rides  # noqa: E402

TRACKS = ("s-curve", "double-lane-change", "slalom", "corner")


def failing(mca: str, k: float, params, track: str) -> list[str]:
    """The criterion components (C1*-C5*) that fail on ``track``."""
    bits = score_ride(mca, k, params=params, track=track).report.as_dict()["bits"]
    return [f"{c}.{name}" for c, comp in bits.items() if isinstance(comp, dict)
            for name, ok in comp.items() if not ok]


def frontier(mca: str, tracks: list[str], scales: list[float], budget: int, seed: int, workers: int,
             weights: str) -> list[dict]:
    import dataclasses

    rows = []
    with ProcessPoolBackend(workers) as backend:
        for k in scales:
            problem = load_tuning_preset(mca, "default").problem(scale=k)
            if weights == "mf-first":
                problem = dataclasses.replace(problem, weights=MF_FIRST_WEIGHTS)
            rs = RideSet.from_tracks(problem, tracks, "worst")
            t0 = time.perf_counter()
            out = tune_rides(rs, backend, sampler="mvmo", budget=budget, seed=seed)
            best = out.best
            params, _ = problem.mca_params(best.aggregate.params)
            rows.append({"k": k, "worst_MF": best.aggregate.MF, "wall_s": time.perf_counter() - t0,
                         "rides": {n: {"MF": ev.MF, "G": list(ev.G), "k_S": ev.k_S, "k_a": ev.k_a,
                                       "failing": failing(mca, k, params, n)}
                                   for n, ev in best.rides},
                         "params": best.aggregate.params})
            print(json.dumps({"k": k, "worst_MF": rows[-1]["worst_MF"],
                              "MF": {n: r["MF"] for n, r in rows[-1]["rides"].items()}}), file=sys.stderr,
                  flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mca", default="CLRN")
    ap.add_argument("--scales", default="0.3,0.35,0.4,0.45,0.5")
    ap.add_argument("--budget", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tracks", default=",".join(TRACKS))
    ap.add_argument("--weights", choices=("preset", "mf-first"), default="preset")
    ap.add_argument("--out", default="ride_set_frontier.json")
    args = ap.parse_args(argv)
    scales = [float(k) for k in args.scales.split(",")]
    tracks = args.tracks.split(",")
    rows = frontier(args.mca, tracks, scales, args.budget, args.seed, args.workers, args.weights)
    report = {"mca": args.mca, "tracks": tracks, "weights": args.weights, "budget": args.budget,
              "seed": args.seed, "frontier": rows}
    (ROOT / "benchmarks/results" / args.out).write_text(json.dumps(stamp(report), indent=1))
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
