"""Benchmark: what the robot check (KR 500-1 inverse kinematics + KRSS limits) adds to an evaluation.

One tuner evaluation (``tuner.cost.evaluate``: MCA + plant + criteria + cost, the unit of every study)
of CLRN and ZyRo with their default presets on the s-curve at k = 0.4, timed side by side with a git
revision before the robot existed: the revision is checked out into a temporary ``git worktree`` (or
an existing tree, ``--base-tree``), and fresh worker processes time the evaluation with the
revision's code and with this tree's, alternating (``--rounds`` rounds of ``--repeat`` runs each,
both trees every round, so the load of a shared machine hits both alike).  Prints JSON with, per MCA,
the medians (ms, wall and process CPU time) of both trees, their ratio after/before (the done-when
bound is 1.20) and, from this tree alone: the robot check by itself (``check_robot`` of the ride's EE
poses with the plant's sines and cosines, as the plant calls it) and the same evaluation with the
check switched off (its result computed once and handed back), alternating with the real one, whose
ratio on/off is what the check adds to this tree's evaluation.

    python benchmarks/robot_overhead.py --against 9d76a55 [--rounds 7] [--repeat 40] \
        [--out benchmarks/results/robot_overhead.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

from provenance import command_line, machine_info, utc_now, write_result

MCAS = ("CLRN", "ZyRo")
K = 0.4
TRACK = "s-curve"


def worker(names: list[str], repeat: int) -> dict[str, dict]:
    """Per MCA: every run's wall and CPU time (ms) of one evaluation, and its MF/feasible, with the code
    on sys.path; with the robot check present also the check alone."""
    from mcas.registry import get_mca
    from tuner.cost import TuningProblem, evaluate, preset_start_point
    from tuner.space import Param, SearchSpace

    out = {}
    for name in names:
        spec = get_mca(name)
        first = spec.schema()[0]
        lo, hi = first["bounds"]
        problem = TuningProblem(mca=name, space=SearchSpace((Param(first["name"], lo, hi),)), track=TRACK,
                                scale=K)
        params = preset_start_point(problem)
        ev = evaluate(problem, params)       # compile and cache the context
        wall, cpu = _timed(partial(evaluate, problem, params), repeat)
        entry = {"wall_ms": wall, "cpu_ms": cpu, "MF": ev.MF, "feasible": ev.feasible,
                 "drivable": getattr(ev, "drivable", None)}
        try:
            from mcas.plant import robocoaster
            from mcas.plant.kinematics import bryant_trig
        except ImportError:
            pass
        else:
            entry.update(_check_alone(robocoaster, bryant_trig, spec, repeat))
            entry["on_cpu_ms"], entry["off_cpu_ms"] = _on_off(robocoaster, problem, params, repeat)
        out[name] = entry
    return out


def _timed(call, repeat: int) -> tuple[list[float], list[float]]:
    """Wall and process CPU times (ms) of ``repeat`` calls."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        call()
        wall.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
    return wall, cpu


def _check_alone(robocoaster, bryant_trig, spec, repeat: int) -> dict:
    """The robot check of the default ride by itself, with the pose angles' sines and cosines given
    (the plant computes them for its own rates and hands them over)."""
    from mcas.pipeline import simulate_ride
    from mcas.tracks import get_track

    motion = simulate_ride(spec, spec.preset("default"), get_track(TRACK), K)
    poses = motion.ee_pose
    trig = bryant_trig(*(poses[:, j].copy() for j in (3, 4, 5)))
    robot = motion.plant.robot
    _, cpu = _timed(lambda: robocoaster.check_robot(robot, motion.t, poses, True, trig), repeat)
    return {"check_ms": cpu, "samples": int(motion.t.size)}


def _on_off(robocoaster, problem, params, repeat: int) -> tuple[list[float], list[float]]:
    """CPU times (ms) of this tree's evaluation with the robot check and with it switched off (the
    plant's ``check_robot`` answering with the result it computed once), alternating call by call."""
    from tuner.cost import evaluate

    real = robocoaster.check_robot
    saved: dict = {}

    def once(*args, **kwargs):
        if "check" not in saved:
            saved["check"] = real(*args, **kwargs)
        return saved["check"]

    on, off = [], []
    try:
        for _ in range(repeat):
            for check, times in ((real, on), (once, off)):
                robocoaster.check_robot = check
                c0 = time.process_time()
                evaluate(problem, params)
                times.append((time.process_time() - c0) * 1e3)
    finally:
        robocoaster.check_robot = real
    return on, off


