"""Optimiser overhead (ask+tell per evaluation, D = 10) and ZyRo evaluation throughput per backend.

    python benchmarks/overhead.py [--evals 2000] [--throughput 120] [--repeats 3] [--ask-tell-only]

Prints JSON.  Medians over ``--repeats`` (the machine may be shared with other jobs), and the
ratio of each sampler's ask+tell time to Optuna CmaEsSampler's from the same run (the default
sampler's target: ≤ 1/10).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from provenance import stamp

from tuner.backends import ProcessPoolBackend, RayBackend, SequentialBackend
from tuner.presets import load_tuning_preset
from tuner.samplers import DEFAULT_SAMPLER, make_sampler
from tuner.space import Param, SearchSpace
from tuner.tuning import quiet_optuna


def ask_tell_us(name: str, evals: int, dim: int = 10) -> float:
    space = SearchSpace(tuple(Param(f"x{i}", -5.0, 5.0) for i in range(dim)))
    with quiet_optuna():
        s = make_sampler(name, space, evals, seed=0)
        t0 = time.perf_counter()
        while not s.is_finished:
            cands = s.ask(1)
            if not cands:
                break
            s.tell([c.result(sum(v * v for v in c.params.values())) for c in cands])
        return (time.perf_counter() - t0) / max(1, s.n_told) * 1e6


def throughput(backend, n: int) -> float:
    problem = load_tuning_preset("zyro", "AT1").problem()
    space = problem.space
    sampler = make_sampler("random", space, n, seed=1)
    params = [c.params for c in sampler.ask(n)]
    backend.map(problem, params[:4])  # warm-up: start workers, fill their caches
    t0 = time.perf_counter()
    backend.map(problem, params)
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--evals", type=int, default=2000)
    ap.add_argument("--throughput", type=int, default=120)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ask-tell-only", action="store_true", help="skip the backend throughput part")
    args = ap.parse_args()
    out: dict = {"ask_tell_us_per_eval_D10": {}, "zyro_evals_per_s": {}}
    timings: dict[str, list[float]] = {}
    names = (("mvmo", args.evals), ("mvmo-classic", args.evals), ("mvmo-sh", args.evals),
             ("random", args.evals), ("de", args.evals), ("cmaes", min(args.evals, 1000)),
             ("tpe", min(args.evals, 300)))
    for _ in range(args.repeats):  # interleaved, so a load change hits every sampler alike
        for name, evals in names:
            timings.setdefault(name, []).append(ask_tell_us(name, evals))
    out["ask_tell_us_per_eval_D10"] = {name: statistics.median(v) for name, v in timings.items()}
    cma = out["ask_tell_us_per_eval_D10"]["cmaes"]
    out["ratio_to_optuna_cmaes"] = {name: v / cma for name, v in out["ask_tell_us_per_eval_D10"].items()}
    out["default_sampler"] = DEFAULT_SAMPLER
    if args.ask_tell_only:
        print(json.dumps(stamp(out), indent=2))
        return
    rates = {}
    with SequentialBackend() as b:
        rates["sequential"] = statistics.median(throughput(b, args.throughput) for _ in range(args.repeats))
    for w in (1, 2):
        with ProcessPoolBackend(w) as b:
            rates[f"process-{w}"] = statistics.median(throughput(b, args.throughput)
                                                      for _ in range(args.repeats))
        with RayBackend(w) as b:
            rates[f"ray-{w}"] = statistics.median(throughput(b, args.throughput) for _ in range(args.repeats))
    out["zyro_evals_per_s"] = rates
    out["speedup_2_workers_vs_sequential"] = {k: rates[f"{k}-2"] / rates["sequential"]
                                              for k in ("process", "ray")}
    print(json.dumps(stamp(out), indent=2))


if __name__ == "__main__":
    main()
