"""Discrete state-space systems run fast over whole tracks and sample by sample.

``DiscreteStateSpace.from_continuous`` discretises a python-control ``StateSpace`` (default:
bilinear/Tustin, as ``mcas.blocks.filters``: the stable left half plane maps into the unit disc and
the DC gain is kept exactly; ``tustin`` is ``scipy.signal.cont2discrete``'s formula on one LU
factorisation; other methods go to ``cont2discrete``).

``run`` evaluates the recursion x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k from x_0 = 0 as a
compiled loop (numba, ``_simulate``) in the real state coordinates; ``stepper`` runs the same
recursion one sample at a time; both agree to rounding.  (Measured against the alternative of
vectorising it with scipy — complex Schur form, one first-order ``lfilter`` per state and N×n
``einsum`` products — the compiled loop is ~10× faster on the 8–12-state OpS/OpRN/OpT/OpTYM
systems: ``benchmarks/state_space_run.py``.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import signal
from scipy.linalg.lapack import dgetrf, dgetrs

from mcas.kernels import compiled

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

DISCRETISATION = "bilinear"
"""Default discretisation of continuous state-space systems (Tustin), documented assumption."""


def tustin(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, Ts: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bilinear (Tustin) discretisation, ``cont2discrete(method="bilinear")``'s formula.

    With M = I − (Ts/2)A: A_d = M⁻¹(I + (Ts/2)A), B_d = M⁻¹Ts·B, C_d = C M⁻¹, D_d = D + ½ C B_d;
    one LU factorisation of M serves all three solves (scipy factorises M and Mᵀ separately; the
    two agree to rounding, tested).  ValueError for a singular M.
    """
    n = A.shape[0]
    M = np.eye(n) - 0.5 * Ts * A
    lu, piv, info = dgetrf(M)
    if info != 0:
        raise ValueError(f"tustin: I - (Ts/2)A is singular (an eigenvalue of A at 2/Ts = {2 / Ts:g})")
    Ad = dgetrs(lu, piv, np.eye(n) + 0.5 * Ts * A)[0]
    Bd = dgetrs(lu, piv, Ts * B)[0]
    Cd = dgetrs(lu, piv, C.T, trans=1)[0].T
    return Ad, Bd, Cd, D + 0.5 * np.dot(C, Bd)


@dataclass(frozen=True, eq=False)
class DiscreteStateSpace:
    """x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k with sample time Ts."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Ts: float
    method: str = DISCRETISATION

    @classmethod
    def from_continuous(cls, sys: control.StateSpace, Ts: float,
                        method: str = DISCRETISATION) -> DiscreteStateSpace:
        """``sys``: a python-control StateSpace or anything with its A, B, C, D (``StateMatrices``)."""
        if not (np.isfinite(Ts) and Ts > 0):
            raise ValueError(f"DiscreteStateSpace: Ts must be > 0, got {Ts!r}")
        mats = tuple(np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
        if method in ("bilinear", "tustin"):
            Ad, Bd, Cd, Dd = tustin(*mats, Ts)
        else:
            Ad, Bd, Cd, Dd, _ = signal.cont2discrete(mats, Ts, method=method)
        return cls(A=Ad, B=Bd, C=Cd, D=Dd, Ts=float(Ts), method=method)

    @property
    def dc_gain(self) -> np.ndarray:
        """Steady-state gain C (I − A)⁻¹ B + D."""
        n = self.A.shape[0]
        return self.C @ np.linalg.solve(np.eye(n) - self.A, self.B) + self.D

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def run(self, u: np.ndarray, return_states: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Outputs (N×p) for inputs ``u`` (N×m) from zero state; optionally the states (N×n), x_k."""
        u = np.asarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != self.B.shape[1]:
            raise ValueError(f"DiscreteStateSpace.run: u must have shape (N, {self.B.shape[1]}), "
                             f"got {u.shape}")
        f = np.ascontiguousarray
        y, x = _simulate(f(self.A, dtype=float), f(self.B, dtype=float), f(self.C, dtype=float),
                         f(self.D, dtype=float), f(u))
        return (y, x) if return_states else y

    def stepper(self) -> StateSpaceState:
        return StateSpaceState(self)


@compiled
def _simulate(A, B, C, D, u):
    """y_k = C x_k + D u_k, x_{k+1} = A x_k + B u_k from x_0 = 0: outputs (N, p) and states x_k (N, n).

    Each row summed term by term in index order (x first, then u); written on indices, not on
    per-sample row views (a view per sample was ~40 ns of every sample).  The two row sums stay
    inline: a shared row helper measured 20 % slower on the OpS family (``simulate.py --against``)."""
    N, m = u.shape
    n, p = A.shape[0], C.shape[0]
    xs = np.empty((N, n))
    y = np.empty((N, p))
    x = np.zeros(n)
    x_new = np.empty(n)
    for k in range(N):
        for r in range(p):
            acc = 0.0
            for c in range(n):
                acc += C[r, c] * x[c]
            for c in range(m):
                acc += D[r, c] * u[k, c]
            y[k, r] = acc
        for r in range(n):
            acc = 0.0
            for c in range(n):
                acc += A[r, c] * x[c]
            for c in range(m):
                acc += B[r, c] * u[k, c]
            x_new[r] = acc
        for r in range(n):
            xs[k, r] = x[r]
            x[r] = x_new[r]
    return y, xs


class StateSpaceState:
    """Sample-by-sample recursion of ``run``: y_k = C x_k + D u_k, x_{k+1} = A x_k + B u_k."""

    def __init__(self, sys: DiscreteStateSpace):
        self._A, self._B, self._C, self._D = sys.A, sys.B, sys.C, sys.D
        self._x = np.zeros(sys.A.shape[0])

    def reset(self) -> None:
        self._x = np.zeros_like(self._x)

    def step(self, u: np.ndarray) -> np.ndarray:
        y = self._C @ self._x + self._D @ u
        self._x = self._A @ self._x + self._B @ u
        return y
