"""The robot controller's side of RSI, as ROS-Industrial's ``kuka_rsi_simulator`` plays it: a rehearsal
partner for a ride before the real robot.

Every cycle (4 or 12 ms, absolute deadlines on the monotonic clock) it sends ``<Rob>`` with its axes
(AIPos = ASPos: the simulated robot follows its set point exactly) to the trajectory PC and waits for
the ``<Sen>`` answer until the next deadline.  An answer echoing this cycle's IPOC sets the axes to the
start axes plus AK (absolute corrections, as in ROS-Industrial's setup); a late, missing, unparsable or
wrong-IPOC answer keeps the axes and is counted in ``Delay``.  After ``max_late`` such cycles in a row it
stops (the controller's safety stop), as it does after ``max_cycles`` cycles.  It logs every cycle's
commanded axes.
"""

from __future__ import annotations

import csv
import json
import logging
import socket
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from live.realtime import collector_out, distribution, raise_priority
from live.rsi import RsiMessageError, format_rob, parse_sen

log = logging.getLogger("mcatune.robot_sim")

LOG_COLUMNS = ("cycle", "ipoc", "t_s", "answered", "latency_ms", "A1", "A2", "A3", "A4", "A5", "A6")
"""Columns of the simulator's CSV log (axes in deg, t from the first send)."""


@dataclass
class SimResult:
    """The simulator's log of one session: per cycle the commanded axes (deg) and the answer latency."""

    cycle: float
    start_axes: tuple[float, ...]
    axes: np.ndarray
    answered: np.ndarray
    latency_ns: np.ndarray
    late: int
    wrong_ipoc: int
    unparsable: int
    stop_reason: str
    priority: str
    trailing_silence: int = 0
    """Late cycles at the end before the stop (the trajectory PC's ride had ended)."""

    @property
    def cycles(self) -> int:
        return int(self.axes.shape[0])

    def summary(self) -> dict:
        lat = self.latency_ns[self.answered]
        return {"cycle_ms": self.cycle * 1e3, "cycles": self.cycles, "answered": int(self.answered.sum()),
                "late": self.late, "late_before_end": self.late - self.trailing_silence,
                "wrong_ipoc": self.wrong_ipoc, "unparsable": self.unparsable,
                "stop_reason": self.stop_reason, "priority": self.priority,
                "start_axes_deg": list(self.start_axes),
                "final_axes_deg": self.axes[-1].tolist() if self.cycles else list(self.start_axes),
                "max_step_deg": self.max_step().tolist(), "latency": distribution(lat)}

    def max_step(self) -> np.ndarray:
        """Largest change of each axis between consecutive cycles (deg)."""
        if self.cycles < 2:
            return np.zeros(6)
        return np.abs(np.diff(np.vstack((self.start_axes, self.axes)), axis=0)).max(axis=0)

    def write(self, path: str | Path) -> Path:
        """The log as CSV (``LOG_COLUMNS``) or, for a ``.json`` path, the summary with every axis set."""
        path = Path(path)
        if path.suffix == ".json":
            path.write_text(json.dumps({**self.summary(), "axes_deg": self.axes.tolist(),
                                        "latency_ms": (self.latency_ns / 1e6).tolist()}))
            return path
        t = np.arange(self.cycles) * self.cycle
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(LOG_COLUMNS)
            for j in range(self.cycles):
                w.writerow([j, j * round(self.cycle * 1000), f"{t[j]:.6f}", int(self.answered[j]),
                            f"{self.latency_ns[j] / 1e6:.6f}", *(f"{a:.10f}" for a in self.axes[j])])
        return path


EQ_3_1 = (0.0, -21.37, -24.26, 0.0, 45.63, 0.0)
"""The Robocoaster's start axes (deg), thesis eq. 3.1: the simulated robot's axes at RSI start."""


def run_robot_sim(host: str, port: int, *, cycle: float = 0.012, start_axes=EQ_3_1,
                  max_late: int = 100, max_cycles: int = 1_000_000, first_answer_timeout: float = 30.0,
                  ipoc0: int = 0) -> SimResult:
    """Play the controller against the trajectory PC at ``host:port`` until ``max_late`` late cycles in a
    row (after the first answer; before it, ``first_answer_timeout`` seconds of silence) or ``max_cycles``.

    ``start_axes`` are the robot's axes (deg) at RSI start: eq. 3.1 by default."""
    q0 = np.array(start_axes, dtype=float)
    q = q0.copy()
    cycle_ns = int(round(cycle * 1e9))
    cycle_ms = int(round(cycle * 1000))
    axes = np.empty((max_cycles, 6))
    answered = np.zeros(max_cycles, dtype=bool)
    latency = np.zeros(max_cycles, dtype=np.int64)
    late = wrong = bad = run_late = 0
    served = False
    priority = raise_priority()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.connect((host, port))
    reason = "max cycles"
    j = 0
    with collector_out():
        t0 = time.perf_counter_ns()
        silent_until = t0 + int(first_answer_timeout * 1e9)  # after the collector's own pause
        while j < max_cycles:
            deadline = t0 + (j + 1) * cycle_ns
            ipoc = ipoc0 + j * cycle_ms
            sent = time.perf_counter_ns()
            try:
                sock.send(format_rob(q, q, late, ipoc))
            except ConnectionRefusedError:
                pass  # nobody listening yet (ICMP port unreachable): a missing answer
            ok = False
            while True:
                left = deadline - time.perf_counter_ns()
                if left <= 0:
                    break
                sock.settimeout(left / 1e9)
                try:
                    data = sock.recv(2048)
                except TimeoutError:
                    break
                except ConnectionRefusedError:
                    continue
                got = time.perf_counter_ns()
                try:
                    ak, echoed = parse_sen(data)
                except RsiMessageError as exc:
                    bad += 1
                    log.warning("robot-sim: unparsable answer skipped (%s)", exc)
                    continue
                if echoed != ipoc:
                    wrong += 1  # an answer to another cycle: not this one's
                    continue
                q = q0 + np.asarray(ak)
                latency[j] = got - sent
                ok = True
                break
            axes[j] = q
            answered[j] = ok
            j += 1
            if ok:
                served, run_late = True, 0
            else:
                late += 1
                run_late += 1
                if served and run_late >= max_late:
                    reason = f"{max_late} late cycles in a row"
                    break
                if not served and time.perf_counter_ns() > silent_until:
                    reason = "no answer"
                    break
            left = deadline - time.perf_counter_ns()
            if left > 0:
                time.sleep(left / 1e9)
    sock.close()
    n = j
    return SimResult(cycle=cycle, start_axes=tuple(q0.tolist()), axes=axes[:n].copy(),
                     answered=answered[:n].copy(), latency_ns=latency[:n].copy(), late=late, wrong_ipoc=wrong,
                     unparsable=bad, stop_reason=reason, priority=priority, trailing_silence=run_late)
