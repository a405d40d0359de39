"""One controller cycle of the live ride: vehicle input -> MCA ``step`` -> circular trajectory converter
-> pose on the RSI grid -> inverse kinematics -> guarded axis set point (thesis 3.1, 4.7).

The MCA runs at the track's sample time Ts; cycle j is the pose at t_0 + j·cycle linearly interpolated
between the two MCA samples around it, exactly as ``mcas.plant.rsi_export.resample_pose`` does offline
(``numpy.interp``'s formula), and its axes follow from the previous cycle's by the robot's IK, as
``mcas.plant.kinematics.axes_from_poses`` follows the resampled poses.  So after the ramp-in a ride
commands the offline export's axis values.

Phases: RAMP_IN from the controller's axes to the ride's first pose, RIDE, then on the ride's end,
a stop request (Ctrl-C/SIGTERM) or lost input a WASHOUT to the start pose and RAMP_OUT to the
controller's axes at RSI start (``live.safety.Ramp``); a cycle the guard clamps is recorded.
"""

from __future__ import annotations

import math
import struct

import numpy as np

from live.converter import CircularConverter
from live.safety import AxisLimits, Ramp, guard
from mcas.errors import FieldError
from mcas.motion import Target, scale
from mcas.pipeline import simulate_ride
from mcas.plant.kinematics import inverse_pose_into, robot_from_profile
from mcas.plant.profile import PlantProfile
from mcas.plant.rsi_export import resample_axes

RAMP_IN, RIDE, WASHOUT, RAMP_OUT, DONE = range(5)
PHASES = ("ramp_in", "ride", "washout", "ramp_out", "done")


class TrackInput:
    """A ride played in real time: the samples of a scaled track (``Target``)."""

    live = False

    def __init__(self, target: Target):
        self.t = np.ascontiguousarray(target.t, dtype=float)
        self.Ts = float(target.Ts)
        self.f_y = np.ascontiguousarray(target.f_y, dtype=float).tolist()
        self.omega_x = np.ascontiguousarray(target.omega_x, dtype=float).tolist()
        self.n = self.t.size

    def time(self, k: int) -> float:
        return float(self.t[k])

    def sample(self, k: int) -> tuple[float, float] | None:
        return (self.f_y[k], self.omega_x[k]) if k < self.n else None


VEHICLE_PACKET = struct.Struct("<4sIddd")
"""The vehicle stream datagram: magic ``b"MCAV"``, sequence number (uint32), vehicle time t (s), lateral
specific force f_y (m/s²) and roll rate ω_x (rad/s), little-endian (36 bytes)."""
VEHICLE_MAGIC = b"MCAV"


def vehicle_packet(seq: int, t: float, f_y: float, omega_x: float) -> bytes:
    return VEHICLE_PACKET.pack(VEHICLE_MAGIC, seq & 0xFFFFFFFF, t, f_y, omega_x)


class StreamInput:
    """Vehicle samples from a driving simulator over UDP (``VEHICLE_PACKET``), one per Ts, scaled by k.

    Samples are taken in arrival order from the first packet; ``lag`` (s) is how far the ride plays
    behind the stream's newest sample, so network jitter up to it does not starve the MCA.  A sample
    the ride needs that has not arrived means the input stopped (the ride washes out)."""

    live = True

    def __init__(self, sock, Ts: float, k: float, capacity: int, lag: float):
        self.sock, self.Ts, self.k, self.lag = sock, float(Ts), float(k), float(lag)
        self.sock.setblocking(False)
        self._f = np.zeros(capacity)
        self._w = np.zeros(capacity)
        self.n = 0
        self.bad_packets = 0
        self.seq_gaps = 0
        self._seq = None
        self.started = False

    def poll(self) -> None:
        """Take every datagram waiting on the socket (non-blocking)."""
        while True:
            try:
                data = self.sock.recv(256)
            except (BlockingIOError, InterruptedError):
                return
            if len(data) != VEHICLE_PACKET.size or data[:4] != VEHICLE_MAGIC:
                self.bad_packets += 1
                continue
            _, seq, _, f_y, w_x = VEHICLE_PACKET.unpack(data)
            if not self.started or self.n >= self._f.size:
                continue
            if self._seq is not None and seq != (self._seq + 1) & 0xFFFFFFFF:
                self.seq_gaps += 1
            self._seq = seq
            self._f[self.n], self._w[self.n] = self.k * f_y, self.k * w_x
            self.n += 1

    def start(self) -> None:
        """Begin taking samples (after the ramp-in: the MCA starts from rest on the newest input)."""
        self.poll()
        self.started = True

    def time(self, k: int) -> float:
        return k * self.Ts

    def sample(self, k: int) -> tuple[float, float] | None:
        self.poll()
        return (float(self._f[k]), float(self._w[k])) if k < self.n else None


