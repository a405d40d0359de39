"""The per-sample work of the criteria as compiled loops (numba), bit for bit numpy's arithmetic.

One ride's criteria are ~60 numpy calls on 3571-sample arrays (errors, their rates, norms,
extremes, integrals); their call overhead, not the arithmetic, was most of ``criteria.evaluate``.
Each kernel here does one measure's arithmetic in numpy's order (``mcas.kernels.arrays``:
pairwise sums, ``numpy.gradient``), so the values are the same bits as the numpy expressions
they replace, which stay in the docstrings and in ``tests/test_kernels.py`` as the reference.

Time derivatives use the profile's ``derivative_scheme`` by its index in
``criteria.finite_difference.DERIVATIVE_SCHEMES`` (``scheme_code``).
"""

from __future__ import annotations

import math

import numpy as np

from criteria.finite_difference import DERIVATIVE_SCHEMES
from mcas.errors import FieldError
from mcas.kernels import compiled
from mcas.kernels.arrays import gradient_into, pairwise_sum


def scheme_code(scheme: str) -> int:
    """Index of ``scheme`` in ``DERIVATIVE_SCHEMES`` (ValueError naming the valid ones)."""
    try:
        return DERIVATIVE_SCHEMES.index(scheme)
    except ValueError:
        from mcas.errors import names

        raise FieldError("derivative_scheme", f"unknown scheme {scheme!r}; "
                         f"expected one of {names(DERIVATIVE_SCHEMES)}") from None


@compiled
def _rate_into(x, Ts, scheme, out):
    """``time_derivative(x, Ts, DERIVATIVE_SCHEMES[scheme])`` of one row into ``out``."""
    if scheme == 0:
        gradient_into(x, Ts, 2, out)
    elif scheme == 1:
        gradient_into(x, Ts, 1, out)
    else:
        for k in range(1, x.size):
            out[k] = (x[k] - x[k - 1]) / Ts
        out[0] = out[1]


@compiled
def rates(x, Ts, scheme):
    """``time_derivative(x, Ts, scheme)`` of an (M, N) array, row by row."""
    out = np.empty(x.shape)
    for m in range(x.shape[0]):
        _rate_into(x[m], Ts, scheme, out[m])
    return out


@compiled
def cue_errors(f_V, f_S):
    """(k_Sm, Δ_sc, Δ_sh) of (M, N) arrays (eq. 5.4-5.5):
    k_Sm = Σ|f_S|/Σ|f_V| per row (0 where Σ|f_V| = 0), Δ_sc = f_V·(1 − k_Sm), Δ_sh = k_Sm·f_V − f_S."""
    M, N = f_V.shape
    k = np.empty(M)
    sc = np.empty((M, N))
    sh = np.empty((M, N))
    tmp = np.empty(N)
    for m in range(M):
        for j in range(N):
            tmp[j] = abs(f_S[m, j])
        num = pairwise_sum(tmp, 0, N)
        for j in range(N):
            tmp[j] = abs(f_V[m, j])
        den = pairwise_sum(tmp, 0, N)
        k[m] = num / den if den > 0 else 0.0
        one_minus = 1.0 - k[m]
        for j in range(N):
            sc[m, j] = f_V[m, j] * one_minus
            sh[m, j] = k[m] * f_V[m, j] - f_S[m, j]
    return k, sc, sh


@compiled
def _column_square_sums(x, tmp):
    """``np.sum(x ** 2, axis=0)`` of an (M, N) array, into ``tmp``."""
    M, N = x.shape
    for j in range(N):
        s = 0.0
        for m in range(M):
            s += x[m, j] * x[m, j]
        tmp[j] = s


@compiled
def _norm_sum(x, tmp):
    """``np.sqrt(np.sum(x ** 2, axis=0)).sum()`` of an (M, N) array (Σ_j ‖x^j‖)."""
    _column_square_sums(x, tmp)
    for j in range(x.shape[1]):
        tmp[j] = math.sqrt(tmp[j])
    return pairwise_sum(tmp, 0, x.shape[1])


@compiled
def max_abs(x):
    """``np.max(np.abs(x))`` (0 for an empty array)."""
    out = 0.0
    for v in x.ravel():
        a = abs(v)
        if a > out:
            out = a
    return out


@compiled
def good_levels(force_sc, force_sh, rot_sc, rot_sh, f_V, omega_sum, Ts, scheme):
    """The good criterion's sums (eq. 5.6, 5.9-5.12): Σ_j ‖Δ^j‖/n and Σ_j ‖Δ̇^j‖/n (n = N − 1) of
    Δ_f,sc, Δ_f,sh, Δ_ω,sc, Δ_ω,sh (8 values), then max|f_V|, max|ḟ_V|, max|ω_sum|, max|ω̇_sum|."""
    N = f_V.shape[1]
    n = N - 1
    tmp = np.empty(N)
    out = np.empty(12)
    errors = (force_sc, force_sh, rot_sc, rot_sh)
    for e in range(4):
        x = errors[e]
        out[e] = _norm_sum(x, tmp) / n
        out[4 + e] = _norm_sum(rates(x, Ts, scheme), tmp) / n
    out[8] = max_abs(f_V)
    out[9] = max_abs(rates(f_V, Ts, scheme))
    out[10] = max_abs(omega_sum)
    out[11] = max_abs(rates(omega_sum, Ts, scheme))
    return out


@compiled
def _mean_square(x, tmp):
    """``np.mean(np.sum(x ** 2, axis=0))`` of an (M, N) array."""
    _column_square_sums(x, tmp)
    return pairwise_sum(tmp, 0, x.shape[1]) / x.shape[1]


@compiled
def error_mean_squares(e_f, e_w, Ts, scheme):
    """Pouliot's mean squares (eq. 5.2): of e_f, e_ω and of their time derivatives (4 values)."""
    tmp = np.empty(e_f.shape[1])
    out = np.empty(4)
    out[0] = _mean_square(e_f, tmp)
    out[1] = _mean_square(e_w, tmp)
    out[2] = _mean_square(rates(e_f, Ts, scheme), tmp)
    out[3] = _mean_square(rates(e_w, Ts, scheme), tmp)
    return out


@compiled
def _trapezoid_abs(y, tmp):
    """``scipy.integrate.trapezoid(np.abs(y))`` (unit step)."""
    n = y.size
    for j in range(n - 1):
        tmp[j] = (abs(y[j + 1]) + abs(y[j])) / 2.0
    return pairwise_sum(tmp, 0, n - 1)


@compiled
def integral_ratio(simulated, target):
    """∫|simulated|/∫|target| (trapezoid rule), 0 when ∫|target| = 0 (``scale_factors.integral_ratio``)."""
    tmp = np.empty(target.size)
    den = _trapezoid_abs(target, tmp)
    return _trapezoid_abs(simulated, tmp) / den if den > 0 else 0.0


@compiled
def pose_extremes(ee_pose, alpha):
    """(min, max) per column of the EE pose (n, 6) and of α: the box coordinates' extremes."""
    n, c = ee_pose.shape
    lo = np.empty(c + 1)
    hi = np.empty(c + 1)
    for i in range(c):
        a = b = ee_pose[0, i]
        for k in range(1, n):
            v = ee_pose[k, i]
            if v < a:
                a = v
            if v > b:
                b = v
        lo[i], hi[i] = a, b
    lo[c], hi[c] = alpha.min(), alpha.max()
    return lo, hi


@compiled
def row_max_abs(x):
    """max|x| of each row of an (M, N) array."""
    out = np.empty(x.shape[0])
    for m in range(x.shape[0]):
        out[m] = max_abs(x[m])
    return out
