"""First-order rate limiter ("Rate Limit" block of Fig. 4.1/4.2)."""

from __future__ import annotations

import numpy as np

from mcas.errors import McatuneError
from mcas.kernels import compiled


class RateLimiterState:
    """x_{k+1} = x_k + clip(u_{k+1} − x_k, ±rate·Ts); starts at ``x0`` (neutral)."""

    def __init__(self, rate: float, Ts: float, x0: float = 0.0):
        if not rate > 0:
            raise McatuneError(f"rate limiter: rate must be > 0, got {rate!r}")
        self._dmax = float(rate) * Ts
        self._x0 = float(x0)
        self.x = self._x0

    def reset(self) -> None:
        self.x = self._x0

    def step(self, u: float) -> float:
        d = u - self.x
        dmax = self._dmax
        if d > dmax:
            d = dmax
        elif d < -dmax:
            d = -dmax
        self.x = self.x + d
        return self.x


def rate_limit(u: np.ndarray, rate: float, Ts: float, x0: float = 0.0) -> np.ndarray:
    """Rate-limit a whole signal; same recursion as ``RateLimiterState.step``.

    The first output sample is the first input limited from ``x0``.
    """
    state = RateLimiterState(rate, Ts, x0)
    return _rate_limit_kernel(np.ascontiguousarray(u, dtype=float), state._dmax, state._x0)


@compiled
def _rate_limit_kernel(u: np.ndarray, dmax: float, x0: float) -> np.ndarray:
    """The loop of ``rate_limit`` (compiled): x_k = x_{k−1} + clip(u_k − x_{k−1}, ±dmax)."""
    out = np.empty(u.size)
    x = x0
    for k in range(u.size):
        d = u[k] - x
        if d > dmax:
            d = dmax
        elif d < -dmax:
            d = -dmax
        x = x + d
        out[k] = x
    return out
