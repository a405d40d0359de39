"""Linear MPC as a parametric QP: condensed prediction, online DAQP solve, explicit form (thesis 4.6).

A discrete model x_{i+1} = A x_i + B u_i over a prediction horizon N with a control horizon
N_c ≤ N (move blocking: u_i = u_{N_c−1} for i ≥ N_c) is *condensed*: with the stacked free
inputs U = [u_0 … u_{N_c−1}] and the parameter θ = [x_0, extra…] (reference, previous input…)
every predicted signal is affine in (U, θ).  Quadratic costs of such signals and two-sided
linear constraints on them give one parametric QP (the common form of eq. 4.76-4.77 and
4.86-4.88)

    min_U ½ Uᵀ H U + (F θ)ᵀ U     s.t.   lo − L θ ≤ A U ≤ hi − L θ,

whose Hessian H and constraint matrix A are constant: they are set up (and H factored) once;
each control step only updates the linear term F θ and the bounds.

* ``OnlineQP`` solves it per step with DAQP (dual active-set, dense; warm-started from the
  previous active set; chosen by measurement, see ``benchmarks/predictive.py``).  When the
  unconstrained minimiser U₀ = −H⁻¹Fθ lies strictly inside every bound (by ``INTERIOR_MARGIN``)
  it is the QP's unique solution and is returned without calling DAQP (a compiled check,
  ``interior_solution``: most steps of a ride, and 1e-15 from DAQP's answer there).  Likewise
  when the active set of the last DAQP solve still satisfies the KKT conditions by that margin
  (multipliers of the right sign, every other row strictly inside): its equality-constrained
  minimiser is the solution DAQP, warm-started from that set, would return (``held_active_set``).
* ``ExplicitQP`` is the exact piecewise-affine solution U*(θ) = K_r θ + k_r on critical regions
  E_r θ ≤ f_r, built offline by ppopt's combinatorial multiparametric QP algorithm, evaluated
  by point location (all region inequalities in one matrix product).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mcas.errors import McatuneError
from mcas.kernels import mpc as kernel
from mcas.kernels.mpc import interior_solution

QP_TOL = 1e-9
INTERIOR_MARGIN = 1e-6
"""Slack (in the constraint's units) by which U₀ must clear every bound to skip the QP solve."""


def oversampling(T_mpc: float, Ts: float, where: str, error: type[McatuneError] = McatuneError) -> int:
    """Track samples per MPC step, T_mpc / Ts, which must be a whole number ≥ 1 (thesis 4.6: the
    MPC runs at its own rate T_mpc, the input is held in between).  The error names the two
    nearest admissible T_mpc, so a 100 Hz ride gets a usable hint."""
    ratio = T_mpc / Ts
    if ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) < 1e-6:
        return int(round(ratio))
    below, above = max(1, math.floor(ratio)) * Ts, max(1, math.ceil(ratio)) * Ts
    nearest = f"{below:.6g} s or {above:.6g} s" if below != above else f"{above:.6g} s"
    raise error(f"{where}: {T_mpc} s must be an integer multiple of the track sample time {Ts:.6g} s; "
                f"the nearest are {nearest}, or resample the track")
"""Primal feasibility tolerance of the online QP (DAQP ``primal_tol``)."""


class QPInfeasibleError(RuntimeError):
    """The MPC QP has no solution for this state; the message names the step."""


