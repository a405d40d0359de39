"""Which MCAs run live at the KUKA RSI cycle: per causal MCA, a 10-minute ride at 4 ms and 12 ms.

Two measurements (JSON to benchmarks/results/live_timing.json):

* ``compute``: the ride's cycle loop (``live.cycle.RidePlan.next``: MCA steps, circular trajectory
  converter, resampling, IK, guard) driven back to back over every cycle of the 10-minute ride, the
  collector off, as ``mcatune ride`` runs it; the distribution (p50, p99, p99.9, max) of the compute
  time per cycle over the RIDE cycles as thread CPU time (``time.thread_time_ns``: what the cycle
  demands, without the preemption a shared box adds) and as wall time (``perf_counter_ns``), the
  cycles whose compute alone exceeds the cycle (late), and the fixed per-cycle RSI overhead (parse one
  <Rob>, format one <Sen>).  This loop keeps its normal priority (a back-to-back loop at SCHED_FIFO
  would take a core from the box's other users for minutes).
* ``realtime``: a real-time loopback ride (``mcatune ride`` against ``mcatune robot-sim``, both in this
  process's children, UDP on 127.0.0.1) for ``--realtime`` MCAs: answer latency at the simulator and its
  late cycles, the ride's own compute distribution.

The ride: the ten built-in tracks one after another, repeated to 10 minutes (each starts and ends at
rest), outer scale k = 0.5, each MCA's ``default`` preset.  The box this runs on is shared; the JSON
records nproc, CPU model and load average, and the figures depend on them (docs/results/live.md;
its tables: ``python -m benchmarks.pages``).

    python benchmarks/live_timing.py [--minutes 10] [--realtime CLRN,MPC] [--realtime-minutes 10]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from provenance import command_line, cpu_model, utc_now

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from live.cycle import DONE, RIDE, TrackInput, make_plan  # noqa: E402
from live.realtime import collector_out, distribution  # noqa: E402
from live.robot_sim import EQ_3_1  # noqa: E402
from live.rsi import format_rob, format_sen, parse_rob  # noqa: E402
from mcas.motion import scale  # noqa: E402
from mcas.plant.robocoaster import default_plant_profile  # noqa: E402
from mcas.registry import MCAS  # noqa: E402
from mcas.tracks import get_track, track_names  # noqa: E402
from mcas.tracks.track import Track  # noqa: E402

K = 0.5
CYCLES = (0.004, 0.012)


def programme(minutes: float) -> Track:
    """The built-in tracks back to back, repeated until ``minutes`` are filled (one uniform grid; it ends
    with the end of a track, at rest)."""
    parts = [get_track(name) for name in track_names()]
    Ts = parts[0].Ts
    f, w, z = [], [], []
    total = 0
    while total * Ts < minutes * 60.0:
        p = parts[len(f) % len(parts)]
        f.append(p.f_y)
        w.append(p.omega_x)
        z.append(p.omega_z)
        total += p.n
    f_y, omega_x, omega_z = (np.concatenate(a) for a in (f, w, z))
    t = Ts * np.arange(f_y.size)
    return Track(name=f"programme-{minutes:g}min", t=t, f_y=f_y, omega_x=omega_x, omega_z=omega_z,
                 description="the built-in tracks back to back", assumptions=())


def machine() -> dict:
    return {"nproc": os.cpu_count(), "cpu": cpu_model(), "load_avg": list(os.getloadavg()),
            "python": platform.python_version(),
            "shared": "the box is shared with other sessions' jobs (2 cores, up to 8 helpers)"}


def rsi_overhead(n: int = 20000) -> dict:
    rob = format_rob(EQ_3_1, EQ_3_1, 0, 123456)
    ak = (0.1, -0.2, 0.3, 0.0, 0.5, -0.6)
    times = np.empty(n, dtype=np.int64)
    with collector_out():
        for i in range(n):
            t0 = time.perf_counter_ns()
            parse_rob(rob)
            format_sen(ak, 123456)
            times[i] = time.perf_counter_ns() - t0
    return distribution(times)


def compute_run(name: str, track: Track, cycle: float) -> dict:
    spec, plant = MCAS[name], default_plant_profile()
    plan = make_plan(spec, spec.preset("default"), TrackInput(scale(track, K)), plant, cycle)
    plan.begin(EQ_3_1)
    cap = plan.n_ride + 10 * plan.ramp_in_cycles + 100
    times = np.empty(cap, dtype=np.int64)
    cpu = np.empty(cap, dtype=np.int64)
    phases = np.empty(cap, dtype=np.int8)
    q = np.empty(6)
    q_set = plan.q_ctrl.copy()
    n = 0
    wall, thread = time.perf_counter_ns, time.thread_time_ns
    with collector_out():
        while n < cap:
            c0, t0 = thread(), wall()
            phase = plan.next(q_set, q)
            times[n], cpu[n] = wall() - t0, thread() - c0
            phases[n] = phase
            n += 1
            q_set[:] = q  # the controller applied it
            if phase == DONE:
                break
    riding = phases[:n] == RIDE
    ride, ride_cpu = times[:n][riding], cpu[:n][riding]
    budget = cycle * 1e9
    d_cpu = distribution(ride_cpu)
    return {"mca": name, "cycle_ms": cycle * 1e3, "ride_cycles": int(ride.size), "mca_steps": plan._k_hi + 1,
            "compute_cpu": d_cpu, "compute_wall": distribution(ride),
            "late_cycles_cpu": int((ride_cpu > budget).sum()), "late_cycles_wall": int((ride > budget).sum()),
            "p999_cpu_over_cycle": d_cpu["p999_ms"] / (cycle * 1e3), "clamped_cycles": plan.clamped_cycles}


def realtime_run(name: str, cycle: float, minutes: float, track_csv: Path) -> dict:
    """``mcatune ride`` and ``mcatune robot-sim`` as two processes on loopback."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    port = 49400 + int(cycle * 1000) + sorted(MCAS).index(name) * 20
    with tempfile.TemporaryDirectory() as tmp:
        db = f"sqlite:///{tmp}/rides.db"
        cli = [sys.executable, "-m", "service.cli"]
        ride = subprocess.Popen([*cli, "ride", "--mca", name, "--scale", str(K), "--track", str(track_csv),
                                 "--cycle", str(cycle), "--port", str(port), "--db", db, "--json"], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(3.0)
        log = Path(tmp) / "sim.json"
        sim = subprocess.run([*cli, "robot-sim", "--port", str(port), "--cycle", str(cycle), "--max-late",
                              "50", "--log", str(log), "--json"], env=env,
                             capture_output=True, text=True, timeout=minutes * 60 * 1.5 + 120)
        out, err = ride.communicate(timeout=120)
        if ride.returncode != 0 or sim.returncode != 0:
            return {"mca": name, "cycle_ms": cycle * 1e3, "error": (err or sim.stderr)[-2000:]}
        ride_summary, sim_summary = json.loads(out), json.loads(sim.stdout)
    return {"mca": name, "cycle_ms": cycle * 1e3, "minutes": minutes,
            "simulator": {k: sim_summary[k] for k in ("cycles", "answered", "late_before_end", "wrong_ipoc",
                                                       "latency", "priority")},
            "ride": {k: ride_summary[k] for k in ("cycles", "counts", "compute", "answer", "priority")}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--mca", default="all", help="comma-separated causal MCAs (default all)")
    ap.add_argument("--realtime", default="CLRN,MPC", help="MCAs for the real-time loopback rides ('' none)")
    ap.add_argument("--realtime-minutes", type=float, default=10.0)
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/live_timing.json"))
    args = ap.parse_args()
    names = [n for n, s in MCAS.items() if s.causal] if args.mca == "all" else args.mca.split(",")
    track = programme(args.minutes)
    result = {"benchmark": "live_timing", "command": command_line(), "date": utc_now(), "machine": machine(),
              "ride": {"track": track.name, "duration_s": track.duration, "Ts_s": track.Ts, "k": K,
                       "preset": "default"},
              "rsi_overhead_per_cycle": rsi_overhead(), "compute": [], "realtime": []}
    for cycle in CYCLES:
        for name in names:
            row = compute_run(name, track, cycle)
            result["compute"].append(row)
            print(json.dumps(row), flush=True)
    rt = [n for n in args.realtime.split(",") if n]
    if rt:
        rt_track = programme(args.realtime_minutes)
        with tempfile.TemporaryDirectory() as tmp:
            csv = Path(tmp) / "programme.csv"
            np.savetxt(csv, np.column_stack((rt_track.t, rt_track.f_y, rt_track.omega_x)), delimiter=",",
                       header="t[s],f_y[m/s^2],omega_x[rad/s]", comments="", fmt="%.10g")
            for name in rt:
                row = realtime_run(name, 0.004, args.realtime_minutes, csv)
                result["realtime"].append(row)
                print(json.dumps(row), flush=True)
    result["machine"]["load_avg_end"] = list(os.getloadavg())
    Path(args.out).write_text(json.dumps(result, indent=1))
    print(json.dumps({"written": args.out}))


if __name__ == "__main__":
    main()
