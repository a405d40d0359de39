"""Benchmark: a fresh worker process's first evaluation, with the compiled-kernel cache warm or cold.

The per-sample loops are numba kernels compiled with ``cache=True``: the first process compiles
them and writes the machine code next to the sources (``__pycache__``, or ``NUMBA_CACHE_DIR``);
every later process loads it.  For each MCA, in a new interpreter: the imports a tuner worker
does, the first full evaluation (simulate + criteria, i.e. kernel compile or cache load) and a
second one.  Scenarios: ``warm`` (the cache as it is), ``cold`` (``NUMBA_CACHE_DIR`` set to an
empty directory, so everything an MCA needs is compiled), ``readonly`` (``NUMBA_CACHE_DIR`` not
writable: numba compiles in memory each process).

    python benchmarks/cold_start.py [--scenarios warm,cold,readonly] [--mcas CLRN,ZyRo]
"""

from __future__ import annotations

import argparse
import json
import os
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import stamp

PROBE = r"""
import json, sys, time
t0 = time.perf_counter()
import criteria
from mcas.pipeline import simulate_ride
from mcas.registry import get_mca
from mcas.tracks import get_track
import tuner.cost  # noqa: F401  (what a tuner worker imports)
t1 = time.perf_counter()
spec = get_mca(sys.argv[1])
p, track, profile = spec.preset("default"), get_track("s-curve"), criteria.get_profile("default")
MF = criteria.evaluate(simulate_ride(spec, p, track, 0.4), profile).MF
t2 = time.perf_counter()
criteria.evaluate(simulate_ride(spec, p, track, 0.4), profile)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_eval_s": t2 - t1, "second_eval_s": t3 - t2, "MF": MF}))
"""


def probe(mca: str, env: dict[str, str]) -> dict:
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-c", PROBE, mca], env=env, capture_output=True, text=True,
                         check=False)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        return {"error": res.stderr[-1500:]}
    out = json.loads(res.stdout.strip().splitlines()[-1])
    out["process_wall_s"] = wall
    out["warnings"] = [line for line in res.stderr.splitlines() if "Warning" in line][:3]
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in out.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", default="warm,cold,readonly")
    ap.add_argument("--mcas", default="all")
    args = ap.parse_args()
    root = Path(__file__).resolve().parents[1]
    base_env = {**os.environ, "PYTHONPATH": str(root), "OPENBLAS_NUM_THREADS": "1"}
    sys.path.insert(0, str(root))
    from mcas.registry import mca_names

    names = mca_names() if args.mcas == "all" else args.mcas.split(",")
    results: dict[str, dict] = {}
    for scenario in args.scenarios.split(","):
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as tmp:
            env = dict(base_env)
            if scenario == "cold":
                env["NUMBA_CACHE_DIR"] = tmp
            elif scenario == "readonly":
                os.chmod(tmp, stat.S_IRUSR | stat.S_IXUSR)
                env["NUMBA_CACHE_DIR"] = tmp
            rows = {}
            for name in names:
                if scenario == "cold":  # every MCA starts from an empty cache
                    for child in Path(tmp).iterdir():
                        subprocess.run(["rm", "-rf", str(child)], check=False)
                rows[name] = probe(name, env)
            os.chmod(tmp, stat.S_IRWXU)
        firsts = [r["first_eval_s"] for r in rows.values() if "first_eval_s" in r]
        results[scenario] = {"max_first_eval_s": max(firsts) if firsts else None, "mcas": rows}
    print(json.dumps(stamp({"benchmark": "cold_start", "uid": os.getuid(), "loadavg_1min": os.getloadavg()[0],
                      "cpus": os.cpu_count(), "scenarios": results}), indent=2))


if __name__ == "__main__":
    main()