def _run_worker(tree: Path, names: list[str], repeat: int) -> dict[str, dict]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", ",".join(names),
           "--repeat", str(repeat)]
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tree, check=False)
    if res.returncode != 0:
        raise SystemExit(f"worker in {tree} failed:\n{res.stderr}")
    return json.loads(res.stdout)


def against(rev: str, base_tree: str | None, rounds: int, repeat: int) -> dict:
    here = Path(__file__).resolve().parents[1]
    tmp = None
    if base_tree is None:
        tmp = tempfile.mkdtemp(prefix="mcatune-base-")
        base = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", str(base), rev], cwd=here, check=True,
                       capture_output=True)
    else:
        base = Path(base_tree)
    try:
        runs: dict[str, dict[str, dict[str, list]]] = {"before": {}, "after": {}}
        meta: dict[str, dict] = {"before": {}, "after": {}}
        for _ in range(rounds):
            for label, tree in (("before", base), ("after", here)):
                res = _run_worker(tree, list(MCAS), repeat)
                for name, entry in res.items():
                    acc = runs[label].setdefault(name, {"wall_ms": [], "cpu_ms": [], "check_ms": [],
                                                        "on_cpu_ms": [], "off_cpu_ms": []})
                    for key in acc:
                        acc[key] += entry.get(key, [])
                    meta[label][name] = {k: entry.get(k) for k in ("MF", "feasible", "drivable", "samples")}
    finally:
        if tmp is not None:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=here, check=False,
                           capture_output=True)
    result = {}
    for name in MCAS:
        b, a = runs["before"][name], runs["after"][name]
        med = {f"{label}_{key}": statistics.median(r[key]) for label, r in (("before", b), ("after", a))
               for key in ("wall_ms", "cpu_ms")}
        on, off = statistics.median(a["on_cpu_ms"]), statistics.median(a["off_cpu_ms"])
        result[name] = {**{k: round(v, 4) for k, v in med.items()},
                        "ratio_wall": round(med["after_wall_ms"] / med["before_wall_ms"], 4),
                        "ratio_cpu": round(med["after_cpu_ms"] / med["before_cpu_ms"], 4),
                        "check_ms": round(statistics.median(a["check_ms"]), 4),
                        "check_share_of_after_cpu": round(statistics.median(a["check_ms"])
                                                          / med["after_cpu_ms"], 4),
                        "check_on_cpu_ms": round(on, 4), "check_off_cpu_ms": round(off, 4),
                        "ratio_check_on_off": round(on / off, 4),
                        "runs_per_tree": len(a["wall_ms"]),
                        "MF_before": meta["before"][name]["MF"], "MF_after": meta["after"][name]["MF"],
                        "drivable": meta["after"][name]["drivable"],
                        "samples": meta["after"][name]["samples"]}
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--against", default="9d76a55", help="git revision before the robot check")
    ap.add_argument("--base-tree", help="an existing checkout of --against (skips the temporary worktree)")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=40)
    ap.add_argument("--out", help="also write the JSON here")
    ap.add_argument("--note", default="shared box: absolute times are inflated, the side-by-side ratio is "
                    "the figure", help="how busy the box was (goes into machine.note)")
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker.split(","), args.repeat)))
        return
    started = utc_now()
    machine = machine_info(args.note, loadavg_start=os.getloadavg())
    result = against(args.against, args.base_tree, args.rounds, args.repeat)
    machine["loadavg_end"] = os.getloadavg()
    payload = {"benchmark": "robot_overhead", "date": started, "command": command_line(),
               "against": args.against,
               "what": f"tuner.cost.evaluate of the default preset, {TRACK}, k = {K}",
               "bound": "ratio <= 1.20 (issue: the robot check adds at most 20 %)",
               "machine": machine, "mcas": result}
    write_result(payload, args.out)


if __name__ == "__main__":
    main()
