"""Benchmark: every registered MCA on the default track, beside the thesis's Tab. 4.2 times.

Prints JSON with, per MCA (medians over ``--repeat`` runs; the machines are shared and noisy):
  * ``run_ms`` — the MCA over the full track (3571 samples),
  * ``simulate_ms`` — one full simulate: MCA + plant + criteria,
  * for the causal MCAs, the per-step latency p50/p99 of ``step()`` against the KUKA RSI
    cycle (12 ms, 4 ms),
  * the thesis's Matlab/Simulink time per run (Tab. 4.2).
Side by side in the same run: a naive reference that runs the same CLRN filters through
python-control's ``forced_response`` and scipy's ``lsim`` (continuous systems, simulated
anew every call) instead of our pre-discretised ``lfilter`` path.
BLAS is limited to one thread (threadpoolctl), as in the tuner's workers: the MCAs work on
tiny matrices, where threading only adds overhead.

    python benchmarks/simulate.py [--repeat 15] [--mcas CLRN,ZyRo]

Side by side against a git revision (``--against 319f77c``): the revision is checked out into a
temporary ``git worktree``, and fresh worker processes of this script time the full simulate of
every MCA with the revision's code and with this tree's code, alternating (``--rounds`` rounds of
``--repeat`` runs each, both trees in every round, so load changes hit both alike).  Prints JSON
with per MCA the medians over all runs (ms), the ratio before/after and both MFs (which must
agree; wall-clock and process CPU time: on a shared, oversubscribed machine the CPU-time ratio
is the steadier one), and, with ``--tune``, the wall time and best trial of one ``mcatune tune`` run per tree.
Both trees' workers take the tuner workers' malloc setting (``tuner.allocator``, this tree's file);
``--allocator default`` leaves glibc's, under which an MCA's time depends on what ran before it:

    python benchmarks/simulate.py --against 319f77c [--rounds 5] [--repeat 5] \
        [--tune "--mca zyro --preset AT1 --budget 2000 --seed 0"] [--allocator default]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import control
import numpy as np
from provenance import stamp
from scipy import signal
from threadpoolctl import threadpool_limits
from trees import keep_freed_memory

import criteria
from mcas.algorithms.clrn import CLRNParams
from mcas.blocks.filters import highpass_3rd, lowpass_2nd
from mcas.blocks.slew import rate_limit
from mcas.blocks.tilt_coordination import tilt_angle
from mcas.motion import scale
from mcas.pipeline import simulate_ride
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track

THESIS_TAB_4_2_S = {"CLRN": "4 s", "CLG": "4 s", "ADSK": "1297 s", "ADRN": "618 s", "OpTNon": "129 s",
                    "MPC": "1933 s", "ZyRo": "79 s", "OpS": "15 s design + 3 s run",
                    "OpRN": "15 s design + 3 s run", "OpT": "15 s design + 3 s run",
                    "OpTYM": "15 s design + 3 s run", "exMPCFK": "0.5-12 h build + 5 s run"}
RSI_CYCLES_MS = (12.0, 4.0)


def median_ms(fn, repeat: int) -> float:
    fn()  # warm-up (caches, first-call imports)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def step_latency_us(spec, params, target) -> dict[str, float]:
    """Per-sample latency of ``step()`` over the whole track (after one warm-up pass)."""
    st = spec.stepper(params, target.Ts)
    for f in target.f_y.tolist()[:50]:
        st.step(f)
    st.reset()
    lat = np.empty(target.f_y.size)
    clock = time.perf_counter
    for i, f in enumerate(target.f_y.tolist()):
        t0 = clock()
        st.step(f)
        lat[i] = clock() - t0
    p99 = float(np.percentile(lat, 99))
    return {"p50_us": 1e6 * float(np.percentile(lat, 50)), "p99_us": 1e6 * p99,
            "max_us": 1e6 * float(lat.max()),
            **{f"p99_share_of_{c:g}ms_cycle": 1e3 * p99 / c for c in RSI_CYCLES_MS}}


def naive_clrn_filters(target, p: CLRNParams, how: str) -> tuple[np.ndarray, np.ndarray]:
    """The CLRN filter chain simulated as continuous systems (the slow textbook path)."""
    hp, lp = highpass_3rd(p.hp_omega_n, p.hp_zeta, p.hp_omega_b), lowpass_2nd(p.lp_omega_n, p.lp_zeta)
    if how == "control":
        a = control.forced_response(hp, target.t, target.f_y).outputs
        a_lp = control.forced_response(lp, target.t, target.f_y).outputs
    else:
        a = signal.lsim((hp.num[0][0], hp.den[0][0]), target.f_y, target.t)[1]
        a_lp = signal.lsim((lp.num[0][0], lp.den[0][0]), target.f_y, target.t)[1]
    return a, rate_limit(tilt_angle(a_lp), p.tilt_rate_limit, target.Ts)


def worker(names: list[str], repeat: int, k: float, allocator: str = "tuner") -> dict[str, dict]:
    """Full-simulate times (ms, every run) and MF per MCA with whatever code is on sys.path.

    Uses only interfaces that exist at the base commit too, so it can time an older tree.  With
    ``allocator="tuner"`` the process first takes the tuner workers' malloc setting (both trees
    alike); "default" leaves glibc's.
    """
    if allocator == "tuner":
        keep_freed_memory()
    out = {}
    with threadpool_limits(limits=1, user_api="blas"):
        track, profile = get_track("s-curve"), criteria.get_profile("default")
        for name in names:
            spec = get_mca(name)
            p = spec.preset("default")

            def ride(spec=spec, p=p):
                return criteria.evaluate(simulate_ride(spec, p, track, k), profile)
            t0 = time.perf_counter()
            mf = ride().MF
            first = (time.perf_counter() - t0) * 1e3
            times, cpu = [], []
            for _ in range(repeat):
                t0, c0 = time.perf_counter(), time.process_time()
                ride()
                times.append((time.perf_counter() - t0) * 1e3)
                cpu.append((time.process_time() - c0) * 1e3)
            out[name] = {"times_ms": times, "cpu_ms": cpu, "first_ms": first, "MF": int(mf)}
    return out


def _run_worker(tree: Path, names: list[str], repeat: int, k: float, allocator: str) -> dict[str, dict]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--allocator", allocator,
           "--repeat", str(repeat), "--scale", str(k), "--mcas", ",".join(names)]
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tree, check=False)
    if res.returncode != 0:
        raise SystemExit(f"simulate.py: worker in {tree} failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout)


def _run_tune(tree: Path, tune_args: str) -> dict:
    """One ``mcatune tune --json`` run in ``tree`` (its own SQLite store): wall time and best trial."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(tree)}
        cmd = [sys.executable, "-m", "service.cli", "tune", *shlex.split(tune_args), "--json",
               "--no-progress", "--db", f"sqlite:///{tmp}/tune.db"]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tree, check=False)
        wall = time.perf_counter() - t0
    if res.returncode != 0:
        return {"wall_s": wall, "error": res.stderr[-2000:]}
    try:
        report = json.loads(res.stdout)
    except json.JSONDecodeError:
        return {"wall_s": wall, "stdout_tail": res.stdout[-2000:]}
    best = report.get("best", report)
    keys = ("number", "F", "cost", "MF", "k_S", "params")
    return {"wall_s": wall, "best": {key: best.get(key) for key in keys if key in best}}


