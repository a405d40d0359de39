"""What a trustworthy trajectory PC adds to the set points: smooth ramps between poses and a guard
that never lets an axis beyond its range or its speed.

A ramp is the quintic (minimum-jerk) polynomial from the current axes and axis speeds to a rest pose,
with zero acceleration at both ends; its duration is the shortest multiple of the cycle at which every
axis stays within ``speed_fraction`` of its speed limit and within its acceleration limit (mcatune
defaults, ``RAMP_SPEED_FRACTION``, ``RAMP_MIN_S``).  The guard clamps each commanded axis to its range
less ``RANGE_MARGIN_DEG`` and its step from the controller's set point to one cycle at the axis speed
limit, and says which it clamped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RAMP_SPEED_FRACTION = 0.5
"""Peak axis speed of a ramp, as a fraction of each axis's speed limit (mcatune default)."""
RAMP_MIN_S = 1.0
"""Shortest ramp (s), so even a tiny correction starts and ends gently (mcatune default)."""
RANGE_MARGIN_DEG = 0.5
"""Distance (deg) the guard keeps from each axis's range limits (mcatune default)."""

CLAMP_RANGE = 1
"""Guard flag: an axis was clamped to its range."""
CLAMP_SPEED = 2
"""Guard flag: an axis step was clamped to one cycle at its speed limit."""


@dataclass(frozen=True)
class AxisLimits:
    """Axis ranges and speeds in the controller's units (deg, deg/s), A1..A6."""

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray

    @classmethod
    def of(cls, robot) -> AxisLimits:
        """The limits of a kinematic plant (``mcas.plant.kinematics``: rad, rad/s, rad/s²)."""
        return cls(*(np.rad2deg(np.asarray(getattr(robot, name), dtype=float))
                     for name in ("q_min", "q_max", "qd_max", "qdd_max")))


class Ramp:
    """Quintic from (q0, v0) [deg, deg/s] at rest-acceleration to q1 at rest, over ``n`` cycles.

    ``at(i, out)`` writes the axes of cycle i = 1..n (cycle n is q1); the ramp starts one cycle after
    the set point (q0, v0)."""

    def __init__(self, q0, v0, q1, cycle: float, limits: AxisLimits,
                 speed_fraction: float = RAMP_SPEED_FRACTION, min_duration: float = RAMP_MIN_S):
        self.q0, self.v0, self.q1 = (np.array(a, dtype=float) for a in (q0, v0, q1))
        self.cycle = float(cycle)
        T = max(min_duration, self.cycle)
        v_lim = speed_fraction * limits.qd_max
        while True:
            n = max(1, math.ceil(T / self.cycle - 1e-9))
            T = n * self.cycle
            self._coefficients(T)
            speed, accel = self._peaks(T)
            if np.all(speed <= np.maximum(v_lim, np.abs(self.v0))) and np.all(accel <= limits.qdd_max):
                break
            T *= 1.25
        self.n, self.T = n, T

    def _coefficients(self, T: float) -> None:
        # x(τ) = q0 + v0·T·τ + c3·τ³ + c4·τ⁴ + c5·τ⁵: x(1) = q1, x'(1) = 0, x''(1) = 0, x''(0) = 0
        D = self.q1 - self.q0 - self.v0 * T
        V = -self.v0 * T
        M = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
        self._c = np.linalg.solve(M, np.vstack((D, V, np.zeros_like(D))))  # (3, 6): c3, c4, c5

    def _peaks(self, T: float) -> tuple[np.ndarray, np.ndarray]:
        tau = np.linspace(0.0, 1.0, 201)[:, None]
        c3, c4, c5 = self._c
        speed = (self.v0 * T + 3 * c3 * tau**2 + 4 * c4 * tau**3 + 5 * c5 * tau**4) / T
        accel = (6 * c3 * tau + 12 * c4 * tau**2 + 20 * c5 * tau**3) / T**2
        return np.abs(speed).max(axis=0), np.abs(accel).max(axis=0)

    def at(self, i: int, out: np.ndarray) -> np.ndarray:
        if i >= self.n:
            out[:] = self.q1
            return out
        tau = i / self.n
        c3, c4, c5 = self._c
        out[:] = self.q0 + self.v0 * (self.T * tau) + c3 * tau**3 + c4 * tau**4 + c5 * tau**5
        return out


def guard(q: np.ndarray, q_set: np.ndarray, limits: AxisLimits, cycle: float) -> int:
    """Clamp ``q`` (deg, in place) to the ranges less the margin and to one cycle's speed-limited step
    from the controller's set point ``q_set``; returns the ``CLAMP_*`` flags that acted (0: none)."""
    flags = 0
    for i in range(6):
        lo, hi = limits.q_min[i] + RANGE_MARGIN_DEG, limits.q_max[i] - RANGE_MARGIN_DEG
        x = q[i]
        if x != x:  # NaN: hold the set point
            x = q_set[i]
            flags |= CLAMP_RANGE
        elif x < lo or x > hi:
            x = lo if x < lo else hi
            flags |= CLAMP_RANGE
        step = limits.qd_max[i] * cycle
        if x > q_set[i] + step:
            x = q_set[i] + step
            flags |= CLAMP_SPEED
        elif x < q_set[i] - step:
            x = q_set[i] - step
            flags |= CLAMP_SPEED
        q[i] = x
    return flags