class RidePlan:
    """The set point of every cycle; ``next(q_set, out)`` writes cycle's axes (deg) into ``out``."""

    def __init__(self, stepper, converter: CircularConverter, robot, source, cycle: float,
                 limits: AxisLimits, max_cycles: int | None = None):
        self.stepper, self.converter, self.robot, self.source = stepper, converter, robot, source
        self.cycle, self.limits = float(cycle), limits
        if source.live:
            self.n_ride = max_cycles or 0
        else:
            duration = float(source.t[-1] - source.t[0])
            self.n_ride = int(math.floor(duration / self.cycle * (1.0 + 1e-12))) + 1
            if max_cycles:
                self.n_ride = min(self.n_ride, max_cycles)
        self.t0 = -source.lag if source.live else float(source.t[0])
        self.phase = RAMP_IN
        self.events: list[dict] = []
        self.clamped_cycles = 0
        self._q_prev_rad = np.array(robot.q_start, dtype=float)
        self._pose_lo, self._pose_hi = np.empty(6), np.empty(6)
        self._pose = np.empty(6)
        self._q_last = np.zeros(6)    # last commanded axes (deg)
        self._q_before = np.zeros(6)  # the one before (velocity estimate)
        self.cycles = 0               # cycles commanded so far
        self.ride_start_cycle: int | None = None
        self._stop_reason: str | None = None
        self._rest_axes()  # compiles and warms every kernel before the controller's first cycle

    # ---------------------------------------------------------------- ride samples
    def _ride_axes(self, j: int, out: np.ndarray) -> bool:
        """Axes (deg) of ride cycle j; False when the input has not delivered the samples it needs."""
        src, conv = self.source, self.converter
        t_j = self.t0 + self.cycle * j
        while self._k_hi < src.n - 1 or src.live:
            if src.time(self._k_hi) > t_j:
                break
            s = src.sample(self._k_hi + 1)
            if s is None:
                return False
            self._pose_lo[:] = self._pose_hi
            self._pose_hi[:] = conv.step(self.stepper.step(s[0], s[1]))
            self._k_hi += 1
        pose = self._pose
        x_hi = src.time(self._k_hi)
        if t_j >= x_hi or self._k_hi == 0:
            pose[:] = self._pose_hi
        else:
            x_lo = src.time(self._k_hi - 1)
            pose[:] = (self._pose_hi - self._pose_lo) / (x_hi - x_lo) * (t_j - x_lo) + self._pose_lo
        q = self._q_prev_rad
        status = inverse_pose_into(self.robot, pose, q, q)
        if status:
            self.event("ik", j=j, status=status)
        np.rad2deg(q, out=out)
        return True

    def _start_samples(self, first: tuple[float, float]) -> None:
        """MCA and converter from rest, stepped with the ride's first input sample."""
        self.stepper.reset()
        self.converter.reset()
        self._pose_hi[:] = self.converter.step(self.stepper.step(first[0], first[1]))
        self._k_hi = 0

    def _rest_axes(self) -> np.ndarray:
        """The axes of the MCA at rest (one step on zero input, then reset): the live ride's start pose."""
        self._start_samples((0.0, 0.0))
        self._q_prev_rad = np.array(self.robot.q_start, dtype=float)
        q = np.empty(6)
        self._ride_axes(0, q)
        self.stepper.reset()
        self.converter.reset()
        return q

    # ---------------------------------------------------------------- phases
    def event(self, kind: str, **data) -> None:
        self.events.append({"kind": kind, "cycle": self.cycles, "phase": PHASES[self.phase], **data})

    def begin(self, q_ctrl) -> None:
        """Start from the controller's axes at RSI start (deg): plan the ramp-in to the ride's first pose."""
        self.q_ctrl = np.array(q_ctrl, dtype=float)
        self._q_last[:] = self._q_before[:] = self.q_ctrl
        if self.source.live:
            self.q_start = self._rest_axes()
        else:
            self._start_samples(self.source.sample(0))
            self.q_start = np.empty(6)
            self._ride_axes(0, self.q_start)
        self._ramp = Ramp(self.q_ctrl, np.zeros(6), self.q_start, self.cycle, self.limits)
        self._i = 0
        self._waiting = self.source.live
        self.ramp_in_cycles = self._ramp.n

    def stop(self, reason: str) -> None:
        """End the ride by the washout and end ramp (Ctrl-C, SIGTERM, a safety stop)."""
        if self._stop_reason is None and self.phase in (RAMP_IN, RIDE):
            self._stop_reason = reason

    def _ramp_to(self, phase: int, target: np.ndarray, reason: str) -> None:
        v0 = (self._q_last - self._q_before) / self.cycle
        self._ramp = Ramp(self._q_last, v0, target, self.cycle, self.limits)
        self._i = 0
        self.event(PHASES[phase], reason=reason, cycles=self._ramp.n)
        self.phase = phase

    def next(self, q_set, out: np.ndarray) -> int:
        """Axes (deg) of the next cycle into ``out``, guarded against ``q_set`` (the controller's set
        point); returns the phase of this cycle (``DONE``: nothing more to command; ``out`` holds the
        last set point)."""
        if self._stop_reason is not None and self.phase in (RAMP_IN, RIDE):
            self._ramp_to(WASHOUT, self.q_start, self._stop_reason)
        commanded = self.phase
        if self.phase in (RAMP_IN, WASHOUT, RAMP_OUT):
            self._i += 1
            self._ramp.at(self._i, out)
            if self._i >= self._ramp.n:
                if self.phase == RAMP_IN:
                    self.phase = RIDE
                    self.ride_start_cycle = self.cycles + 1
                    self._j = 0
                    if self.source.live:
                        self.source.start()
                elif self.phase == WASHOUT:
                    self._ramp_to(RAMP_OUT, self.q_ctrl, "end")
                else:
                    self.phase = DONE
        elif self.phase == RIDE and self._waiting:
            first = self.source.sample(0)  # the live ride holds the start pose until the stream starts
            out[:] = self.q_start
            if first is not None:
                self._start_samples(first)
                self._q_prev_rad = np.deg2rad(self.q_start)
                self._waiting = False
                self.ride_start_cycle = self.cycles + 1
                self.event("input", state="started")
        elif self.phase == RIDE:
            if self._j >= self.n_ride and not (self.source.live and self.n_ride == 0):
                self._ramp_to(WASHOUT, self.q_start, "ride end")
                return self.next(q_set, out)
            if not self._ride_axes(self._j, out):
                self._ramp_to(WASHOUT, self.q_start, "input stopped" if self.source.live else "track end")
                return self.next(q_set, out)
            self._j += 1
        else:
            out[:] = self._q_last
            return DONE
        flags = guard(out, np.asarray(q_set, dtype=float), self.limits, self.cycle)
        if flags:
            self.clamped_cycles += 1
            if self.clamped_cycles <= 100:
                self.event("clamp", flags=flags)
        self._q_before[:] = self._q_last
        self._q_last[:] = out
        self.cycles += 1
        return commanded


