"""Benchmark: what the robot check (KR 500-1 inverse kinematics + KRSS limits) adds to an evaluation.

One tuner evaluation (``tuner.cost.evaluate``: MCA + plant + criteria + cost, the unit of every study)
of CLRN and ZyRo with their default presets on the s-curve at k = 0.4, timed side by side with a git
revision before the robot existed: the revision is checked out into a temporary ``git worktree`` (or
an existing tree, ``--base-tree``) and two worker processes, one per tree, pinned to the same core,
take turns call by call (``--calls`` timed evaluations each per MCA, each after an untimed one).
Alternating single calls matters on a virtual machine whose speed drifts by up to 1.8x over seconds
(other tenants on the host): runs minutes apart, or in separate processes one after the other,
compare different speeds.

Prints JSON with, per MCA, the medians (ms, wall and process CPU time) of both trees, their ratio
after/before (the done-when bound is 1.20) and, from this tree alone: the robot check by itself
(``check_robot`` with the plant's sines and cosines, as the plant calls it) and the evaluation with the
check switched off (its result computed once and handed back), alternating with the real one: their
ratio on/off is what the check adds to this tree's evaluation.

    python benchmarks/robot_overhead.py --against 9d76a55 [--calls 600] [--allocator default] \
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
from pathlib import Path

from provenance import command_line, machine_info, utc_now, write_result
from trees import keep_freed_memory

MCAS = ("CLRN", "ZyRo")
K = 0.4
TRACK = "s-curve"


def _calls(names: list[str]) -> tuple[dict, dict]:
    """Per MCA the calls a worker can time ("eval"; with the robot check present also "check", "on",
    "off") and what the evaluation gave (MF, feasible, drivable, samples), with the code on sys.path."""
    from mcas.registry import get_mca
    from tuner.cost import TuningProblem, evaluate, preset_start_point
    from tuner.space import Param, SearchSpace

    calls, info = {}, {}
    for name in names:
        first = get_mca(name).schema()[0]
        problem = TuningProblem(mca=name, space=SearchSpace((Param(first["name"], *first["bounds"]),)),
                                track=TRACK, scale=K)
        params = preset_start_point(problem)
        ev = evaluate(problem, params)       # compile and cache the context
        calls[name] = {"eval": lambda p=problem, x=params: evaluate(p, x)}
        info[name] = {"MF": ev.MF, "feasible": ev.feasible, "drivable": getattr(ev, "drivable", None)}
        try:
            from mcas.plant import kinematics, robocoaster  # noqa: F401 - no robot before it existed
        except ImportError:
            continue
        calls[name].update(_robot_calls(robocoaster, name, problem, params))
        info[name]["samples"] = calls[name].pop("samples")
    return calls, info


def _robot_calls(robocoaster, name: str, problem, params) -> dict:
    """This tree's "check" (the check alone, as the plant calls it), "on" and "off" (the evaluation with
    the plant's ``check_robot`` real, or answering with the result it computed once)."""
    from mcas.pipeline import simulate_ride
    from mcas.plant.kinematics import bryant_trig
    from mcas.registry import get_mca
    from mcas.tracks import get_track
    from tuner.cost import evaluate

    spec = get_mca(name)
    motion = simulate_ride(spec, spec.preset("default"), get_track(TRACK), K)
    poses, robot = motion.ee_pose, motion.plant.robot
    trig = bryant_trig(*(poses[:, j].copy() for j in (3, 4, 5)))
    real = robocoaster.check_robot
    saved = real(robot, motion.t, poses, True, trig)

    def switched(check):
        robocoaster.check_robot = check
        try:
            evaluate(problem, params)
        finally:
            robocoaster.check_robot = real

    return {"check": lambda: real(robot, motion.t, poses, True, trig), "on": lambda: switched(real),
            "off": lambda: switched(lambda *a, **kw: saved), "samples": int(motion.t.size)}


def serve(names: list[str], allocator: str) -> None:
    """Worker: after the evaluations' info, answer each line "MCA CALL" with the wall and process CPU
    time (ms) of the call made a second time (the first, untimed, warms the caches the other worker
    used meanwhile: a tuner worker runs its evaluations back to back); ``allocator="tuner"``: the tuner
    workers' malloc setting first."""
    if allocator == "tuner":
        keep_freed_memory()
    calls, info = _calls(names)
    print(json.dumps(info), flush=True)
    for line in sys.stdin:
        name, call = line.split()
        calls[name][call]()
        t0, c0 = time.perf_counter(), time.process_time()
        calls[name][call]()
        print(f"{(time.perf_counter() - t0) * 1e3} {(time.process_time() - c0) * 1e3}", flush=True)


