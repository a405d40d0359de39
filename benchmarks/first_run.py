"""The main job's first run against a warm one, side by side: ``mcatune tune --mca zyro --preset AT1
--budget 2000 --seed 0`` with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new directory: every
kernel compiles, as right after an install) and then again with that cache filled.

Prints JSON: per run the wall time of the whole command, the tuning wall time the command reports
(``wall_s``), the seconds until the compile notice and until the first progress update on stderr,
and whether the notice was printed; the machine (nproc, CPU model, load before and after) and the
date.  The venv itself is the shared one (its Python bytecode is compiled), so a fresh venv adds
the import-time bytecode compilation on top.

    python benchmarks/first_run.py [--budget 2000] [--out benchmarks/results/first_run.json]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from provenance import machine_info, utc_now, write_result

ROOT = Path(__file__).resolve().parents[1]
NOTICE = "compiling numerical kernels"


def run(cache: Path, db: Path, budget: int) -> dict:
    """One main job; the times at which stderr first shows the notice and the first progress update."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "service.cli", "tune", "--mca", "zyro", "--preset", "AT1", "--budget",
           str(budget), "--seed", "0", "--db", f"sqlite:///{db}"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    notice_s = first_s = None
    buf = ""
    while (ch := proc.stderr.read(1)) != "":
        buf += ch
        if notice_s is None and NOTICE in buf:
            notice_s = time.perf_counter() - t0
        if first_s is None and f" 0/{budget}" not in buf[-40:] and f"/{budget} [" in buf[-40:]:
            first_s = time.perf_counter() - t0
    out = proc.stdout.read()
    proc.wait()
    wall = time.perf_counter() - t0
    tuning = next(line for line in out.splitlines() if line.startswith("evaluations "))
    best = next(line for line in out.splitlines() if line.startswith("best trial #"))
    fields = dict(part.strip().split(" = ", 1) for part in best.split(":", 1)[1].split(",") if " = " in part)
    return {"wall_s": round(wall, 2), "tuning_wall_s": float(tuning.split(" in ")[1].split(" s")[0]),
            "notice_printed": notice_s is not None,
            "notice_after_s": None if notice_s is None else round(notice_s, 2),
            "first_progress_after_s": None if first_s is None else round(first_s, 2),
            "best_MF": int(fields["MF"]), "best_k_S": float(fields["k_S"].split()[0])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--out", default=None, help="also write the JSON here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "numba-cache"
        cache.mkdir()
        load_before = os.getloadavg()
        cold = run(cache, Path(tmp) / "cold.db", args.budget)
        warm = run(cache, Path(tmp) / "warm.db", args.budget)
        load_after = os.getloadavg()
    result = {"command": f"mcatune tune --mca zyro --preset AT1 --budget {args.budget} --seed 0",
              "first_run": cold, "warm_run": warm,
              "compile_overhead_s": round(cold["wall_s"] - warm["wall_s"], 2),
              "cold_over_warm": round(cold["wall_s"] / warm["wall_s"], 2),
              "machine": machine_info("a shared machine: other jobs ran on the same cores",
                                      loadavg_before=[round(x, 2) for x in load_before],
                                      loadavg_after=[round(x, 2) for x in load_after]),
              "date": utc_now(),
              "regenerate": "python benchmarks/first_run.py --out benchmarks/results/first_run.json"}
    write_result(result, args.out)


if __name__ == "__main__":
    main()