def make_plan(spec, params, source, plant: PlantProfile, cycle: float,
              max_cycles: int | None = None) -> RidePlan:
    """The ride plan of a causal MCA (its stepper at the input's Ts) on the plant's robot."""
    if not spec.causal:
        raise FieldError("mca", f"{spec.name} is not causal (its output needs the future): it plays its "
                                f"precomputed ride")
    stepper = spec.stepper(params, source.Ts, plant) if spec.uses_plant else spec.stepper(params, source.Ts)
    converter = CircularConverter(plant, source.Ts, getattr(stepper, "rotation_centre", (0.0, 0.0)))
    robot = robot_from_profile(plant)
    return RidePlan(stepper, converter, robot, source, cycle, AxisLimits.of(robot), max_cycles)


class PlaybackPlan(RidePlan):
    """A non-causal MCA's ride (its output needs the future): the precomputed axes of the RSI grid
    played cycle by cycle, as the thesis's trajectory PC played its rides; ramps and guard as live."""

    def __init__(self, axes_deg: np.ndarray, robot, source: TrackInput, cycle: float, limits: AxisLimits,
                 max_cycles: int | None = None):
        self._played = np.ascontiguousarray(axes_deg, dtype=float)
        super().__init__(None, None, robot, source, cycle, limits, max_cycles)
        self.n_ride = min(self.n_ride, self._played.shape[0])

    def _start_samples(self, first) -> None:
        pass

    def _rest_axes(self) -> np.ndarray:
        return self._played[0].copy()

    def _ride_axes(self, j: int, out: np.ndarray) -> bool:
        if j >= self._played.shape[0]:
            return False
        out[:] = self._played[j]
        return True


def make_playback(spec, params, track, k: float, plant: PlantProfile, cycle: float,
                  max_cycles: int | None = None) -> PlaybackPlan:
    """The precomputed ride of any MCA (the only way a non-causal one rides)."""
    robot = robot_from_profile(plant)
    return PlaybackPlan(offline_axes(spec, params, track, k, plant, cycle), robot,
                        TrackInput(scale(track, k)), cycle, AxisLimits.of(robot), max_cycles)


def offline_axes(spec, params, track, k: float, plant: PlantProfile, cycle: float) -> np.ndarray:
    """The axes (deg) of ``simulate --export`` on the RSI grid (``resample_axes``: the plant's EE pose
    resampled, then the robot's IK followed from q_start): what a ride's RIDE cycles command."""
    _, _, axes = resample_axes(simulate_ride(spec, params, track, k, plant), cycle)
    return np.rad2deg(axes)
