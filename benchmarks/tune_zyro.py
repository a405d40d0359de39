"""ZyRo AT1 at a 2,000-evaluation budget per sampler: evaluations to the first MF >= 14 with k_S >= 0.9
(issue 5's target; also for the harder k_S >= 0.95 and >= 0.98), final k_S and MF; medians over seeds.

    python benchmarks/tune_zyro.py [--seeds 10] [--budget 2000] [--samplers mvmo,mvmo-sh,random,...]
        [--backend process] [--workers 2]

Prints JSON.
"""

from __future__ import annotations

import argparse
import json
import statistics

from tuner.backends import make_backend
from tuner.presets import load_tuning_preset
from tuner.tuning import tune

K_S_TARGETS = (0.9, 0.95, 0.98)


def first_hit(result, mf: int = 14, k_s: float = 0.9) -> int | None:
    for t in result.trials:
        ev = t.evaluation
        if ev.status == "ok" and ev.MF is not None and ev.MF >= mf and ev.k_S >= k_s:
            return t.number + 1
    return None


def _median_or_budget(hits: list[int | None], budget: int) -> dict:
    """Median of first hits, counting a run that never hit as budget + 1 (so misses raise the median)."""
    filled = [budget + 1 if h is None else h for h in hits]
    return {"median": statistics.median(filled), "reached": f"{sum(h is not None for h in hits)}/{len(hits)}"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--samplers", default="mvmo,mvmo-sh,cmaes,de,random")
    ap.add_argument("--backend", default="process")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    problem = load_tuning_preset("zyro", "AT1").problem()
    out = {"preset": "ZyRo/AT1", "budget": args.budget, "seeds": args.seeds, "backend": args.backend,
           "workers": args.workers, "samplers": {}}
    with make_backend(args.backend, args.workers) as backend:
        for name in args.samplers.split(","):
            runs = []
            for seed in range(args.seeds):
                r = tune(problem, name, args.budget, backend=backend, seed=seed)
                runs.append({"seed": seed, "first_MF14_kS09": first_hit(r),
                             "first_MF14": {str(k): first_hit(r, k_s=k) for k in K_S_TARGETS},
                             "final_k_S": r.best.evaluation.k_S, "final_MF": r.best_MF, "cost": r.best_cost,
                             "wall_s": r.wall_s})
            hits = [x["first_MF14_kS09"] for x in runs if x["first_MF14_kS09"] is not None]
            out["samplers"][name] = {
                "median_evals_to_MF14_kS09": statistics.median(hits) if hits else None,
                "runs_reaching_it": f"{len(hits)}/{len(runs)}",
                "median_evals_to_MF14_by_k_S": {
                    str(k): _median_or_budget([x["first_MF14"][str(k)] for x in runs], args.budget)
                    for k in K_S_TARGETS},
                "median_final_k_S": statistics.median(x["final_k_S"] for x in runs),
                "median_final_MF": statistics.median(x["final_MF"] for x in runs),
                "median_wall_s": statistics.median(x["wall_s"] for x in runs), "runs": runs}
            print(json.dumps({name: {k: v for k, v in out["samplers"][name].items() if k != "runs"}}),
                  flush=True)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
