"""Nonlinear (cubic Hermite) input scaling of OpT / OpTNon (thesis A.3, eq. A.5-A.7, Fig. 4.8).

b = c3·a³ + c2·a² + c1·a + c0 on the input magnitude a ∈ [0, a_max], with
c0 = 0, c1 = s0, c2 = (3 b_max − 2 s0 a_max − s1 a_max)/a_max², c3 = (s0 a_max − 2 b_max + s1 a_max)/a_max³
(slopes s0 at a = 0 and s1 at a = a_max, b(a_max) = b_max).

Decisions where A.3 is silent (documented, overridable by the arguments): the curve acts on the
magnitude and keeps the sign (odd extension, b(−a) = −b(a)); beyond a_max it continues as the
straight line of slope s1 through (a_max, b_max), so the map stays C¹.  With s0 = s1 = 1 and
b_max = a_max it is the identity.
"""

from __future__ import annotations

import numpy as np

from mcas.errors import McatuneError

ASSUMPTIONS = ("nonlinear scale (A.3): odd extension b(-a) = -b(a); beyond a_max linear with slope s1",)


def hermite_coefficients(s0: float, s1: float, a_max: float,
                         b_max: float) -> tuple[float, float, float, float]:
    """(c0, c1, c2, c3) of eq. A.6-A.7."""
    if not (np.isfinite(a_max) and a_max > 0):
        raise McatuneError(f"nonlinear scale: a_max must be > 0, got {a_max!r}")
    for name, v in (("s0", s0), ("s1", s1), ("b_max", b_max)):
        if not np.isfinite(v) or v < 0:
            raise McatuneError(f"nonlinear scale: {name} must be finite and ≥ 0, got {v!r}")
    c2 = (3.0 * b_max - 2.0 * s0 * a_max - s1 * a_max) / a_max**2
    c3 = (s0 * a_max - 2.0 * b_max + s1 * a_max) / a_max**3
    return 0.0, float(s0), float(c2), float(c3)


def nonlinear_scale(a: np.ndarray | float, s0: float, s1: float, a_max: float, b_max: float) -> np.ndarray:
    """Scaled input b(a) (eq. A.5), elementwise."""
    c0, c1, c2, c3 = hermite_coefficients(s0, s1, a_max, b_max)
    a = np.asarray(a, dtype=float)
    m = np.abs(a)
    inside = np.minimum(m, a_max)
    b = ((c3 * inside + c2) * inside + c1) * inside + c0
    b = b + s1 * np.maximum(m - a_max, 0.0)
    return np.sign(a) * b
