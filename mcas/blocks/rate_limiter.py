"""Rate and acceleration limiters for tilt channels (thesis 4.1.2 "Rate Limit", 5.4.3).

``limit_rate_and_acceleration`` is the second-order limiter the Robocoaster plant uses for its
centripetal pitch compensation: the output follows the target as fast as a bounded rate
|ẋ| ≤ ``rate_max`` and a bounded acceleration |ẍ| ≤ ``accel_max`` allow, and never overshoots a
target that stops moving.
"""

from __future__ import annotations

import math

import numpy as np

from mcas.errors import McatuneError
from mcas.kernels import compiled


class RateLimiterInputError(McatuneError):
    """Bad argument to a rate limiter; the message names the argument."""


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise RateLimiterInputError(f"{name} must be a positive finite "
                                    f"number, got {value!r}", field="limit_rate_and_acceleration")
    return value


def limit_rate_and_acceleration(target: np.ndarray, Ts: float, rate_max: float, accel_max: float,
                                x0: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Track ``target`` under |ẋ| ≤ rate_max and |ẍ| ≤ accel_max (time-optimal style, no overshoot).

    The discrete double integrator v_k = v_{k-1} + ẍ_k·Ts, x_k = x_{k-1} + v_k·Ts starts at rest at
    ``x0``.  Each step commands the largest speed towards the current target sample from which an
    exact stop is still possible with the acceleration bound h = accel_max·Ts per step:
    with e = |target_k − x_{k-1}|, n = ⌊(√(1 + 8e/(Ts·h)) − 1)/2⌋, the braking-curve speed is
    v* = e/(Ts·(n+1)) + h·n/2 (the discrete counterpart of √(2·a·e), exact on the sampled grid),
    then v* ≤ rate_max and |v* − v_{k-1}| ≤ h.  On the curve the output decelerates by exactly h
    per step and lands on the target (deadbeat last step), so a step target is reached without
    overshoot; the continuous-time law v* = sign(e)·min(v_max, √(2·a_max·|e|)) would overshoot
    by O(a·Ts²) and chatter.

    The loop is inherently sequential: a compiled kernel (``_limit_kernel``).  Returns (x, ẋ, ẍ)
    with ẋ, ẍ the backward differences of x (ẍ_0 = 0, ẋ_0 = 0).
    """
    target = np.asarray(target, dtype=float)
    if target.ndim != 1 or target.size == 0:
        raise RateLimiterInputError(f"target must be a non-empty 1-D "
                                    f"array, got shape {target.shape}", field="limit_rate_and_acceleration")
    if not np.all(np.isfinite(target)):
        bad = int(np.flatnonzero(~np.isfinite(target))[0])
        raise RateLimiterInputError(f"target is not finite at sample {bad}",
                                    field="limit_rate_and_acceleration")
    Ts = _positive("Ts", Ts)
    v_max = _positive("rate_max", rate_max)
    h = _positive("accel_max", accel_max) * Ts
    x = float(x0)
    if not math.isfinite(x):
        raise RateLimiterInputError(f"x0 must be finite, got {x0!r}", field="limit_rate_and_acceleration")

    x_arr, v_arr = _limit_kernel(target, Ts, v_max, h, x)
    a_arr = np.empty_like(v_arr)
    a_arr[0] = 0.0
    np.divide(np.diff(v_arr), Ts, out=a_arr[1:])
    return x_arr, v_arr, a_arr


@compiled
def _limit_kernel(target: np.ndarray, Ts: float, v_max: float, h: float,
                  x0: float) -> tuple[np.ndarray, np.ndarray]:
    """The braking-curve recursion of ``limit_rate_and_acceleration`` on validated inputs: (x, ẋ)."""
    n = target.size
    xs = np.empty(n)
    vs = np.empty(n)
    deadbeat = Ts * h  # below this distance the last step lands exactly (n = 0)
    k8 = 8.0 / (Ts * h)
    x = x0
    v = 0.0
    xs[0] = x
    vs[0] = 0.0
    r_prev = target[0]
    for k in range(1, n):
        r = target[k]
        ff = (r - r_prev) / Ts  # target speed (backward difference), the feed-forward
        r_prev = r
        e = r - x - ff * Ts  # distance to close relative to the moving target
        dist = -e if e < 0.0 else e
        if dist <= deadbeat:
            vd = dist / Ts
        else:
            m = int((math.sqrt(1.0 + k8 * dist) - 1.0) * 0.5)
            vd = dist / (Ts * (m + 1)) + h * m * 0.5
        if e < 0.0:
            vd = -vd
        vd += ff
        if vd > v_max:
            vd = v_max
        elif vd < -v_max:
            vd = -v_max
        if vd > v + h:
            vd = v + h
        elif vd < v - h:
            vd = v - h
        v = vd
        x += v * Ts
        xs[k] = x
        vs[k] = v
    return xs, vs
