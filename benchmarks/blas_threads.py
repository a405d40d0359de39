"""One ride per MCA family with the BLAS libraries' default threads against mcatune's one; prints JSON.

Side by side in one run: a fresh subprocess per configuration and round (alternating), each timing
``--rides`` (7) rides of every MCA in ``--mcas`` after one warm-up ride (kernels compiled and
cached): the median ride time.  ``default`` sets ``OPENBLAS_NUM_THREADS`` (and MKL's, BLIS's) to
the machine's core count, what the libraries use when nobody limits them; ``mcatune`` leaves them
unset, so :mod:`mcas.blas` limits them to one.  ``--load`` (default: the core count) busy-loop
processes keep the cores busy meanwhile (the case the limit is for: other processes on the cores).

    python benchmarks/blas_threads.py [--mcas OpS,OpTNon,ZyRo] [--rides 7] [--rounds 3] [--load N]
        [--out benchmarks/results/blas_threads.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from provenance import command_line, machine_info, utc_now, write_result

ROOT = Path(__file__).resolve().parents[1]
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")

RIDES = """
import json, statistics, sys, time
from service.simulation import score_ride
from threadpoolctl import threadpool_info
out = {}
for mca in sys.argv[2].split(","):
    score_ride(mca, 0.4)
    times = []
    for _ in range(int(sys.argv[1])):
        t0 = time.perf_counter()
        score_ride(mca, 0.4)
        times.append(time.perf_counter() - t0)
    out[mca] = statistics.median(times)
threads = sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})
print(json.dumps({"ride_s": out, "blas_threads": threads}))
"""


def run(config: str, mcas: str, rides: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    env["PYTHONPATH"] = str(ROOT)
    if config == "default":
        env.update(dict.fromkeys(THREAD_VARIABLES, str(os.cpu_count())))
    p = subprocess.run([sys.executable, "-c", RIDES, str(rides), mcas], env=env, capture_output=True,
                       text=True, timeout=1800, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mcas", default="OpS,OpTNon,ZyRo")
    ap.add_argument("--rides", type=int, default=7)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--load", type=int, default=os.cpu_count())
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    info = machine_info("a box shared with other jobs", loadavg_1min_before=os.getloadavg()[0])
    busy = [subprocess.Popen([sys.executable, "-c", "import time\nt = time.monotonic() + 3600\n"
                              "while time.monotonic() < t: pass"]) for _ in range(args.load)]
    rounds: dict[str, list[dict]] = {"default": [], "mcatune": []}
    started = utc_now()
    try:
        for _ in range(args.rounds):
            for config in rounds:
                rounds[config].append(run(config, args.mcas, args.rides))
    finally:
        for p in busy:
            p.kill()
            p.wait()
    table = {}
    for mca in args.mcas.split(","):
        ms = {c: statistics.median(r["ride_s"][mca] for r in rs) * 1e3 for c, rs in rounds.items()}
        table[mca] = {"default_threads_ms": round(ms["default"], 2), "one_thread_ms": round(ms["mcatune"], 2),
                      "ratio": round(ms["default"] / ms["mcatune"], 2)}
    result = {"benchmark": "blas_threads", "command": command_line(), "date": started, "machine": info,
              "busy_processes": args.load, "rides_per_round": args.rides, "rounds": args.rounds,
              "blas_threads": {c: rs[0]["blas_threads"] for c, rs in rounds.items()}, "median_ride": table}
    write_result(result, args.out)


if __name__ == "__main__":
    main()
