"""The trajectory PC: answers the robot controller's RSI cycle with the tuned MCA's axis corrections.

``RideServer`` binds a UDP port, waits for ``<Rob>``, and answers each datagram at once with
``<Sen>``: the AK corrections of this cycle (``RidePlan.next``) relative to the axes the controller
reported at RSI start, and the echoed IPOC.  Stale datagrams queued behind a slow cycle are dropped
(only the newest is answered) and counted as missed cycles: the plan advances one cycle per answer,
so a missed cycle is never made up with a jump.  An unparsable datagram or one with an IPOC that does
not advance is logged and skipped.  ``stop()`` (Ctrl-C, SIGTERM) ends the ride by the washout and end
ramp; a controller that goes silent for ``silence_timeout`` ends it where it is.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import logging
import signal
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from live.cycle import DONE, PHASES, RidePlan
from live.realtime import collector_out, distribution, histogram, raise_priority
from live.rsi import RsiMessageError, format_sen, parse_rob

log = logging.getLogger("mcatune.ride")

END_HOLD_S = 0.2
"""After the end ramp the ride keeps answering with its final set point this long (s), so a controller
that lost one of the last answers still ends exactly at its start axes (mcatune default)."""


@dataclass
class RideRecord:
    """What a ride commanded and how its cycles were timed (axes deg, times ns)."""

    setup: dict
    cycle: float
    start_axes: list
    axes: np.ndarray
    phases: np.ndarray
    compute_ns: np.ndarray
    answer_ns: np.ndarray
    ipoc: np.ndarray
    events: list
    counts: dict
    priority: str
    ramp_in_cycles: int
    ride_start_cycle: int | None
    status: str
    started_at: str
    limits: dict = field(default_factory=dict)

    @property
    def ride_start_ipoc(self) -> int | None:
        """The controller's IPOC of the first RIDE cycle (aligns the ride with a controller's log)."""
        s = self.ride_start_cycle
        return int(self.ipoc[s]) if s is not None and s < self.ipoc.size else None

    def summary(self) -> dict:
        """Everything but the per-cycle arrays (the ride's row in ``mcatune rides list/show``)."""
        late = int((self.answer_ns > self.cycle * 1e9).sum())
        return {"setup": self.setup, "cycle_ms": self.cycle * 1e3, "status": self.status,
                "started_at": self.started_at, "cycles": int(self.axes.shape[0]),
                "ramp_in_cycles": self.ramp_in_cycles, "ride_start_cycle": self.ride_start_cycle,
                "start_axes_deg": self.start_axes, "ride_start_ipoc": self.ride_start_ipoc,
                "counts": {**self.counts, "late_answers": late},
                "priority": self.priority, "limits": self.limits,
                "phase_cycles": {name: int((self.phases == i).sum()) for i, name in enumerate(PHASES)},
                "compute": distribution(self.compute_ns), "answer": distribution(self.answer_ns),
                "compute_histogram": histogram(self.compute_ns),
                "events": self.events[:500], "n_events": len(self.events)}


class RideServer:
    """One ride over RSI at ``host:port`` (UDP); ``run()`` returns its :class:`RideRecord`."""

    def __init__(self, plan: RidePlan, setup: dict, *, host: str = "127.0.0.1", port: int = 49152,
                 max_cycles: int = 2_000_000, first_timeout: float = 60.0, silence_timeout: float = 1.0,
                 progress: Callable[[dict], None] | None = None, progress_every: float = 0.5):
        self.plan, self.setup = plan, setup
        self.cycle = plan.cycle
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.address = self.sock.getsockname()
        self.max_cycles = max_cycles
        self.end_hold = max(1, int(round(END_HOLD_S / self.cycle)))
        self.first_timeout, self.silence_timeout = first_timeout, silence_timeout
        self.progress, self.progress_every = progress, progress_every
        self._stop: str | None = None

    def stop(self, reason: str = "stop requested") -> None:
        """Ask the ride to end by its washout and end ramp (safe from a signal handler)."""
        self._stop = reason

    def run(self) -> RideRecord:
        plan, sock, cap = self.plan, self.sock, self.max_cycles
        cycle_ms = int(round(self.cycle * 1000))
        axes = np.empty((cap, 6))
        phases = np.empty(cap, dtype=np.int8)
        compute = np.empty(cap, dtype=np.int64)
        answer = np.empty(cap, dtype=np.int64)
        ipocs = np.empty(cap, dtype=np.int64)
        counts = {"unparsable": 0, "stale_dropped": 0, "missed_cycles": 0, "ipoc_not_advancing": 0,
                  "controller_delay": 0}
        q = np.empty(6)
        ak = np.empty(6)
        prev_ipoc = None
        status = "done"
        started_at = dt.datetime.now(dt.UTC).isoformat()
        priority = raise_priority()
        n = held = 0
        next_progress = 0
        sock.settimeout(self.first_timeout)
        with collector_out():
            while n < cap:
                try:
                    data, addr = sock.recvfrom(4096)
                except TimeoutError:
                    status = "no controller" if prev_ipoc is None else "controller silent"
                    plan.event("controller", state=status)
                    break
                t_rx = time.perf_counter_ns()
                data, addr = self._newest(data, addr, counts)
                try:
                    msg = parse_rob(data)
                except RsiMessageError as exc:
                    counts["unparsable"] += 1
                    log.warning("ride: unparsable datagram skipped (%s)", exc)
                    continue
                if prev_ipoc is None:
                    plan.begin(msg.aipos)
                    sock.settimeout(self.silence_timeout)
                elif msg.ipoc <= prev_ipoc:
                    counts["ipoc_not_advancing"] += 1
                    log.warning("ride: IPOC %d after %d skipped (not advancing)", msg.ipoc, prev_ipoc)
                    continue
                elif msg.ipoc - prev_ipoc > cycle_ms:
                    counts["missed_cycles"] += (msg.ipoc - prev_ipoc) // cycle_ms - 1
                prev_ipoc = msg.ipoc
                counts["controller_delay"] = msg.delay
                if self._stop is not None:
                    plan.stop(self._stop)
                    status = "stopped"
                t_c = time.perf_counter_ns()
                phase = plan.next(msg.aspos, q)
                compute[n] = time.perf_counter_ns() - t_c
                np.subtract(q, plan.q_ctrl, out=ak)
                sock.sendto(format_sen(ak, msg.ipoc), addr)
                t_tx = time.perf_counter_ns()
                axes[n] = q
                phases[n] = phase
                answer[n] = t_tx - t_rx
                ipocs[n] = msg.ipoc
                n += 1
                if self.progress is not None and t_tx >= next_progress:
                    next_progress = t_tx + int(self.progress_every * 1e9)
                    self.progress({"cycle": n, "phase": PHASES[phase], "axes_deg": q.tolist(),
                                   "counts": dict(counts)})
                if phase == DONE:
                    held += 1
                    if held > self.end_hold:
                        break
        sock.close()
        limits = plan.limits
        return RideRecord(setup=self.setup, cycle=self.cycle,
                          start_axes=plan.q_ctrl.tolist() if prev_ipoc is not None else [],
                          axes=axes[:n].copy(), phases=phases[:n].copy(), compute_ns=compute[:n].copy(),
                          answer_ns=answer[:n].copy(), ipoc=ipocs[:n].copy(), events=plan.events,
                          counts=counts, priority=priority, ramp_in_cycles=getattr(plan, "ramp_in_cycles", 0),
                          ride_start_cycle=plan.ride_start_cycle,
                          status=status, started_at=started_at,
                          limits={k: getattr(limits, k).tolist() for k in ("q_min", "q_max", "qd_max")})

    def _newest(self, data: bytes, addr, counts: dict):
        """The newest datagram waiting (older ones are stale cycles: dropped and counted)."""
        sock = self.sock
        timeout = sock.gettimeout()
        sock.setblocking(False)
        try:
            while True:
                try:
                    newer, addr2 = sock.recvfrom(4096)
                except (BlockingIOError, InterruptedError):
                    break
                counts["stale_dropped"] += 1
                data, addr = newer, addr2
        finally:
            sock.settimeout(timeout)
        return data, addr


class ProgressWriter:
    """Writes the ride's latest progress to the store from a thread at most every ``every`` s, so the
    cycle loop only swaps a reference (no database write in the loop)."""

    def __init__(self, write: Callable[[dict], None], every: float = 0.5):
        self._write, self.every = write, every
        self._latest: dict | None = None
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ride-progress", daemon=True)
        self._thread.start()

    def __call__(self, progress: dict) -> None:
        self._latest = progress

    def _run(self) -> None:
        while not self._done.wait(self.every):
            latest, self._latest = self._latest, None
            if latest is not None:
                try:
                    self._write(latest)
                except Exception as exc:  # noqa: BLE001 - the live page is best effort; the ride goes on
                    log.warning("ride: progress not written (%s)", exc)

    def close(self) -> None:
        self._done.set()
        self._thread.join(5.0)


@contextlib.contextmanager
def stop_on_signals(server: RideServer):
    """SIGINT (Ctrl-C) and SIGTERM end the ride by its ramp (main thread only; restored afterwards)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = {signal.SIGINT: "Ctrl-C", signal.SIGTERM: "SIGTERM"}
    previous = {s: signal.signal(s, lambda signum, _f: server.stop(names[signum])) for s in names}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def record_arrays(rec: RideRecord) -> dict[str, np.ndarray]:
    return {"axes": rec.axes, "phases": rec.phases, "compute_ns": rec.compute_ns, "answer_ns": rec.answer_ns,
            "ipoc": rec.ipoc}


def run_recorded(server: RideServer, store=None) -> tuple[RideRecord, str | None]:
    """Run the ride (signals end it by its ramp) and store it: a ``running`` row with live progress while
    it runs, then its summary and per-cycle arrays.  Returns (record, ride id or None without a store)."""
    from studies import rides

    ride_id = writer = None
    setup = server.setup
    if store is not None:
        ride_id = rides.create_ride(store, mca=setup["mca"], source=setup["source"], input=setup["input"],
                                    cycle_ms=server.cycle * 1e3, study_id=setup.get("study_id"),
                                    summary={"setup": setup})
        writer = ProgressWriter(lambda p: rides.set_progress(store, ride_id, p))
        server.progress = writer
    try:
        with stop_on_signals(server):
            rec = server.run()
    finally:
        if writer is not None:
            writer.close()
    if store is not None:
        n = int(rec.axes.shape[0])
        final = {"cycle": n, "phase": PHASES[rec.phases[-1]] if n else "done",
                 "axes_deg": rec.axes[-1].tolist() if n else [], "counts": rec.counts}
        rides.finish_ride(store, ride_id, rec.status, rec.summary(), record_arrays(rec), final)
    return rec, ride_id
