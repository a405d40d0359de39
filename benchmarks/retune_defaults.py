"""Re-tune the shipped ``default`` preset of every MCA on a ride set; score old vs new on every ride.

    python benchmarks/retune_defaults.py                 # tune all twelve, write the presets, score
    python benchmarks/retune_defaults.py --score-only    # only the old-vs-new table of the shipped presets

Tuning set: TUNING_RIDES at each k of TUNING_SCALES (one ride set, ``mean`` aggregate), MVMO from
the current default (the study start point), the MCA's generated ``default`` search space.  The
cost is ``tuner.ride_set.MF_FIRST_WEIGHTS``: the exponential penalties J_k of eq. 5.18 dropped (their
e^x² overflows on the sharp rides would swamp every other ride in any aggregate), the MF-first term
w_MF·max(0, 14 − MF) = 1000 per missing MF point and the graded violation term (w = 1); G1 stays
the hard constraint.  The ISO 3888-1 ride at 80 km/h (12.4 m/s²) is left out of the tuning set: no
MCA meets it at these scales and its violations would dominate the mean.
A new preset replaces the old one only where it ranks better on the tuning set (G1 on every ride
first, then the aggregate), keeps the SPEC §4 promise of the shipped default, MF ≥ 14 on the
s-curve at k = 0.4 (KEEP), and has no fewer tuning-set items at MF ≥ 14; otherwise the old one
stays.  The choice looks at the tuning set only, never at the held-out rides.
HELD_OUT (the country road) and the other rides outside TUNING_RIDES are scored, never tuned on.

Writes ``mcas/algorithms/data/ride_set_presets.yaml`` (the new ``default``; the old one stays
available as preset ``s-curve``) and ``benchmarks/results/retune_defaults.json``; prints JSON.
The score of a (MCA, ride, k) cell is MF with today's criteria (the fixed-k C4* rule in force).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pages.rides import retune_markdown  # noqa: E402
from provenance import stamp  # noqa: E402

from mcas.errors import McatuneError  # noqa: E402
from mcas.registry import get_mca, mca_names  # noqa: E402
from mcas.tracks import track_names  # noqa: E402
from service.simulation import score_ride  # noqa: E402
from tuner.backends import ProcessPoolBackend  # noqa: E402
from tuner.presets import load_tuning_preset  # noqa: E402
from tuner.ride_set import MF_FIRST_WEIGHTS, RideSet, evaluate_rides, tune_rides  # noqa: E402

TUNING_RIDES = ("s-curve", "double-lane-change", "slalom", "corner", "roundabout")
TUNING_SCALES = (0.4, 0.6)
HELD_OUT = "country-road"
SCORE_SCALES = (0.4, 0.6)
RETUNE_WEIGHTS = MF_FIRST_WEIGHTS
PRESETS_FILE = ROOT / "mcas/algorithms/data/ride_set_presets.yaml"
RESULTS_FILE = ROOT / "benchmarks/results/retune_defaults.json"


def ride_set(mca: str, feasibility: str = "every-ride") -> RideSet:
    problem = load_tuning_preset(mca, "default").problem(scale=TUNING_SCALES[0])
    problem = dataclasses.replace(problem, weights=RETUNE_WEIGHTS, base_preset="s-curve"
                                  if "s-curve" in get_mca(mca).presets() else "default")
    return RideSet.from_tracks(problem, TUNING_RIDES, "mean", scales=TUNING_SCALES, feasibility=feasibility)


def score(mca: str, params, rides=None) -> dict[str, dict[str, int | None]]:
    """MF of ``params`` on every built-in ride at each k of SCORE_SCALES (None: the ride did not run)."""
    out: dict[str, dict[str, int | None]] = {}
    for ride in rides or track_names():
        out[ride] = {}
        for k in SCORE_SCALES:
            try:
                out[ride][f"{k:g}"] = int(score_ride(mca, k, params=params, track=ride).report.MF)
            except McatuneError:
                out[ride][f"{k:g}"] = None
    return out


def tune_one(mca: str, budget: int, seed: int, workers: int, feasibility: str) -> dict:
    rs = ride_set(mca, feasibility)
    spec = get_mca(mca)
    old = spec.preset(rs.problem.base_preset)
    t0 = time.perf_counter()
    with ProcessPoolBackend(workers) as backend:
        out = tune_rides(rs, backend, sampler="mvmo", budget=budget, seed=seed)
        start = evaluate_rides(rs, [{p.name: getattr(old, p.name) for p in rs.problem.space.params}],
                               backend)[0]
    wall = time.perf_counter() - t0
    best = out.best
    better = best is not None and best.aggregate.ok and (
        (best.aggregate.feasible, -best.aggregate.cost) > (start.aggregate.feasible, -start.aggregate.cost))
    new, _ = rs.problem.mca_params(best.aggregate.params, spec) if better else (old, None)
    return {"mca": spec.name, "budget": budget, "seed": seed, "feasibility": feasibility, "wall_s": wall,
            "adopted": bool(better),
            "tuning_cost": {"old": start.aggregate.cost, "new": best.aggregate.cost if best else None},
            "tuning_MF": {"old": {n: ev.MF for n, ev in start.rides},
                          "new": {n: ev.MF for n, ev in best.rides} if best else None},
            "params": dataclasses.asdict(new), "old_params": dataclasses.asdict(old)}


KEEP = ("s-curve@0.4", 14)
"""The shipped default's promise (SPEC §4): MF >= 14 on the s-curve at k = 0.4."""