def against(rev: str, names: list[str], rounds: int, repeat: int, k: float, tune_args: str | None,
            allocator: str = "tuner") -> dict:
    """Time this tree and ``rev`` side by side (alternating fresh worker processes)."""
    here = Path(__file__).resolve().parents[1]
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True,
                          check=True).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                                capture_output=True, text=True, check=True).stdout.strip())
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="mcatune-against-") as tmp:
        base = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", str(base), rev], cwd=here, check=True,
                       capture_output=True)
        try:
            runs: dict[str, list[dict]] = {"before": [], "after": []}
            for _ in range(rounds):
                runs["before"].append(_run_worker(base, names, repeat, k, allocator))
                runs["after"].append(_run_worker(here, names, repeat, k, allocator))
            tune = None
            if tune_args:
                tune = {"args": tune_args, "before": _run_tune(base, tune_args),
                        "after": _run_tune(here, tune_args)}
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=here, check=False,
                           capture_output=True)
    table = {}
    for name in names:
        before = [t for r in runs["before"] for t in r[name]["times_ms"]]
        after = [t for r in runs["after"] for t in r[name]["times_ms"]]
        b, a = statistics.median(before), statistics.median(after)
        cb = statistics.median(t for r in runs["before"] for t in r[name]["cpu_ms"])
        ca = statistics.median(t for r in runs["after"] for t in r[name]["cpu_ms"])
        table[name] = {"before_ms": round(b, 3), "after_ms": round(a, 3), "ratio": round(b / a, 2),
                       "cpu_before_ms": round(cb, 3), "cpu_after_ms": round(ca, 3),
                       "cpu_ratio": round(cb / ca, 2),
                       "runs": len(after), "MF_before": runs["before"][0][name]["MF"],
                       "MF_after": runs["after"][0][name]["MF"],
                       "first_eval_after_ms": round(
                           statistics.median(r[name]["first_ms"] for r in runs["after"]), 1)}
    return {"benchmark": "simulate --against", "against": rev, "head": head + ("+dirty" if dirty else ""),
            "track": "s-curve", "k": k, "rounds": rounds, "repeat": repeat, "blas_threads": 1,
            "allocator": allocator,
            "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                        "processor": platform.machine(), "loadavg_before": load_before,
                        "loadavg_after": os.getloadavg()},
            "mcas": table, "tune": tune}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--scale", type=float, default=0.4)
    ap.add_argument("--mcas", default="all", help="'all' or a comma-separated list")
    ap.add_argument("--against", metavar="REV", help="time this tree side by side with git revision REV")
    ap.add_argument("--rounds", type=int, default=5, help="--against: alternating rounds per tree")
    ap.add_argument("--tune", metavar="ARGS", help="--against: also time one 'mcatune tune ARGS' per tree")
    ap.add_argument("--allocator", choices=("tuner", "default"), default="tuner",
                    help="--against: the tuner workers' malloc setting in both trees' workers (default), "
                         "or glibc's own")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.mcas.split(","), args.repeat, args.scale, args.allocator)))
        return
    if args.against:
        names = mca_names() if args.mcas == "all" else [get_mca(n).name for n in args.mcas.split(",")]
        result = against(args.against, names, args.rounds, args.repeat, args.scale, args.tune, args.allocator)
        print(json.dumps(stamp(result), indent=2))
        return
    names = mca_names() if args.mcas == "all" else [get_mca(n).name for n in args.mcas.split(",")]
    track = get_track("s-curve")
    target = scale(track, args.scale)
    profile = criteria.get_profile("default")
    results: dict[str, dict] = {}
    with threadpool_limits(limits=1, user_api="blas"):
        for name in names:
            spec = get_mca(name)
            p = spec.preset("default")
            row = {"run_ms": median_ms(lambda spec=spec, p=p: spec.run(target, p), args.repeat),
                   "simulate_ms": median_ms(lambda spec=spec, p=p: criteria.evaluate(
                       simulate_ride(spec, p, track, args.scale), profile), args.repeat),
                   "MF": criteria.evaluate(simulate_ride(spec, p, track, args.scale), profile).MF,
                   "thesis_tab_4_2": THESIS_TAB_4_2_S[name]}
            if spec.causal:
                row["step"] = step_latency_us(spec, p, target)
            results[name] = row
        p = get_mca("CLRN").preset("default")
        reference = {
            "CLRN filters, ours (lfilter + rate limit)": median_ms(
                lambda: get_mca("CLRN").run(target, p), args.repeat),
            "CLRN filters, naive control.forced_response": median_ms(
                lambda: naive_clrn_filters(target, p, "control"), args.repeat),
            "CLRN filters, naive scipy.signal.lsim": median_ms(
                lambda: naive_clrn_filters(target, p, "scipy"), args.repeat)}
        m = simulate_ride(get_mca("ZyRo"), get_mca("ZyRo").preset("default"), track, args.scale)
        parts = {"criteria.evaluate_ms": median_ms(lambda: criteria.evaluate(m, profile), args.repeat)}
    print(json.dumps({"benchmark": "simulate", "track": track.name, "samples": track.n, "k": args.scale,
                      "repeat": args.repeat, "blas_threads": 1,
                      "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                                  "processor": platform.machine(),
                                  "loadavg_1min": os.getloadavg()[0]},
                      "mcas": results, "naive_reference_ms": reference, "parts": parts}, indent=2))


if __name__ == "__main__":
    main()
