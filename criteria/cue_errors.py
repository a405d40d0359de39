"""Scale and shape errors of the specific force (eq. 5.4-5.5) and their maxima e*_f,sh.

``f_V`` is the *scaled* target k·f_Vm (``SimulatedMotion.f_Vy``).  With it the internal
scale k_Sy equals k_S1 up to sum-versus-trapezoid, which the thesis's bound
k_S1 ≥ 1 − δ_O/(k·f_Vy) (5.3.3) relies on.  The shape error k_Sm·f_Vm − f_Sm does not depend
on that choice (k_Sm scales inversely with the target); only the scale error does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from criteria import kernels


@dataclass(frozen=True)
class CueErrors:
    """Per-axis internal scale factors and error signals, arrays (M, N) with time last."""

    k_Sm: np.ndarray
    scale: np.ndarray
    shape: np.ndarray


def cue_errors(f_V: np.ndarray, f_S: np.ndarray) -> CueErrors:
    """k_Sm (eq. 5.4) and the scale/shape error signals Δ_sc = f_V·(1 − k_Sm), Δ_sh = k_Sm·f_V − f_S
    (eq. 5.5) of every axis (rows); one compiled pass (``criteria.kernels.cue_errors``)."""
    f_V = np.ascontiguousarray(np.atleast_2d(np.asarray(f_V, dtype=float)))
    f_S = np.ascontiguousarray(np.atleast_2d(np.asarray(f_S, dtype=float)))
    if f_V.shape != f_S.shape or f_V.ndim != 2:
        raise ValueError(f"cue_errors: target shape {f_V.shape} differs from simulated shape {f_S.shape}")
    k_Sm, scale, shape = kernels.cue_errors(f_V, f_S)
    return CueErrors(k_Sm=k_Sm, scale=scale, shape=shape)


def max_shape_error(f_V: np.ndarray, f_S: np.ndarray) -> float:
    """e*_f,sh = max_j |Δf_sh^j| of one axis (Tab. 5.5, C6).

    For the surge axis the target is 0, so k_Sx = 0 and this is max|f_Sx| (^C e*_f,sh, Tab. 6.1).
    """
    return float(np.max(np.abs(cue_errors(f_V, f_S).shape)))
