"""Continuous washout filters and their discrete realisation (thesis eq. 4.1-4.3, 4.6, 4.12).

The continuous filters are python-control ``TransferFunction`` objects (poles, DC
gains and Bode plots come for free).  They are discretised with the bilinear
(Tustin) transform, ``scipy.signal.cont2discrete(method="bilinear")``: it maps
the stable left half plane into the unit disc and keeps the DC gain exactly
(HP: 0, LP: 1), which the tests check.  The method is a field of
``DiscreteFilter`` so it can be overridden.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

DISCRETISATION = "bilinear"
"""Default discretisation of continuous filters (Tustin), documented assumption."""


Polys = tuple[np.ndarray, np.ndarray]
"""(numerator, denominator) coefficients in descending powers of s."""


def highpass_2nd_polys(omega_n: float, zeta: float) -> Polys:
    """HPω(s) = s² / (s² + 2ζω_n s + ω_n²)  (eq. 4.2, 4.12)."""
    return np.array([1.0, 0.0, 0.0]), np.array([1.0, 2.0 * zeta * omega_n, omega_n**2])


def highpass_3rd_polys(omega_n: float, zeta: float, omega_b: float) -> Polys:
    """HPa(s) = s²/(s² + 2ζω_n s + ω_n²) · s/(s + ω_b)  (eq. 4.1, 4.6).

    The product written out, s³ / (s³ + (2ζω_n + ω_b)s² + (ω_n² + 2ζω_n·ω_b)s + ω_n²·ω_b): the
    coefficients of ``np.polymul`` bit for bit (each a sum of at most two products), in 1/50 the time.
    """
    c1, c0 = 2.0 * zeta * omega_n, omega_n**2
    return np.array([1.0, 0.0, 0.0, 0.0]), np.array([1.0, c1 + omega_b, c1 * omega_b + c0, c0 * omega_b])


def lowpass_2nd_polys(omega_n: float, zeta: float) -> Polys:
    """LP(s) = ω_n² / (s² + 2ζω_n s + ω_n²)  (eq. 4.3)."""
    return np.array([omega_n**2]), np.array([1.0, 2.0 * zeta * omega_n, omega_n**2])


def highpass_2nd(omega_n: float, zeta: float) -> control.TransferFunction:
    """HPω(s) (eq. 4.2, 4.12) as a python-control transfer function."""
    import control

    return control.tf(*highpass_2nd_polys(omega_n, zeta))


def highpass_3rd(omega_n: float, zeta: float, omega_b: float) -> control.TransferFunction:
    """HPa(s) (eq. 4.1, 4.6) as a python-control transfer function."""
    import control

    return control.tf(*highpass_3rd_polys(omega_n, zeta, omega_b))


def lowpass_2nd(omega_n: float, zeta: float) -> control.TransferFunction:
    """LP(s) (eq. 4.3) as a python-control transfer function."""
    import control

    return control.tf(*lowpass_2nd_polys(omega_n, zeta))


def bilinear_polys(num: np.ndarray, den: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Tustin transform of b(s)/a(s): s = (2/Ts)(z − 1)/(z + 1), both sides times (z + 1)^D.

    Returns (b, a) in powers of z⁻¹ with a[0] = 1 and b padded to the length of a.  The same
    coefficients as ``scipy.signal.bilinear`` (to rounding), in a few µs instead of ~1 ms: MCAs
    design their filters on every evaluation (Python floats: a filter has at most 5 coefficients).
    """
    num, den = _leading_zeros_trimmed(num), _leading_zeros_trimmed(den)
    D = max(len(num), len(den)) - 1
    basis = _tustin_basis(D, float(Ts))

    def substitute(p: list[float]) -> list[float]:
        out = [0.0] * (D + 1)
        for i, coef in enumerate(p):
            row = basis[len(p) - 1 - i]
            for j in range(D + 1):
                out[j] += coef * row[j]
        return out

    b, a = substitute(num), substitute(den)
    a0 = a[0]
    return np.array([v / a0 for v in b]), np.array([v / a0 for v in a])