class Worker:
    """A serving worker with ``tree``'s code, pinned to core 0 like its peer."""

    def __init__(self, tree: Path, allocator: str):
        env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
        pin = ["taskset", "-c", "0"] if sys.platform.startswith("linux") else []
        self.proc = subprocess.Popen([*pin, sys.executable, str(Path(__file__).resolve()), "--serve",
                                      ",".join(MCAS), "--allocator", allocator], cwd=tree, env=env, text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.info = json.loads(self.proc.stdout.readline())

    def time(self, name: str, call: str) -> tuple[float, float]:
        self.proc.stdin.write(f"{name} {call}\n")
        self.proc.stdin.flush()
        wall, cpu = self.proc.stdout.readline().split()
        return float(wall), float(cpu)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def against(rev: str, base_tree: str | None, calls: int, allocator: str) -> dict:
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
        before, after = Worker(base, allocator), Worker(here, allocator)
        times: dict[str, dict[str, list]] = {name: {} for name in MCAS}
        for _ in range(calls):
            for name in MCAS:
                for label, worker, call in (("before", before, "eval"), ("after", after, "eval"),
                                            ("on", after, "on"), ("off", after, "off"),
                                            ("check", after, "check")):
                    times[name].setdefault(label, []).append(worker.time(name, call))
        before.close()
        after.close()
    finally:
        if tmp is not None:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=here, check=False,
                           capture_output=True)
    return {name: _summary(times[name], before.info[name], after.info[name]) for name in MCAS}


def _summary(times: dict[str, list], before: dict, after: dict) -> dict:
    """Medians (wall, CPU) of each kind of call and the ratios."""
    med = {f"{label}_{unit}_ms": round(statistics.median(t[i] for t in runs), 4)
           for label, runs in times.items() for i, unit in enumerate(("wall", "cpu"))}
    return {"before_cpu_ms": med["before_cpu_ms"], "after_cpu_ms": med["after_cpu_ms"],
            "before_wall_ms": med["before_wall_ms"], "after_wall_ms": med["after_wall_ms"],
            "ratio_cpu": round(med["after_cpu_ms"] / med["before_cpu_ms"], 4),
            "ratio_wall": round(med["after_wall_ms"] / med["before_wall_ms"], 4),
            "check_ms": med["check_cpu_ms"],
            "check_share_of_after_cpu": round(med["check_cpu_ms"] / med["after_cpu_ms"], 4),
            "check_on_cpu_ms": med["on_cpu_ms"], "check_off_cpu_ms": med["off_cpu_ms"],
            "ratio_check_on_off": round(med["on_cpu_ms"] / med["off_cpu_ms"], 4),
            "calls_per_kind": len(times["after"]),
            "MF_before": before["MF"], "MF_after": after["MF"], "drivable": after["drivable"],
            "samples": after["samples"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--serve", help=argparse.SUPPRESS)
    ap.add_argument("--against", default="9d76a55", help="git revision before the robot check")
    ap.add_argument("--base-tree", help="an existing checkout of --against (skips the temporary worktree)")
    ap.add_argument("--calls", type=int, default=600, help="alternating calls of each kind per MCA")
    ap.add_argument("--allocator", choices=("tuner", "default"), default="tuner",
                    help="both workers take the tuner workers' malloc setting (tuner.allocator), or keep "
                         "glibc's (default), under which an evaluation's time depends on what ran first")
    ap.add_argument("--note", default="shared box: absolute times are inflated, the side-by-side ratio is "
                    "the figure", help="how busy the box was (goes into machine.note)")
    ap.add_argument("--out", help="also write the JSON here")
    args = ap.parse_args()
    if args.serve:
        serve(args.serve.split(","), args.allocator)
        return
    started = utc_now()
    machine = machine_info(args.note, loadavg_start=os.getloadavg())
    result = against(args.against, args.base_tree, args.calls, args.allocator)
    machine["loadavg_end"] = os.getloadavg()
    payload = {"benchmark": "robot_overhead", "date": started, "command": command_line(),
               "against": args.against,
               "what": f"tuner.cost.evaluate of the default preset, {TRACK}, k = {K}",
               "bound": "ratio <= 1.20 (issue: the robot check adds at most 20 %)",
               "allocator": args.allocator, "machine": machine, "mcas": result}
    write_result(payload, args.out)


if __name__ == "__main__":
    main()
