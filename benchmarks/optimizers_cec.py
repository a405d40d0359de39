"""Optimiser quality on CEC 2014 functions (opfunu): median and IQR of the final error f_best − f*.

    python benchmarks/optimizers_cec.py [--quick] [--dims 10,30] [--peer /tmp/mvmo-peer/bin/python]
    python benchmarks/optimizers_cec.py --render benchmarks/results/cec2014.json new.json [--out merged.json]

Full grid: D = 10, 30; budgets 50·D and 1000·D; 15 seeds; samplers mvmo (the default), mvmo-classic
(SPEC §6), mvmo-sh, Optuna CMA-ES, Optuna TPE (50·D only: TPE is O(n²)), scipy DE, random and the PyPI
MVMO 1.1.0 peer (run through ``mvmo_peer_runner.py`` with its own interpreter, skipped when ``--peer``
does not exist).
``--quick``: D = 10 only, 5 seeds.  The slow sampler, TPE at D = 30 (O(n²)), runs ``--slow-seeds`` (5)
seeds in the full grid.  Column ``cmaes`` is Optuna's ``CmaEsSampler(seed)`` reproduced trial for trial
by ``cmaes_replica.py`` (Optuna's own study costs O(trials) per trial: > 25 min per 30,000-trial run).
``--dims 10`` / ``--dims 30`` split the grid over two processes.  Prints JSON with the published CEC 2014
expensive-track MVMO means (SPEC §6) beside the functions whose name matches.

Extras, not in the default grid: sampler ``mvmo-sh+ls`` is MVMO-SH with its optional local search on
(``sampler_variants.py``) and function ``S0`` is
the shifted sphere of the expensive track (shift = CEC 2014 F1's shift vector, no rotation), e.g.
``--funcs S0,F4,F5,F9 --samplers mvmo,mvmo-sh,mvmo-sh+ls``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from cec_functions import cec_function
from cmaes_replica import minimize_like_optuna_cmaes
from pages.optimiser import cec_markdown
from sampler_variants import resolve

from tuner.samplers import make_sampler, optimize
from tuner.space import Param, SearchSpace
from tuner.tuning import quiet_optuna

FUNCS = {"S0": "shifted sphere", "F1": "rotated high-conditioned elliptic",
         "F4": "shifted rotated Rosenbrock", "F5": "shifted rotated Ackley",
         "F9": "shifted rotated Rastrigin"}
# CEC 2014 expensive track, 50·D evaluations, mean error (SPEC §6); matched by name only
PUBLISHED_MVMO = {
    "S0": {10: 0.0, 30: 0.0}, "F4": {10: 1.07, 30: 34.4},
    "F5": {10: 4.92, 30: 7.92}, "F9": {10: 26.2, 30: 84.9}}
SAMPLERS = ("mvmo", "mvmo-classic", "mvmo-sh", "cmaes", "tpe", "de", "random")
DEFAULT_FUNCS = ("F1", "F4", "F5", "F9")


def run_ours(sampler: str, func: str, dim: int, budget: int, seed: int) -> float:
    f = cec_function(func, dim)
    space = SearchSpace(tuple(Param(f"x{i}", -100.0, 100.0) for i in range(dim)))
    names = space.names

    def objective(p: dict) -> float:
        return float(f.evaluate(np.array([p[n] for n in names])))

    if sampler == "cmaes":  # Optuna's CmaEsSampler trial for trial, at O(1) per trial (cmaes_replica.py)
        x = minimize_like_optuna_cmaes(f.evaluate, np.full(dim, -100.0), np.full(dim, 100.0), budget, seed)
        return x - f.f_global
    name, options = resolve(sampler)
    with quiet_optuna():
        result = optimize(objective, space, make_sampler(name, space, budget, seed=seed, **options))
    return result.best.cost - f.f_global


def run_peer(python: str, func: str, dim: int, budget: int, seed: int) -> float:
    runner = Path(__file__).with_name("mvmo_peer_runner.py")
    out = subprocess.run([python, str(runner), func, str(dim), str(budget), str(seed)], capture_output=True,
                         text=True, check=True, timeout=600)
    return float(json.loads(out.stdout.strip().splitlines()[-1])["error"])


def summary(errors: list[float]) -> dict:
    q1, med, q3 = np.percentile(errors, [25, 50, 75])
    return {"median": float(med), "iqr": float(q3 - q1), "n": len(errors)}


def merge_rows(files: list[list[dict]]) -> list[dict]:
    """One row per (function, D, budget); a sampler's cell from a later file replaces an earlier one."""
    merged: dict[tuple, dict] = {}
    for rows in files:
        for row in rows:
            key = (row["func"], row["D"], row["budget"])
            if key in merged:
                merged[key]["results"].update(row["results"])
            else:
                merged[key] = {**row, "results": dict(row["results"])}
    return list(merged.values())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--render", nargs="+", metavar="JSON",
                    help="print the markdown table of saved result files instead of running; cells of "
                         "later files replace those of earlier ones")
    ap.add_argument("--out", type=Path, default=None,
                    help="with --render: also write the merged rows there "
                         "(benchmarks/results/cec2014.json; the first file's provenance block is kept)")
    ap.add_argument("--peer", default="/tmp/mvmo-peer/bin/python")
    ap.add_argument("--funcs", default=",".join(DEFAULT_FUNCS),
                    help=f"comma-separated, of {', '.join(FUNCS)}")
    ap.add_argument("--dims", default=None, help="comma-separated D values (default 10,30; --quick: 10)")
    ap.add_argument("--budgets", default="50,1000", help="budget multipliers of D (default 50,1000)")
    ap.add_argument("--samplers", default=",".join((*SAMPLERS, "mvmo-pypi-1.1.0")),
                    help="comma-separated subset of the samplers (default: all)")
    ap.add_argument("--peer-seeds-30", type=int, default=None,
                    help="seeds for the PyPI peer at D = 30, 1000*D (default: all; ~1 ms per evaluation)")
    ap.add_argument("--seeds", type=int, default=None, help="seeds per cell (default 15; --quick: 5)")
    ap.add_argument("--slow-seeds", type=int, default=5,
                    help="seeds for the slow sampler, TPE at D = 30 (full grid)")
    args = ap.parse_args()
    if args.render:
        docs = [json.loads(Path(path).read_text()) for path in args.render]
        rows = merge_rows([d["rows"] for d in docs])
        if args.out:
            merged = {"provenance": docs[0].get("provenance", {}), "rows": rows}
            args.out.write_text(json.dumps(merged, indent=1, ensure_ascii=False) + "\n")
        print(cec_markdown(rows))
        return
    dims = tuple(int(d) for d in args.dims.split(",")) if args.dims else ((10,) if args.quick else (10, 30))
    seeds = args.seeds or (5 if args.quick else 15)
    peer = args.peer if os.path.exists(args.peer) else None
    rows, t_start = [], time.perf_counter()
    for dim in dims:
        for mult in (int(m) for m in args.budgets.split(",")):
            budget = mult * dim
            for func in args.funcs.split(","):
                published = PUBLISHED_MVMO.get(func, {}).get(dim) if mult == 50 else None
                row = {"func": func, "name": FUNCS[func], "D": dim, "budget": budget, "results": {},
                       "published_mvmo_mean_50D": published}
                for sampler in args.samplers.split(","):
                    if sampler == "tpe" and mult > 50:
                        continue  # O(n²): 50·D only
                    n = seeds
                    if sampler == "tpe" and dim > 10:
                        n = 3 if args.quick else min(seeds, args.slow_seeds)
                    if sampler == "mvmo-pypi-1.1.0":
                        if peer is None:
                            continue
                        if dim > 10 and mult > 50 and args.peer_seeds_30:
                            n = min(n, args.peer_seeds_30)
                        errs = [run_peer(peer, func, dim, budget, s) for s in range(n)]
                    else:
                        errs = [run_ours(sampler, func, dim, budget, s) for s in range(n)]
                    row["results"][sampler] = summary(errs)
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    print(json.dumps({"grid": "quick" if args.quick else "full", "seeds": seeds, "rows": rows,
                      "wall_s": time.perf_counter() - t_start}, indent=2))


if __name__ == "__main__":
    main()
