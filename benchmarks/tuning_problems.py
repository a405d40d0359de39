"""Sampler quality on the project's own tuning problems: median final cost at equal budgets.

Each run is what ``mcatune tune MCA --preset P [--scale K] --track T --budget B --sampler S --seed N
--backend sequential`` does, in-process: the study's problem (``Study.problem``), the sampler by
name, the preset start point enqueued first, batches of 1 on the sequential backend (``tuner.tune``).

    python benchmarks/tuning_problems.py                 # run what is missing, then report
    python benchmarks/tuning_problems.py --report        # report only (no runs)
    python benchmarks/tuning_problems.py --problems clrn-k0.6,mpc-k0.6 --samplers mvmo,cmaes --seeds 5

Resumable: every finished run is one JSON line in ``--runs`` (default
benchmarks/results/tuning_problems_runs.jsonl); a run already there (same problem, sampler, seed,
budget) is skipped, so an interrupted job continues where it stopped, and several processes may share
the file (``--shard i/n`` splits the work).  Delete the file (or pass ``--fresh``) to re-run everything,
e.g. after the cost landscape changed.

The report (printed as JSON, written to ``--out``, default benchmarks/results/tuning_problems.json) has
per problem and sampler: median final cost, seeds, the MF distribution of the final bests, and bootstrap
95 % intervals of median(sampler) − median(CMA-ES) and − median(TPE), resampling seeds (paired: seed s
of both samplers uses the same preset start point; the samplers' own streams differ anyway).  Costs
span many decades, so the intervals are also given on log10(cost).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from studies.config import Study
from tuner.backends import SequentialBackend
from tuner.cost import preset_start_point
from tuner.samplers import make_sampler
from tuner.tuning import quiet_optuna, tune

sys.path.insert(0, str(Path(__file__).parent))
from pages.optimiser import tuning_markdown  # noqa: E402
from provenance import stamp  # noqa: E402
from sampler_variants import resolve  # noqa: E402

RESULTS = Path(__file__).parent / "results"
PROBLEMS: dict[str, dict] = {
    "clrn-k0.6": {"mca": "CLRN", "preset": "default", "scale": 0.6, "track": "s-curve", "budget": 300},
    "zyro-at1": {"mca": "ZyRo", "preset": "AT1", "scale": None, "track": "s-curve", "budget": 500},
    "mpc-k0.6": {"mca": "MPC", "preset": "default", "scale": 0.6, "track": "s-curve", "budget": 300},
    "adrn-k0.6": {"mca": "ADRN", "preset": "default", "scale": 0.6, "track": "s-curve", "budget": 300},
    "clg-at1": {"mca": "CLG", "preset": "AT1", "scale": None, "track": "s-curve", "budget": 300},
    "zyro-at1-slalom": {"mca": "ZyRo", "preset": "AT1", "scale": None, "track": "slalom", "budget": 300},
    "oprn-k0.6": {"mca": "OpRN", "preset": "default", "scale": 0.6, "track": "s-curve", "budget": 300},
}
"""The benchmark problems: MCA, tuning preset, fixed outer scale k (None: k is tuned), track, budget."""

SAMPLERS = ("mvmo", "mvmo-classic", "cmaes", "tpe", "mvmo-sh", "de", "random")
REFERENCES = ("cmaes", "tpe")
BOOTSTRAP_SAMPLES = 10_000


def problem_of(name: str):
    p = PROBLEMS[name]
    config = Study(mca=p["mca"], budget=p["budget"], preset=p["preset"], scale=p["scale"],
                         track=p["track"])
    return config.problem()


def run_one(problem_name: str, sampler: str, seed: int) -> dict:
    """One full-budget run, as ``mcatune tune --backend sequential`` does it (start point first)."""
    problem = problem_of(problem_name)
    budget = PROBLEMS[problem_name]["budget"]
    base, options = resolve(sampler)
    with quiet_optuna():
        smp = make_sampler(base, problem.space, budget, seed, **options)
    smp.enqueue(preset_start_point(problem))
    t0 = time.perf_counter()
    r = tune(problem, smp, backend=SequentialBackend(), batch_size=1)
    ev = r.best.evaluation
    # cost at 25/50/75/100 % of the budget (anytime behaviour)
    trace, best = [], math.inf
    marks = {int(budget * q) for q in (0.25, 0.5, 0.75, 1.0)}
    for t in r.trials:
        if t.evaluation.ok and t.evaluation.feasible:
            best = min(best, t.evaluation.cost)
        if t.number + 1 in marks:
            trace.append(best)
    return {"problem": problem_name, "sampler": sampler, "seed": seed, "budget": budget,
            "cost": r.best_cost, "MF": ev.MF, "k_S": ev.k_S, "feasible": bool(ev.feasible),
            "failed": r.failed, "wall_s": time.perf_counter() - t0, "trace": trace}


def load_runs(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def median_difference_ci(a: list[float], b: list[float], seed: int = 0) -> list[float]:
    """Bootstrap 95 % interval of median(a) − median(b), resampling seeds (paired)."""
    a_arr, b_arr = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    idx = np.random.default_rng(seed).integers(0, len(a_arr), size=(BOOTSTRAP_SAMPLES, len(a_arr)))
    diffs = np.median(a_arr[idx], axis=1) - np.median(b_arr[idx], axis=1)
    return [float(v) for v in np.percentile(diffs, [2.5, 97.5])]


def report(runs: list[dict], default: str) -> dict:
    """Per problem and sampler: median cost, MF distribution, CIs of the differences to the references."""
    by: dict[tuple[str, str], dict[int, dict]] = {}
    for r in runs:
        by.setdefault((r["problem"], r["sampler"]), {})[r["seed"]] = r
    out: dict = {"problems": {}, "default": default}
    for prob in PROBLEMS:
        entry = {**PROBLEMS[prob], "samplers": {}}
        for smp in sorted({s for p, s in by if p == prob}):
            rs = by[(prob, smp)]
            costs = [rs[s]["cost"] for s in sorted(rs)]
            cell = {"seeds": len(costs), "median_cost": statistics.median(costs),
                    "MF": dict(sorted(Counter(str(rs[s]["MF"]) for s in rs).items())),
                    "median_wall_s": statistics.median(rs[s]["wall_s"] for s in rs)}
            for ref in REFERENCES:
                other = by.get((prob, ref), {})
                common = sorted(set(rs) & set(other))
                if ref == smp or len(common) < 3:
                    continue
                a, b = [rs[s]["cost"] for s in common], [other[s]["cost"] for s in common]
                cell[f"minus_{ref}_ci95"] = median_difference_ci(a, b)
                cell[f"minus_{ref}_log10_ci95"] = median_difference_ci(list(np.log10(a)), list(np.log10(b)))
            entry["samplers"][smp] = cell
        if entry["samplers"]:
            out["problems"][prob] = entry
    out["verdict"] = verdict(out, default)
    return out


def verdict(rep: dict, default: str) -> dict:
    """The issue's test: median ≤ each reference's, and no interval of the difference above 0."""
    wins, worse = [], []
    for prob, entry in rep["problems"].items():
        cells = entry["samplers"]
        if default not in cells or not all(r in cells for r in REFERENCES):
            continue
        d = cells[default]
        if all(d["median_cost"] <= cells[r]["median_cost"] for r in REFERENCES):
            wins.append(prob)
        if any(d.get(f"minus_{r}_ci95", [0, 0])[0] > 0 for r in REFERENCES):
            worse.append(prob)
    return {"median_le_both": wins, "significantly_worse": worse}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    ap.add_argument("--samplers", default="mvmo,mvmo-classic,cmaes,tpe")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--runs", type=Path, default=RESULTS / "tuning_problems_runs.jsonl")
    ap.add_argument("--out", type=Path, default=RESULTS / "tuning_problems.json")
    ap.add_argument("--shard", default="0/1", help="i/n: run only every n-th missing run, from the i-th")
    ap.add_argument("--report", action="store_true", help="no runs: report the runs file")
    ap.add_argument("--markdown", action="store_true", help="print the docs/results/optimiser.md table too")
    ap.add_argument("--fresh", action="store_true", help="delete the runs file first")
    ap.add_argument("--default", default="mvmo", help="the sampler the verdict judges")
    args = ap.parse_args()
    if args.fresh and args.runs.exists():
        args.runs.unlink()
    if not args.report:
        done = {(r["problem"], r["sampler"], r["seed"], r["budget"]) for r in load_runs(args.runs)}
        todo = [(p, s, seed) for seed in range(args.first_seed, args.first_seed + args.seeds)
                for p in args.problems.split(",") for s in args.samplers.split(",")
                if (p, s, seed, PROBLEMS[p]["budget"]) not in done]
        i, n = (int(v) for v in args.shard.split("/"))
        args.runs.parent.mkdir(parents=True, exist_ok=True)
        for p, s, seed in todo[i::n]:
            row = run_one(p, s, seed)
            with args.runs.open("a") as fh:  # one line per run, appended whole: safe to share
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                os.fsync(fh.fileno())
            print(json.dumps(row), file=sys.stderr, flush=True)
    rep = report(load_runs(args.runs), args.default)
    args.out.write_text(json.dumps(stamp(rep), indent=2) + "\n")
    print(json.dumps(rep, indent=2))
    if args.markdown:
        print(tuning_markdown(rep))


if __name__ == "__main__":
    main()