def adopt(r: dict) -> bool:
    """Ship the re-tuned preset: it ranks better on the tuning set, keeps the s-curve promise, and
    has at least as many tuning-set items at MF >= 14 as the old one (the feasibility-first ranking
    alone could trade MF on several rides for G1 on one)."""
    item, mf = KEEP
    old = (r.get("tuning_MF") or {}).get("old") or {}
    new = (r.get("tuning_MF") or {}).get("new") or {}
    at_14 = [sum((v or 0) >= 14 for v in d.values()) for d in (old, new)]
    return bool(r.get("adopted")) and (new.get(item) or 0) >= mf and at_14[1] >= at_14[0]


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isclose(a, b, rel_tol=1e-9))


def write_presets(results: dict[str, dict]) -> None:
    lines = ["# The shipped `default` presets re-tuned on a ride set (benchmarks/retune_defaults.py).",
             f"# Tuning set: {', '.join(TUNING_RIDES)} at k = {', '.join(map(str, TUNING_SCALES))} "
             f"(mean aggregate); held out: {HELD_OUT}.",
             "# The previous default (tuned on the s-curve alone) stays available as preset `s-curve`."]
    data = {}
    for mca, r in sorted(results.items()):
        if adopt(r):
            changed = {k for k, v in r["params"].items() if not _same(v, r["old_params"][k])}
            source = f"MVMO {r['budget']} evaluations, seed {r['seed']}, on the ride set"
            data[mca.lower()] = {"source": source,
                                 "params": {k: (float(v) if isinstance(v, float) else v)
                                            for k, v in r["params"].items() if k in changed}}
    PRESETS_FILE.write_text("\n".join(lines) + "\n" + yaml.safe_dump(data, sort_keys=True, width=100))


def count(table: dict, k: str) -> int:
    return sum(1 for mca in table.values() for ride in mca.values() if (ride.get(k) or 0) >= 14)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mcas", default="all")
    ap.add_argument("--budget", type=int, default=80)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--score-only", action="store_true")
    ap.add_argument("--force", action="store_true",
                    help="re-tune the MCAs of the results file whose re-tuned preset was not shipped")
    ap.add_argument("--markdown", action="store_true", help="print the tables of docs/results/rides.md")
    ap.add_argument("--feasibility", choices=("every-ride", "mf"), default="every-ride",
                    help="ride-set feasibility (tuner.ride_set.RideSet)")
    args = ap.parse_args(argv)
    if args.markdown:
        print(retune_markdown(json.loads(RESULTS_FILE.read_text())))
        return 0
    names = mca_names() if args.mcas == "all" else args.mcas.split(",")
    saved = json.loads(RESULTS_FILE.read_text()) if RESULTS_FILE.is_file() else {}
    tuned = saved.get("tuned", {})
    if not args.score_only:
        for mca in names:
            if mca in tuned and (not args.force or adopt(tuned[mca])):
                continue
            tuned[mca] = tune_one(mca, args.budget, args.seed, args.workers, args.feasibility)
            print(json.dumps({k: tuned[mca][k] for k in ("mca", "wall_s", "adopted", "tuning_cost")}),
                  file=sys.stderr, flush=True)
            RESULTS_FILE.write_text(json.dumps({**saved, "tuned": tuned}, indent=1))
        write_presets(tuned)
    old, new = {}, {}
    for mca in mca_names():
        spec = get_mca(mca)
        if mca in tuned:
            old_params = spec.params_type(**tuned[mca]["old_params"])
            new_params = spec.params_type(**tuned[mca]["params" if adopt(tuned[mca]) else "old_params"])
        else:
            new_params = spec.preset("default")
            old_params = spec.presets().get("s-curve", new_params)
        old[mca], new[mca] = score(mca, old_params), score(mca, new_params)
    summary = {k: {"old": count(old, k), "new": count(new, k)} for k in (f"{s:g}" for s in SCORE_SCALES)}
    report = {"tuning_rides": TUNING_RIDES, "tuning_scales": TUNING_SCALES, "held_out": HELD_OUT,
              "weights": RETUNE_WEIGHTS.as_dict(), "score_scales": SCORE_SCALES, "old": old, "new": new,
              "pairs_at_MF_ge_14": summary, "shipped": {m: adopt(r) for m, r in tuned.items()},
              "tuned": tuned}
    RESULTS_FILE.write_text(json.dumps(stamp(report), indent=1))
    print(json.dumps({"pairs_at_MF_ge_14": summary, "results": str(RESULTS_FILE.relative_to(ROOT))}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