def _leading_zeros_trimmed(p: np.ndarray) -> list[float]:
    """The coefficients as floats without leading zeros (``np.trim_zeros(p, "f")``)."""
    values = np.asarray(p, dtype=float).ravel().tolist()
    first = next((i for i, v in enumerate(values) if v != 0.0), len(values))
    return values[first:]


@lru_cache(maxsize=64)
def _tustin_basis(D: int, Ts: float) -> tuple[tuple[float, ...], ...]:
    """(2/Ts)^k (z − 1)^k (z + 1)^(D−k), k = 0..D, descending powers of z."""
    out = []
    for k in range(D + 1):
        p = np.array([1.0])
        for _ in range(k):
            p = np.polymul(p, [1.0, -1.0])
        for _ in range(D - k):
            p = np.polymul(p, [1.0, 1.0])
        out.append(tuple(((2.0 / Ts) ** k * p).tolist()))
    return tuple(out)


def complementary(tf: control.TransferFunction) -> control.TransferFunction:
    """1 − H(s), e.g. CLG's LPa = 1 − HPa (eq. 4.10)."""
    import control

    return control.minreal(1 - tf, verbose=False)


@dataclass(frozen=True)
class DiscreteFilter:
    """A SISO discrete filter b(z)/a(z), run on arrays or one sample at a time.

    ``run`` uses ``scipy.signal.lfilter`` (direct form II transposed); ``stepper``
    gives the identical recursion sample by sample, so ``run`` and ``step`` agree
    to rounding (≪ 1e-12).
    """

    b: tuple[float, ...]
    a: tuple[float, ...]
    Ts: float
    method: str = DISCRETISATION

    @classmethod
    def from_tf(cls, tf: control.TransferFunction, Ts: float,
                method: str = DISCRETISATION) -> DiscreteFilter:
        num = np.asarray(tf.num[0][0], dtype=float)
        den = np.asarray(tf.den[0][0], dtype=float)
        bd, ad, _ = signal.cont2discrete((num, den), Ts, method=method)
        bd = np.atleast_1d(np.squeeze(bd))
        order = len(ad) - 1
        bd = np.concatenate((np.zeros(order + 1 - len(bd)), bd))
        return cls(b=tuple(float(v) for v in bd / ad[0]), a=tuple(float(v) for v in ad / ad[0]),
                   Ts=Ts, method=method)

    @classmethod
    def bilinear(cls, tf: control.TransferFunction, Ts: float) -> DiscreteFilter:
        """Tustin discretisation directly on the polynomials (``bilinear_polys``).

        Same coefficients as ``from_tf(tf, Ts)`` (method "bilinear") to ~1e-15, about a hundred
        times faster than ``cont2discrete``; for MCAs that design their filters on every run.
        """
        return cls.from_polys(tf.num[0][0], tf.den[0][0], Ts)

    @classmethod
    def from_polys(cls, num: np.ndarray, den: np.ndarray, Ts: float) -> DiscreteFilter:
        """Tustin discretisation of b(s)/a(s) given as coefficient arrays (no python-control object)."""
        bd, ad = bilinear_polys(num, den, Ts)
        return cls(b=tuple(bd.tolist()), a=tuple(ad.tolist()), Ts=Ts, method="bilinear")

    @property
    def dc_gain(self) -> float:
        return float(np.sum(self.b) / np.sum(self.a))

    def run(self, u: np.ndarray) -> np.ndarray:
        """Filter a whole signal from zero initial state."""
        return signal.lfilter(self.b, self.a, u)

    def stepper(self) -> FilterState:
        return FilterState(self)


class FilterState:
    """Sample-by-sample direct form II transposed, the recursion of ``lfilter``."""

    def __init__(self, flt: DiscreteFilter):
        self._b = flt.b
        self._a = flt.a
        self._z = [0.0] * (len(flt.a) - 1)

    def reset(self) -> None:
        self._z = [0.0] * len(self._z)

    def step(self, x: float) -> float:
        b, a, z = self._b, self._a, self._z
        y = b[0] * x + (z[0] if z else 0.0)
        n = len(z)
        for i in range(n - 1):
            z[i] = b[i + 1] * x + z[i + 1] - a[i + 1] * y
        if n:
            z[n - 1] = b[n] * x - a[n] * y
        return y
