"""Scale factors of the simulated motion: k_S1, k_S (eq. 5.15, Fig. 5.11), k_Sm (eq. 5.4), k_a (C5*).

All ratios are 0 when the target's integral (or sum) is 0, as eq. 5.15 defines for
f_Vy = 0.  Integrals use the trapezoid rule on the uniform time grid (the step cancels in
the ratio); eq. 5.4 is printed as sums over the samples and is computed as sums.
"""

from __future__ import annotations

import numpy as np

from criteria import kernels


def _series(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def integral_ratio(simulated: np.ndarray, target: np.ndarray) -> float:
    """∫|simulated|dt / ∫|target|dt of two 1-D series, trapezoid rule; 0 if the target is 0."""
    simulated, target = _series(simulated), _series(target)
    if simulated.ndim != 1 or simulated.shape != target.shape:
        raise ValueError(f"integral_ratio: expected two 1-D series of one length, got shapes "
                         f"{simulated.shape} and {target.shape}")
    return float(kernels.integral_ratio(simulated, target))


def internal_scale_factor(f_S: np.ndarray, f_V: np.ndarray) -> np.ndarray | float:
    """k_Sm = Σ_j |f_Sm^j| / Σ_j |f_Vm^j| per axis (eq. 5.4); 0 for an all-zero target axis.

    Arrays are (M, N) with time last (one factor per row, axis m) or one series (a float).
    """
    f_S, f_V = np.asarray(f_S, dtype=float), np.asarray(f_V, dtype=float)
    k = kernels.cue_errors(_series(np.atleast_2d(f_V)), _series(np.atleast_2d(f_S)))[0]
    return float(k[0]) if f_V.ndim == 1 else k


def mca_scale_factor(f_Sy: np.ndarray, f_Vy_scaled: np.ndarray) -> float:
    """k_S1 = ∫|f_Sy|dt / ∫|k·f_Vy|dt, and 0 when f_Vy ≡ 0 (eq. 5.15)."""
    return float(integral_ratio(f_Sy, f_Vy_scaled))


def global_scale_factor(k: float, k_S1: float) -> float:
    """k_S = k·k_S1 (Fig. 5.11): outer input scale times what the MCA adds."""
    return float(k) * float(k_S1)


def translational_ratio(a_Sy: np.ndarray, f_Vy_scaled: np.ndarray) -> float:
    """k_a = ∫|a_Sy|dt / ∫|k·f_Vy|dt (C5*, Tab. 5.8 with absolute values; 0 when f_Vy ≡ 0).

    Tab. 5.8 prints ∫a_Sy dt / ∫a_Vy dt, which is ~0/~0 on a symmetric S-curve; the
    absolute values make it the share of the target carried by translation.
    """
    return float(integral_ratio(a_Sy, f_Vy_scaled))
