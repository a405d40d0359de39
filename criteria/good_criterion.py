"""Fischer's good criterion λ1*, λ2* (eq. 5.3-5.12) and the normalized good criterion λ1&, λ2& (eq. 5.13).

Specific force f over the surge and lateral axes (no heave target in the roll/sway
problem); angular velocity ω over roll and pitch (yaw is carried by visuals, 5.4.1, and only
enters ω_norm as printed).  Per quantity p ∈ {f, ω}: internal scale k_Sm (eq. 5.4), error
signals Δ_sc, Δ_sh (eq. 5.5), partial components

    λ*_1p,sc = 1/N Σ_{j=0..N} ‖Δ_sc^j‖,  λ*_1p,sh = 1/N Σ_{j=0..N} ‖Δ_sh^j‖        (eq. 5.6)

and the same over the time derivatives of Δ_sc, Δ_sh for q = 2 (finite differences, profile
``derivative_scheme``); λ*_qp = λ*_qp,sc + λ*_qp,sh (eq. 5.3).  1/N over N+1 samples as printed.

    λ1* = λ*_1f/f_norm + λ*_1ω/ω_norm,   λ2* = λ*_2f/ḟ_norm + λ*_2ω/ω̇_norm      (eq. 5.7-5.8)

with f_norm = max|f_Vm| (5.9), ḟ_norm = max|ḟ_Vm| (5.10) and, as printed in eq. 5.11-5.12,
ω_norm = max(|ω_Vx + ω_Sx|, |ω_Vy + ω_Sy|, |ω_Sz|) (and the same for ω̇): for a
non-rotating target that is max|ω_S|.  A term whose norm is 0 counts 0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from criteria import kernels
from criteria.cue_errors import CueErrors, cue_errors

PARTIAL_KEYS = ("lambda1f_sc", "lambda1f_sh", "lambda1w_sc", "lambda1w_sh",
                "lambda2f_sc", "lambda2f_sh", "lambda2w_sc", "lambda2w_sh")


@dataclass(frozen=True)
class GoodCriterion:
    """λ1*, λ2*, the partial components (``PARTIAL_KEYS``) and the four norms of eq. 5.9-5.12."""

    lambda1: float
    lambda2: float
    partial: Mapping[str, float]
    f_norm: float
    f_dot_norm: float
    omega_norm: float
    omega_dot_norm: float

    def component(self, q: int, p: str) -> float:
        """λ*_qp = λ*_qp,sc + λ*_qp,sh (eq. 5.3), q ∈ {1, 2}, p ∈ {"f", "w"}."""
        return self.partial[f"lambda{q}{p}_sc"] + self.partial[f"lambda{q}{p}_sh"]


@dataclass(frozen=True)
class NormalizedGoodCriterion:
    """λ1&, λ2& of eq. 5.13."""

    lambda1: float
    lambda2: float


def _term(value: float, norm: float) -> float:
    return value / norm if norm > 0 else 0.0


def good_criterion_from_errors(force: CueErrors, rotation: CueErrors, f_V: np.ndarray, omega_V: np.ndarray,
                               omega_S: np.ndarray, omega_Sz: np.ndarray, Ts: float,
                               scheme: str = "central2") -> GoodCriterion:
    """Good criterion from precomputed cue errors of f (rows x, y) and ω (rows roll, pitch).

    The sums over the samples, the rates (``derivative_scheme``) and the norms are one compiled
    pass (``criteria.kernels.good_levels``): level 1 of error e is
    ``np.sqrt(np.sum(e ** 2, axis=0)).sum() / n``, level 2 the same of ``time_derivative(e)``.
    """
    f_V = np.atleast_2d(np.asarray(f_V, dtype=float))
    omega_V = np.atleast_2d(np.asarray(omega_V, dtype=float))
    omega_S = np.atleast_2d(np.asarray(omega_S, dtype=float))
    omega_Sz = np.asarray(omega_Sz, dtype=float)
    omega_sum = np.vstack((omega_V + omega_S, omega_Sz[None, :]))
    rows = (np.ascontiguousarray(x) for x in (force.scale, force.shape, rotation.scale, rotation.shape, f_V))
    sums = kernels.good_levels(*rows, omega_sum, float(Ts), kernels.scheme_code(scheme))
    level1, level2 = sums[0:4], sums[4:8]
    partial = dict(zip(PARTIAL_KEYS, (*level1.tolist(), *level2.tolist()), strict=True))
    f_norm, f_dot_norm, omega_norm, omega_dot_norm = sums[8:12].tolist()
    l1f, l1w = level1[0] + level1[1], level1[2] + level1[3]
    l2f, l2w = level2[0] + level2[1], level2[2] + level2[3]
    return GoodCriterion(
        lambda1=_term(l1f, f_norm) + _term(l1w, omega_norm),
        lambda2=_term(l2f, f_dot_norm) + _term(l2w, omega_dot_norm),
        partial=partial, f_norm=f_norm, f_dot_norm=f_dot_norm,
        omega_norm=omega_norm, omega_dot_norm=omega_dot_norm,
    )


def good_criterion(f_V: np.ndarray, f_S: np.ndarray, omega_V: np.ndarray, omega_S: np.ndarray,
                   omega_Sz: np.ndarray, Ts: float, scheme: str = "central2") -> GoodCriterion:
    """λ1*, λ2* (eq. 5.3-5.12) from (M, N) target/simulated f and ω arrays and the yaw rate ω_Sz."""
    return good_criterion_from_errors(cue_errors(f_V, f_S), cue_errors(omega_V, omega_S), f_V, omega_V,
                                      omega_S, omega_Sz, Ts, scheme)


def normalized_good_criterion(gc: GoodCriterion, delta_O: float, delta_S: float) -> NormalizedGoodCriterion:
    """λ1& = λ*_1f/δ_O + λ*_1ω/δ_S, λ2& = λ*_2f/δ_O + λ*_2ω/δ_S (eq. 5.13)."""
    return NormalizedGoodCriterion(
        lambda1=gc.component(1, "f") / delta_O + gc.component(1, "w") / delta_S,
        lambda2=gc.component(2, "f") / delta_O + gc.component(2, "w") / delta_S,
    )
