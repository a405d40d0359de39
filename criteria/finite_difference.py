"""Finite-difference time derivatives used by the criteria (eq. 5.8, 5.10, 5.12, Pouliot λ2).

The thesis gives no discretisation of the rates of change in the objective measures; the
scheme is a named criteria-profile entry (``CriteriaProfile.derivative_scheme``):

- ``central2``: ``numpy.gradient`` with 2nd-order central differences inside and 2nd-order
  one-sided differences at both ends (``edge_order=2``) — the default;
- ``central2-edge1``: the same with 1st-order one-sided ends (``edge_order=1``);
- ``backward1``: first-order backward difference (x_j − x_{j−1})/Ts, the first sample
  repeating the second (a causal, online-style rate).
"""

from __future__ import annotations

import numpy as np

from mcas.errors import FieldError, names

DERIVATIVE_SCHEMES = ("central2", "central2-edge1", "backward1")


def time_derivative(x: np.ndarray, Ts: float, scheme: str = "central2") -> np.ndarray:
    """Derivative of ``x`` along its last axis (time) on a uniform grid of step ``Ts``."""
    x = np.asarray(x, dtype=float)
    if scheme == "central2":
        return np.gradient(x, Ts, axis=-1, edge_order=2)
    if scheme == "central2-edge1":
        return np.gradient(x, Ts, axis=-1, edge_order=1)
    if scheme == "backward1":
        d = np.diff(x, axis=-1) / Ts
        return np.concatenate((d[..., :1], d), axis=-1)
    raise FieldError("derivative_scheme", f"unknown scheme {scheme!r}; "
                     f"expected one of {names(DERIVATIVE_SCHEMES)}")