@dataclass(frozen=True, eq=False)
class Prediction:
    """Condensed predictions x_i = Xu[i] U + Xt[i] θ, u_i = Uu[i] U (i = 0..N; u up to N−1).

    θ starts with the state x_0 (``n`` entries); ``n_extra`` further entries (reference,
    previous input, …) enter only through the signals built with ``signal``.
    """

    A: np.ndarray
    B: np.ndarray
    N: int
    Nc: int
    n_extra: int
    Xu: np.ndarray
    Xt: np.ndarray
    Uu: np.ndarray

    @classmethod
    def build(cls, A: np.ndarray, B: np.ndarray, N: int, Nc: int, n_extra: int = 0) -> Prediction:
        A, B = np.asarray(A, float), np.asarray(B, float)
        n = B.shape[0]
        if not (isinstance(N, int) and N >= 1):
            raise McatuneError(f"horizon N must be an integer ≥ 1, got {N!r}", field="Prediction")
        if not (isinstance(Nc, int) and 1 <= Nc <= N):
            raise McatuneError(f"control horizon Nc must be an integer in [1, N={N}], got {Nc!r}",
                               field="Prediction")
        Xu, Xt, Uu = kernel.condense(np.ascontiguousarray(A), np.ascontiguousarray(B), N, Nc, n + n_extra)
        return cls(A=A, B=B, N=N, Nc=Nc, n_extra=n_extra, Xu=Xu, Xt=Xt, Uu=Uu)

    @property
    def n_theta(self) -> int:
        return self.Xt.shape[2]

    @property
    def n_U(self) -> int:
        return self.Xu.shape[2]

    def signal(self, steps: Sequence[int], Cx: np.ndarray | None = None, Du: np.ndarray | None = None,
               Et: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Stacked s_i = Cx x_i + Du u_i + Et θ over ``steps``: (M, L) with s = M U + L θ."""
        idx = list(steps)
        if idx and (min(idx) < 0 or max(idx) > self.N):
            raise ValueError(f"Prediction.signal: steps must lie in 0..N={self.N}, "
                             f"got {min(idx)}..{max(idx)}")
        if Du is not None and idx and max(idx) >= self.N:
            raise ValueError(f"Prediction.signal: no input u_{max(idx)} beyond the horizon N={self.N}")
        rows = next(a.shape[0] for a in (Cx, Du, Et) if a is not None)

        def term(a):    # an absent term: a matrix with no columns
            return np.zeros((rows, 0)) if a is None else np.ascontiguousarray(a, dtype=float)

        M, L = kernel.stacked_signal(self.Xu, self.Xt, self.Uu, np.array(idx, dtype=np.int64),
                                     term(Cx), term(Du), term(Et))
        return M.reshape(-1, self.n_U), L.reshape(-1, self.n_theta)

    def input_increments(self, prev_slice: slice) -> tuple[np.ndarray, np.ndarray]:
        """Δu_i = u_i − u_{i−1} for i = 0..Nc−1, u_{−1} the θ entries at ``prev_slice``."""
        m, nU = self.B.shape[1], self.n_U
        M = np.eye(nU) - np.eye(nU, k=-m)
        L = np.zeros((nU, self.n_theta))
        L[:m, prev_slice] = -np.eye(m)
        return M, L


@dataclass(frozen=True, eq=False)
class ParametricQP:
    """min ½UᵀHU + (Fθ)ᵀU  s.t.  lo − Lθ ≤ A U ≤ hi − Lθ (constant H, A)."""

    H: np.ndarray
    F: np.ndarray
    A: np.ndarray
    L: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def from_terms(cls, costs: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]],
                   constraints: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
                   ) -> ParametricQP:
        """Σ (M U + Lθ)ᵀ diag(w) (M U + Lθ) and lo ≤ M U + Lθ ≤ hi for each listed term."""
        nU = costs[0][0].shape[1]
        nth = costs[0][1].shape[1]
        H = np.zeros((nU, nU))
        F = np.zeros((nU, nth))
        for M, L, w in costs:
            W = np.empty(M.shape[0])
            W[:] = w
            kernel.add_gram(np.ascontiguousarray(M, float), np.ascontiguousarray(L, float), W, H, F)
        H = 0.5 * (H + H.T)
        rows = sum(c[0].shape[0] for c in constraints)
        A, L, lo, hi = np.empty((rows, nU)), np.empty((rows, nth)), np.empty(rows), np.empty(rows)
        r = 0
        for M, Lc, lo_c, hi_c in constraints:
            r, r0 = r + M.shape[0], r
            A[r0:r], L[r0:r], lo[r0:r], hi[r0:r] = M, Lc, lo_c, hi_c
        return cls(H=H, F=F, A=A, L=L, lo=lo, hi=hi)

    @property
    def n_U(self) -> int:
        return self.H.shape[0]

    def bounds(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shift = self.L @ theta
        return self.lo - shift, self.hi - shift

    def violation(self, U: np.ndarray, theta: np.ndarray) -> float:
        """Largest constraint violation of U at θ (0 when feasible)."""
        lo, hi = self.bounds(theta)
        AU = self.A @ U
        return float(max(0.0, np.max(lo - AU, initial=0.0), np.max(AU - hi, initial=0.0)))


class OnlineQP:
    """The parametric QP solved per step by DAQP: H factored once, f and bounds updated, warm start."""

    def __init__(self, qp: ParametricQP, primal_tol: float = QP_TOL):
        import daqp

        self.qp = qp
        self._model = daqp.Model()
        # DAQP wants finite bounds: ±1e30 stands for "unbounded".
        self._lo0 = np.where(np.isfinite(qp.lo), qp.lo, -1e30)
        self._hi0 = np.where(np.isfinite(qp.hi), qp.hi, 1e30)
        self._model.settings = {"primal_tol": primal_tol}
        flag, _ = self._model.setup(qp.H, np.zeros(qp.n_U), qp.A, np.ascontiguousarray(self._hi0),
                                    np.ascontiguousarray(self._lo0), np.zeros(qp.A.shape[0], dtype=np.intc))
        if flag < 0:
            raise ValueError(f"OnlineQP: DAQP setup failed (exit flag {flag}); is H positive definite?")
        self.iterations = 0
        rows, nU = qp.A.shape
        self._A, self._Hinv = np.ascontiguousarray(qp.A, float), np.linalg.inv(qp.H)
        self._K0 = np.ascontiguousarray(-np.linalg.solve(qp.H, qp.F))
        self._GT = np.ascontiguousarray((qp.A @ self._K0 + qp.L).T)
        self._FT, self._LT = np.ascontiguousarray(qp.F.T, float), np.ascontiguousarray(qp.L.T, float)
        self._U0, self._rows, self._d = np.empty(nU), np.empty(rows), np.empty(nU)     # scratch
        self._f, self._blower, self._bupper = np.empty(nU), np.empty(rows), np.empty(rows)
        index = np.int64
        self._law = (np.zeros(1, index), np.zeros(nU, index), np.zeros(rows, index), np.zeros((nU, nU)),
                     np.zeros((nU, nU)), np.zeros((nU, rows)))

    def reset(self) -> None:
        self._model.update(sense=np.zeros(self.qp.A.shape[0], dtype=np.intc))
        self._law[0][0] = 0

    def solve(self, theta: np.ndarray) -> np.ndarray:
        theta = np.ascontiguousarray(theta, dtype=float)
        if (interior_solution(self._K0, self._GT, self._lo0, self._hi0, theta, INTERIOR_MARGIN, self._U0,
                              self._rows)
                or kernel.held_active_set(self._law[0][0], *self._law[1:], self._lo0, self._hi0, self._rows,
                                          INTERIOR_MARGIN, self._U0, self._d)):
            return self._U0.copy()
        return self.solve_qp(theta)

    @property
    def interior_data(self) -> tuple[np.ndarray, ...]:
        """(K0, Gᵀ, lo, hi) of the interior check (G = A·K0 + L), for compiled loops that run it."""
        return self._K0, self._GT, self._lo0, self._hi0

    @property
    def held_law(self) -> tuple[np.ndarray, ...]:
        """(|S| as a 1-array, S, mask, W⁻¹, Z, Pᵀ) of the last QP's active set (``held_active_set``)."""
        return self._law

    @property
    def qp_buffers(self) -> tuple[np.ndarray, ...]:
        """(Fᵀ, Lᵀ, f, blower, bupper): a compiled loop puts the QP's data at θ into the last three
        (``mcas.kernels.mpc.qp_vectors``) and calls ``solve_loaded``."""
        return self._FT, self._LT, self._f, self._blower, self._bupper

    def solve_qp(self, theta: np.ndarray) -> np.ndarray:
        """The QP solved by DAQP (warm-started), without the interior and held-active-set shortcuts."""
        kernel.qp_vectors(self._FT, self._LT, self._lo0, self._hi0, theta, self._f, self._blower,
                          self._bupper)
        return self.solve_loaded(theta)

    def solve_loaded(self, theta: np.ndarray) -> np.ndarray:
        """The QP at θ whose data are already in ``qp_buffers``, solved by DAQP (warm-started)."""
        self._model.update(f=self._f, bupper=self._bupper, blower=self._blower)
        U, _, flag, info = self._model.solve()
        if flag < 1:
            raise QPInfeasibleError(f"MPC QP not solved (DAQP exit flag {flag}) at θ = {np.round(theta, 6)}")
        self.iterations += info["iterations"]
        self._law[0][0] = kernel.active_law(self._Hinv, self._A, info["lam"], *self._law[1:])
        return U


def _row_range(qp: ParametricQP, theta_lo: np.ndarray, theta_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interval bounds of A U + L θ over the θ box and the box rows of the QP that bound U alone."""
    ubox_lo = np.full(qp.n_U, -np.inf)
    ubox_hi = np.full(qp.n_U, np.inf)
    for i in np.flatnonzero((np.count_nonzero(qp.A, axis=1) == 1) & ~np.any(qp.L, axis=1)):
        j = int(np.flatnonzero(qp.A[i])[0])
        a = qp.A[i, j]
        lo, hi = sorted((qp.lo[i] / a, qp.hi[i] / a))
        ubox_lo[j], ubox_hi[j] = max(ubox_lo[j], lo), min(ubox_hi[j], hi)
    with np.errstate(invalid="ignore"):
        def span(M, lo, hi):
            return (np.nansum(np.where(M > 0, M * hi, M * lo), axis=1),
                    np.nansum(np.where(M > 0, M * lo, M * hi), axis=1))
        uh, ul = span(qp.A, ubox_lo, ubox_hi)
        th, tl = span(qp.L, theta_lo, theta_hi)
    return uh + th, ul + tl


@dataclass(frozen=True, eq=False)
class ExplicitQP:
    """Piecewise-affine U*(θ) = K_r θ + k_r on regions E_r θ ≤ f_r (exact mpQP solution)."""

    K: np.ndarray          # (regions, nU, nθ)
    k: np.ndarray          # (regions, nU)
    E: np.ndarray          # (rows, nθ) all region inequalities stacked
    f: np.ndarray          # (rows,)
    starts: np.ndarray     # (regions,) first row of each region in E, f (rows grouped by region)
    theta_lo: np.ndarray
    theta_hi: np.ndarray
    build_time_s: float
    algorithm: str

    @property
    def n_regions(self) -> int:
        return self.K.shape[0]

    @classmethod
    def build(cls, qp: ParametricQP, theta_lo: np.ndarray, theta_hi: np.ndarray,
              algorithm: str = "combinatorial") -> ExplicitQP:
        """Solve the mpQP over the box θ_lo ≤ θ ≤ θ_hi with ppopt (``algorithm`` one of its names)."""
        import cvxopt  # noqa: F401  (ppopt picks its LP solver among the imported modules: GLPK)
        import daqp  # noqa: F401
        from ppopt.mp_solvers.solve_mpqp import mpqp_algorithm, solve_mpqp
        from ppopt.mpqp_program import MPQP_Program
        from ppopt.solver import Solver

        theta_lo, theta_hi = np.asarray(theta_lo, float), np.asarray(theta_hi, float)
        nth = qp.F.shape[1]
        if theta_lo.shape != (nth,) or theta_hi.shape != (nth,) or not np.all(theta_hi > theta_lo):
            raise ValueError(f"ExplicitQP: theta_lo/theta_hi must be ({nth},) with theta_hi > theta_lo")
        # Rows that cannot reach their bound for any θ in the box and any U inside the
        # simple input bounds (interval arithmetic) are dropped: they never become active.
        reach_hi, reach_lo = _row_range(qp, theta_lo, theta_hi)
        up = np.isfinite(qp.hi) & (reach_hi >= qp.hi)
        dn = np.isfinite(qp.lo) & (reach_lo <= qp.lo)
        A = np.vstack((qp.A[up], -qp.A[dn]))
        b = np.concatenate((qp.hi[up], -qp.lo[dn]))
        Fm = np.vstack((-qp.L[up], qp.L[dn]))
        A_t = np.vstack((np.eye(nth), -np.eye(nth)))
        b_t = np.concatenate((theta_hi, -theta_lo))
        start = time.perf_counter()
        prog = MPQP_Program(A, b.reshape(-1, 1), np.zeros((qp.n_U, 1)), qp.F, qp.H, A_t, b_t.reshape(-1, 1),
                            Fm, solver=Solver({"lp": "glpk", "qp": "daqp"}))
        sol = solve_mpqp(prog, getattr(mpqp_algorithm, algorithm))
        elapsed = time.perf_counter() - start
        regions = sol.critical_regions
        if not regions:
            raise QPInfeasibleError("ExplicitQP: the mpQP has no feasible critical region in the θ box")
        K = np.stack([np.asarray(r.A, float) for r in regions])
        k = np.stack([np.asarray(r.b, float).ravel() for r in regions])
        E = np.vstack([np.asarray(r.E, float) for r in regions])
        f = np.concatenate([np.asarray(r.f, float).ravel() for r in regions])
        sizes = np.array([np.asarray(r.f).size for r in regions])
        starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        return cls(K=K, k=k, E=E, f=f, starts=starts, theta_lo=theta_lo, theta_hi=theta_hi,
                   build_time_s=elapsed, algorithm=algorithm)

    def locate(self, theta: np.ndarray, tol: float = 1e-7) -> int:
        """Index of the region containing θ: the one with the smallest worst-row violation."""
        slack = self.E @ theta - self.f
        worst = np.maximum.reduceat(slack, self.starts)
        r = int(np.argmin(worst))
        if worst[r] > tol:
            raise QPInfeasibleError(f"ExplicitQP: θ = {np.round(theta, 6)} lies in no critical region "
                                    f"(closest misses by {worst[r]:.3g}): outside the θ box, or infeasible")
        return r

    def solve(self, theta: np.ndarray) -> np.ndarray:
        r = self.locate(theta)
        return self.K[r] @ theta + self.k[r]
