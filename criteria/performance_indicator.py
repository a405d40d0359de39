"""Pouliot's performance indicator λ1, λ2 (eq. 5.2, Pouliot et al. 1998).

λ1 = 100·(λ1f/a_max + λ1ω/ω_max), λ2 = 100·(λ2f/a_max + λ2ω/ω_max).  The thesis describes
λ1p as the "normalized average of the square error between the target and simulator motion
signals" and λ2p the same for their rates of change, normalised by the simulator's maximal
acceleration a_max and angular velocity ω_max, without giving formulas or values.
Reading (profile ``pi_error_measure``): ``rms`` — the root of the sample mean of the squared
error-vector norm (units of the signal, so the normalisation is dimensionless); ``mse`` — the
sample mean itself.  a_max, ω_max are profile fields.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from criteria import kernels
from mcas.errors import FieldError


@dataclass(frozen=True)
class PerformanceIndicator:
    """λ1, λ2 of eq. 5.2 and their translational (f) and rotational (ω) parts."""

    lambda1: float
    lambda2: float
    lambda1f: float
    lambda1w: float
    lambda2f: float
    lambda2w: float


def average_square_error(error: np.ndarray, measure: str = "rms") -> float:
    """Sample mean of |e^j|² over time (last axis), rows of ``error`` being the axes.

    ``measure="rms"`` returns its square root, ``"mse"`` the mean itself.
    """
    return _measured(float(np.mean(np.sum(np.atleast_2d(error) ** 2, axis=0))), measure)


def _measured(mean_sq: float, measure: str) -> float:
    """The mean square as ``measure`` reads it: its root (``rms``) or itself (``mse``)."""
    if measure == "rms":
        return float(np.sqrt(mean_sq))
    if measure == "mse":
        return mean_sq
    raise FieldError("pi_error_measure", f"unknown measure {measure!r}; expected 'rms' or 'mse'")


def performance_indicator(f_V: np.ndarray, f_S: np.ndarray, omega_V: np.ndarray, omega_S: np.ndarray,
                          Ts: float, a_max: float, omega_max: float, scheme: str = "central2",
                          measure: str = "rms") -> PerformanceIndicator:
    """λ1, λ2 (eq. 5.2) from target/simulated specific forces and angular velocities, (M, N) arrays.

    The mean squares of the errors and of their rates are one compiled pass
    (``criteria.kernels.error_mean_squares``, the arithmetic of ``average_square_error``)."""
    e_f = np.atleast_2d(np.asarray(f_V, dtype=float) - np.asarray(f_S, dtype=float))
    e_w = np.atleast_2d(np.asarray(omega_V, dtype=float) - np.asarray(omega_S, dtype=float))
    mean_squares = kernels.error_mean_squares(np.ascontiguousarray(e_f), np.ascontiguousarray(e_w), float(Ts),
                                              kernels.scheme_code(scheme))
    l1f, l1w, l2f, l2w = (_measured(v, measure) for v in mean_squares.tolist())
    return PerformanceIndicator(
        lambda1=100.0 * (l1f / a_max + l1w / omega_max),
        lambda2=100.0 * (l2f / a_max + l2w / omega_max),
        lambda1f=l1f, lambda1w=l1w, lambda2f=l2f, lambda2w=l2w,
    )
