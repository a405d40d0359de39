"""tuner.optuna.MVMOSampler vs Optuna's CmaEsSampler and TPESampler, all through ``study.optimize``.

    python benchmarks/optuna_sampler.py                       # all three parts
    python benchmarks/optuna_sampler.py --parts overhead --overhead-trials 500 --repeats 3
    python benchmarks/optuna_sampler.py --problems clrn-k0.6 --funcs F1,F5 --seeds 5

Three parts, each side by side in one run (the samplers interleaved, so a load change on the shared
box hits all alike):

* ``problems``: the project's tuning problems (benchmarks/tuning_problems.py: the study's problem,
  its budget, the preset start point enqueued first) as an Optuna objective: the eq. 5.18 cost,
  + 1e6 when infeasible (the project's scalar-optimiser convention, tuner.baselines), a failed
  evaluation a FAIL trial.  Median best value over seeds.
* ``cec``: CEC 2014 functions (opfunu, benchmarks/cec_functions.py) on [-100, 100]^D, budget
  50·D, median final error f_best − f* over seeds.
* ``overhead``: seconds per trial of ``study.optimize`` on a trivial objective (sum of squares,
  D = 10, in-memory storage) for each sampler and RandomSampler, and the seconds per trial spent
  inside the sampler's five BaseSampler methods (timed on the instance); the ratio MVMO / CmaEs
  (target ≤ 1).

Parts not run keep their entry of an existing ``--out`` file (each part records its ``date``).

Prints JSON and writes ``--out`` (benchmarks/results/optuna_sampler.json).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import optuna

sys.path.insert(0, str(Path(__file__).parent))
from cec_functions import cec_function  # noqa: E402
from provenance import command_line, cpu_model, utc_now  # noqa: E402
from tuning_problems import PROBLEMS, problem_of  # noqa: E402

from tuner.baselines import INFEASIBLE_PENALTY  # noqa: E402
from tuner.cost import evaluate, preset_start_point  # noqa: E402
from tuner.optuna import MVMOSampler  # noqa: E402

RESULTS = Path(__file__).parent / "results"
SAMPLERS = ("mvmo", "cmaes", "tpe")


def make(name: str, n_trials: int, seed: int | None) -> optuna.samplers.BaseSampler:
    if name == "mvmo":
        return MVMOSampler(n_trials=n_trials, seed=seed)
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed)
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    return optuna.samplers.RandomSampler(seed=seed)


def problem_run(problem_name: str, sampler: str, seed: int) -> dict:
    problem = problem_of(problem_name)
    budget = PROBLEMS[problem_name]["budget"]

    def objective(trial: optuna.Trial) -> float:
        params = {p.name: trial.suggest_int(p.name, int(p.low), int(p.high), log=p.log) if p.integer
                  else trial.suggest_float(p.name, p.low, p.high, log=p.log) for p in problem.space.params}
        ev = evaluate(problem, params)
        if ev.status == "failed":
            raise RuntimeError(ev.error)
        return ev.cost if ev.feasible else ev.cost + INFEASIBLE_PENALTY

    study = optuna.create_study(sampler=make(sampler, budget, seed))
    study.enqueue_trial(preset_start_point(problem))
    t0 = time.perf_counter()
    study.optimize(objective, n_trials=budget, catch=(RuntimeError,))
    return {"best": study.best_value, "wall_s": time.perf_counter() - t0}


def cec_run(func: str, dim: int, sampler: str, seed: int) -> dict:
    f = cec_function(func, dim)
    budget = 50 * dim

    def objective(trial: optuna.Trial) -> float:
        return float(f.evaluate(np.array([trial.suggest_float(f"x{i}", -100.0, 100.0) for i in range(dim)])))

    study = optuna.create_study(sampler=make(sampler, budget, seed))
    t0 = time.perf_counter()
    study.optimize(objective, n_trials=budget)
    return {"best": study.best_value - f.f_global, "wall_s": time.perf_counter() - t0}


SAMPLER_METHODS = ("infer_relative_search_space", "sample_relative", "sample_independent", "before_trial",
                   "after_trial")


def overhead_s(sampler: str, n_trials: int, dim: int = 10) -> tuple[float, float]:
    """(seconds per trial of study.optimize, seconds per trial inside the sampler's five methods)."""
    def objective(trial: optuna.Trial) -> float:
        return sum(trial.suggest_float(f"x{i}", -5.0, 5.0) ** 2 for i in range(dim))

    smp = make(sampler, n_trials, 0)
    inside = [0.0]

    def timed(method):
        def call(*a, **kw):
            t = time.perf_counter()
            try:
                return method(*a, **kw)
            finally:
                inside[0] += time.perf_counter() - t
        return call

    for name in SAMPLER_METHODS:  # Optuna calls them on the instance: the wrappers see every call
        setattr(smp, name, timed(getattr(smp, name)))
    study = optuna.create_study(sampler=smp)
    t0 = time.perf_counter()
    study.optimize(objective, n_trials=n_trials)
    return (time.perf_counter() - t0) / n_trials, inside[0] / n_trials


def medians(runs: dict[str, list[dict]]) -> dict:
    return {s: {"median": statistics.median(r["best"] for r in rs), "seeds": len(rs),
                "values": [r["best"] for r in rs],
                "median_wall_s": statistics.median(r["wall_s"] for r in rs)} for s, rs in runs.items()}


def machine() -> dict:
    return {"nproc": os.cpu_count(), "cpu": cpu_model(), "load_avg_start": list(os.getloadavg()),
            "note": "shared box (8 helpers on 2 cores): wall times are loaded; the side-by-side ratios hold"}


def markdown(out: dict) -> str:
    """The draft's tables: median best per sampler (best in bold), and the overhead."""
    lines = []
    rows = [(f"{p} ({e['budget']})", e) for p, e in out.get("problems", {}).items()]
    cec = out.get("cec2014", {})
    rows += [(f"CEC 2014 {f}, D={cec['dim']} ({cec['budget']})", e) for f, e in cec.get("funcs", {}).items()]
    if rows:
        samplers = [s for s in SAMPLERS if s in rows[0][1]]
        lines += ["| problem (trials) | " + " | ".join(samplers) + " |", "|---" * (len(samplers) + 1) + "|"]
        for name, e in rows:
            low = min(e[s]["median"] for s in samplers)
            cells = [f"**{e[s]['median']:.4g}**" if e[s]["median"] == low else f"{e[s]['median']:.4g}"
                     for s in samplers]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if "overhead" in out:
        o = out["overhead"]
        lines += ["", "| sampler | ms per trial (study.optimize) | ms per trial inside the sampler |",
                  "|---|---|---|"]
        for n, v in o["s_per_trial"].items():
            lines.append(f"| {n} | {1e3 * v:.2f} | {1e3 * o['sampler_s_per_trial'][n]:.3f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parts", default="problems,cec,overhead")
    ap.add_argument("--problems", default="clrn-k0.6,adrn-k0.6")
    ap.add_argument("--funcs", default="F1,F4,F5,F9")
    ap.add_argument("--dim", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--samplers", default=",".join(SAMPLERS))
    ap.add_argument("--overhead-trials", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=RESULTS / "optuna_sampler.json")
    ap.add_argument("--render", type=Path, help="no runs: print the markdown tables of this JSON")
    args = ap.parse_args()
    if args.render:
        print(markdown(json.loads(args.render.read_text())))
        return
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    samplers = args.samplers.split(",")
    parts = args.parts.split(",")
    out: dict = {"command": command_line(), "date": utc_now(), "machine": machine(),
                 "optuna": optuna.__version__}
    if "problems" in parts:
        out["problems"] = {}
        for prob in args.problems.split(","):
            runs: dict[str, list[dict]] = {s: [] for s in samplers}
            for seed in range(args.seeds):
                for s in samplers:
                    runs[s].append(problem_run(prob, s, seed))
            out["problems"][prob] = {"budget": PROBLEMS[prob]["budget"], "date": out["date"],
                                     **medians(runs)}
            print(prob, {s: out["problems"][prob][s]["median"] for s in samplers}, flush=True)
    if "cec" in parts:
        out["cec2014"] = {"dim": args.dim, "budget": 50 * args.dim, "date": out["date"], "funcs": {}}
        for func in args.funcs.split(","):
            runs = {s: [] for s in samplers}
            for seed in range(args.seeds):
                for s in samplers:
                    runs[s].append(cec_run(func, args.dim, s, seed))
            out["cec2014"]["funcs"][func] = medians(runs)
            print(func, {s: out["cec2014"]["funcs"][func][s]["median"] for s in samplers}, flush=True)
    if "overhead" in parts:
        names = ["random", *samplers]
        timings: dict[str, list[tuple[float, float]]] = {n: [] for n in names}
        for _ in range(args.repeats):  # interleaved
            for n in names:
                timings[n].append(overhead_s(n, args.overhead_trials))
        per_trial = {n: statistics.median(v[0] for v in vs) for n, vs in timings.items()}
        inside = {n: statistics.median(v[1] for v in vs) for n, vs in timings.items()}
        out["overhead"] = {
            "trials": args.overhead_trials, "dim": 10, "repeats": args.repeats, "storage": "in-memory",
            "date": out["date"], "s_per_trial": per_trial, "sampler_s_per_trial": inside,
            "ratio_mvmo_to_cmaes_per_trial": per_trial["mvmo"] / per_trial["cmaes"],
            "ratio_mvmo_to_cmaes_sampler": inside["mvmo"] / inside["cmaes"],
        }
        print("overhead", json.dumps(out["overhead"]), flush=True)
    if args.out.exists():  # parts not run this time are kept from the file
        out = {**json.loads(args.out.read_text()), **out}
    out["machine"]["load_avg_end"] = list(os.getloadavg())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
