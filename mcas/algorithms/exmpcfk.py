"""exMPCFK — explicit MPC motion cueing of Fang & Kemeny (2012) (thesis 4.6.2, eq. 4.81-4.88, Tab. B.10).

Plant without vestibular model, only the linear tilt coordination (eq. 4.81-4.82):
x = [S_y, v_Sy, φ_S, ω_Sx], u = [a_Sy, ω̇_Sx], y = [S_y, φ_S, f_Sy] with f_Sy = a_Sy + g·φ_S
(eq. 4.75).  Discrete model eq. 4.83-4.85 at the MPC sample time T_s (Tab. B.10: 0.125 s), the
reference y_ref appended as a constant state (Pekar & Havlena 2004), so the tracking error is
the third output C_d x + D_d u = g·φ + a − y_ref.  Each MPC step minimises eq. 4.88

    x_Nᵀ Q_N x_N + Σ_{i<N} u_iᵀ R u_i + x_iᵀ Q_x x_i + y_iᵀ Q_y y_i

subject to the box constraints eq. 4.87 on x_1..x_N and u_0..u_{N−1} and the braking law
eq. 4.86 on every predicted (x_i, u_i), read (the printed |·| between S_min and S_max is
garbled) as  S_min ≤ S_y + c_v t_1 v + ½ c_u t_1² a ≤ S_max  and the same for φ with
(ω, ω̇, t_2): the position reached after braking for t_1 must stay inside the box.

Default: the QP is solved online each MPC step (DAQP, constant Hessian, warm start).  With
``explicit = true`` the same QP is solved offline as a multiparametric QP over the parameter
θ = [x, y_ref] (``mcas.blocks.linear_mpc.ExplicitQP``, ppopt) and evaluated by point location:
the same control law, as Fang & Kemeny's MPT controller.

Sampling: the MPC runs every T_s (an integer multiple of the track's Ts); its input
u = [a_Sy, ω̇] is held (zero-order hold) over the T_s interval, the model of eq. 4.84 is exact
for a held input, so the track-grid samples are the exact model trajectory in between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput, param
from mcas.blocks.linear_mpc import (
    INTERIOR_MARGIN,
    ExplicitQP,
    OnlineQP,
    ParametricQP,
    Prediction,
    oversampling,
)
from mcas.errors import McatuneError
from mcas.kernels import mpc as kernel
from mcas.motion import G, MCAOutput, Target


class ExMPCFKParamError(McatuneError):
    """Bad exMPCFK parameter; the message names the field."""


@dataclass(frozen=True)
class ExMPCFKParams:
    """exMPCFK parameters (Tab. B.10 names).  Defaults = our tuned preset (MF ≥ 14 at k = 0.4)."""

    T_mpc: float = param(0.125, "s", (0.025, 0.5), "MPC sample time T_s (multiple of the track Ts; at most "
                         "2 s, an mcatune bound)", limits=(0.001, 2.0), tune=False)
    N: float = param(4.0, "-", (2.0, 12.0), "prediction horizon N (steps, integer)", limits=(1.0, 50.0),
                     integer=True)
    q_y1: float = param(1.92, "-", (1e-3, 1e3), "output weight on S_y", log=True)
    q_y2: float = param(1.0, "-", (1e-3, 1e3), "output weight on phi_S", log=True)
    q_y3: float = param(134.0, "-", (1e-2, 1e4), "output weight on the specific-force error f_Sy - y_ref",
                        log=True)
    r1: float = param(26.0, "-", (1e-3, 1e3), "input weight on a_Sy", log=True)
    r2: float = param(20.0, "-", (1e-3, 1e4), "input weight on omega_dot", log=True)
    q_x1: float = param(52.3, "-", (1e-3, 1e3), "state weight on S_y", log=True)
    q_x2: float = param(6.0, "-", (1e-3, 1e3), "state weight on v_Sy", log=True)
    q_x3: float = param(1.95, "-", (1e-3, 1e3), "state weight on phi_S", log=True)
    q_x4: float = param(17.9, "-", (1e-3, 1e3), "state weight on omega_Sx", log=True)
    q_N: float = param(3.7, "-", (0.0, 100.0), "terminal weight Q_N as a multiple of Q_x (not in the "
                       "thesis; mcatune default 1)")
    S_max: float = param(9.0, "m", (0.5, 9.5), "position limit |S_y| (default: inside the plant's "
                         "alpha limit pi*R = 9.51 m; thesis 10.86)")
    v_max: float = param(100.0, "m/s", (0.5, 100.0), "velocity limit |v_Sy|")
    a_max: float = param(14.0, "m/s^2", (0.5, 14.0), "acceleration limit |a_Sy|")
    phi_max: float = param(0.5, "rad", (0.05, 0.5), "tilt limit |phi_S|", limits=(0.0, math.pi / 2))
    omega_max: float = param(0.085, "rad/s", (0.01, 0.1047), "tilt-rate limit |omega_Sx|")
    omega_dot_max: float = param(0.19, "rad/s^2", (0.01, 0.2), "tilt-acceleration limit |omega_dot| "
                                 "(default 0.19 < the criterion 0.2; thesis 0.2)")
    c_u: float = param(0.45, "-", (0.05, 2.0), "braking law coefficient c_u (eq. 4.86)")
    c_v: float = param(1.0, "-", (0.1, 3.0), "braking law coefficient c_v (eq. 4.86)")
    t1: float = param(2.0, "s", (0.1, 10.0), "braking horizon t_1 of the translation (eq. 4.86)")
    t2: float = param(2.0, "s", (0.1, 10.0), "braking horizon t_2 of the tilt (eq. 4.86)")
    explicit: bool = False
    explicit_v_max: float = param(3.0, "m/s", (0.5, 100.0), "explicit form only: |v_Sy| range the offline "
                                  "partition covers (the v_max box of 100 m/s would only add regions)")
    ref_max: float = param(5.0, "m/s^2", (0.5, 14.0), "explicit form only: |y_ref| range the offline "
                           "partition covers")


def _integer(p: ExMPCFKParams, name: str) -> int:
    v = getattr(p, name)
    if not (abs(v - round(v)) < 1e-9 and round(v) >= 1):
        raise ExMPCFKParamError(f"must be a positive integer, got {v!r}", field=f"exMPCFK.{name}")
    return int(round(v))


def check_sample_time(p: ExMPCFKParams, Ts: float) -> int:
    """Track samples per MPC step; ExMPCFKParamError unless T_mpc is a whole number of them."""
    return oversampling(p.T_mpc, Ts, "exMPCFK.T_mpc", ExMPCFKParamError)


def input_weights(p: ExMPCFKParams) -> np.ndarray:
    """[r1, r2]; ExMPCFKParamError unless both are > 0 (the QP's Hessian must be positive definite)."""
    r = np.array([p.r1, p.r2])
    if min(r) <= 0:
        raise ExMPCFKParamError("exMPCFK.r1/r2: input weights must be > 0 (positive definite Hessian)")
    return r


def check(p: ExMPCFKParams, Ts: float) -> None:
    """ExMPCFKParamError unless ``run`` can start: whole-sample T_mpc, integer N, r1, r2 > 0."""
    check_sample_time(p, Ts)
    _integer(p, "N")
    input_weights(p)


def model(T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A_d, B_d, C_d, D_d) of eq. 4.84-4.85 (state [S_y, v, φ, ω, y_ref])."""
    A = np.array([[1, T, 0, 0, 0], [0, 1, 0, 0, 0], [0, 0, 1, T, 0], [0, 0, 0, 1, 0], [0, 0, 0, 0, 1]],
                 dtype=float)
    B = np.array([[0.5 * T * T, 0], [T, 0], [0, 0.5 * T * T], [0, T], [0, 0]], dtype=float)
    C = np.array([[1, 0, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, G, 0, -1]], dtype=float)
    D = np.array([[0, 0], [0, 0], [1, 0]], dtype=float)
    return A, B, C, D


def build_qp(p: ExMPCFKParams) -> ParametricQP:
    """The parametric QP of eq. 4.86-4.88 in θ = [S_y, v, φ, ω, y_ref] (constant Hessian)."""
    N = _integer(p, "N")
    A, B, C, D = model(p.T_mpc)
    pred = Prediction.build(A, B, N, N)
    qx = np.array([p.q_x1, p.q_x2, p.q_x3, p.q_x4, 0.0])
    qy = np.array([p.q_y1, p.q_y2, p.q_y3])
    r = input_weights(p)
    I5, I2 = np.eye(5), np.eye(2)
    steps = range(N)
    costs = [pred.signal(steps, Cx=I5) + (np.tile(qx, N),),
             pred.signal(steps, Cx=C, Du=D) + (np.tile(qy, N),),
             pred.signal(steps, Du=I2) + (np.tile(r, N),),
             pred.signal([N], Cx=I5) + (p.q_N * qx,)]
    xmax = np.array([p.S_max, p.v_max, p.phi_max, p.omega_max])
    umax = np.array([p.a_max, p.omega_dot_max])
    sel = np.eye(5)[:4]
    brake = np.array([[1, p.c_v * p.t1, 0, 0, 0], [0, 0, 1, p.c_v * p.t2, 0]], dtype=float)
    brake_u = np.diag([0.5 * p.c_u * p.t1 ** 2, 0.5 * p.c_u * p.t2 ** 2])
    bmax = np.array([p.S_max, p.phi_max])
    cons = [pred.signal(range(1, N + 1), Cx=sel) + (-np.tile(xmax, N), np.tile(xmax, N)),
            pred.signal(steps, Du=I2) + (-np.tile(umax, N), np.tile(umax, N)),
            pred.signal(steps, Cx=brake, Du=brake_u) + (-np.tile(bmax, N), np.tile(bmax, N))]
    return ParametricQP.from_terms(costs, cons)


@lru_cache(maxsize=16)
def explicit_controller(p: ExMPCFKParams) -> ExplicitQP:
    """The explicit law over the θ box |x| ≤ limits (|v| ≤ explicit_v_max), |y_ref| ≤ ref_max; cached."""
    hi = np.array([p.S_max, min(p.v_max, p.explicit_v_max), p.phi_max, p.omega_max, p.ref_max])
    return ExplicitQP.build(build_qp(p), -hi, hi)


def controller(p: ExMPCFKParams) -> OnlineQP | ExplicitQP:
    return explicit_controller(p) if p.explicit else OnlineQP(build_qp(p))


ASSUMPTIONS = (
    "exMPCFK: braking law eq. 4.86 read as S_min <= S + c_v t1 v + 0.5 c_u t1^2 a <= S_max (same for "
    "phi with omega, omega_dot, t2), imposed on every predicted step i = 0..N-1",
    "exMPCFK: terminal weight Q_N = q_N * Q_x (not given; default q_N = 1); y_ref held constant over the "
    "horizon (reference as a constant state, eq. 4.84)",
    "exMPCFK: the MPC input (a_Sy, omega_dot) is held (ZOH) over each T_mpc interval; the track-grid samples "
    "are the exact model trajectory in between",
    "exMPCFK: default |S_y| <= 9.0 m (inside the plant's alpha limit) and |omega_dot| <= 0.19 rad/s^2 "
    "(below the criterion threshold 0.2) instead of Tab. B.10's 10.86 m and 0.2 rad/s^2",
)


_SOLVER = {False: "the online QP (DAQP)", True: "the explicit law (point location)"}


def _fine(x: np.ndarray, u: np.ndarray, tau: np.ndarray | float):
    """Exact held-input trajectory (S, v, φ, ω) at time τ after the MPC sample with state x, input u."""
    S = x[0] + x[1] * tau + 0.5 * u[0] * tau * tau
    v = x[1] + u[0] * tau
    phi = x[2] + x[3] * tau + 0.5 * u[1] * tau * tau
    w = x[3] + u[1] * tau
    return S, v, phi, w


def run(target: Target, p: ExMPCFKParams) -> MCAOutput:
    """Whole track: one QP (or point location) per MPC step, exact held-input trajectory between."""
    Ts, f_y = target.Ts, target.f_y
    ratio = check_sample_time(p, Ts)
    ctrl = controller(p)
    A, B, _, _ = model(p.T_mpc)
    n = f_y.size
    J = -(-n // ratio)
    xs = np.zeros((J, 4))
    us = np.zeros((J, 2))
    x = np.zeros(5)
    if isinstance(ctrl, OnlineQP):
        u, theta = np.zeros(2), np.zeros(5)
        loop = (np.ascontiguousarray(A), np.ascontiguousarray(B), *ctrl.interior_data, INTERIOR_MARGIN,
                np.empty(ctrl.qp.n_U), *ctrl.held_law, *ctrl.qp_buffers, xs, us)
        f_ref = np.ascontiguousarray(f_y, dtype=float)
        j = kernel.segment(0, J, False, ratio, f_ref, x, u, theta, 4, False, *loop)
        while j < J:
            u[:] = ctrl.solve_loaded(theta)[:2]  # a bound is near: the QP (DAQP)
            j = kernel.segment(j, J, True, ratio, f_ref, x, u, theta, 4, False, *loop)
    else:
        for j in range(J):
            x[4] = f_y[j * ratio]
            u = ctrl.solve(x)[:2]
            xs[j], us[j] = x[:4], u
            x = A @ x + B @ u
    idx = np.arange(n)
    j, m = idx // ratio, idx % ratio
    S, v, phi, w = _fine(xs[j].T, us[j].T, m * Ts)
    return MCAOutput(t=target.t, a_Sy=us[j, 0], phi=phi, phi_dot=w, S_y=S, v_y=v,
                     internals={"omega_dot": us[j, 1], "mpc_step": (m == 0).astype(float)},
                     assumptions=ASSUMPTIONS + (f"exMPCFK: MPC QP solved by {_SOLVER[p.explicit]}",))


class ExMPCFKStepper:
    """Sample-by-sample exMPCFK (same QP solutions as ``run``)."""

    def __init__(self, p: ExMPCFKParams, Ts: float):
        self.p, self.Ts = p, Ts
        self._ratio = check_sample_time(p, Ts)
        self._ctrl = controller(p)
        self._A, self._B, _, _ = model(p.T_mpc)
        self.reset()

    def reset(self) -> None:
        self._x = np.zeros(5)
        self._u = np.zeros(2)
        self._n = 0
        if isinstance(self._ctrl, OnlineQP):
            self._ctrl.reset()

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        m = self._n % self._ratio
        if m == 0:
            if self._n > 0:
                self._x = self._A @ self._x + self._B @ self._u
            self._x[4] = f_y
            self._u = self._ctrl.solve(self._x)[:2]
        self._n += 1
        _, _, phi, w = _fine(self._x, self._u, m * self.Ts)
        return StepOutput(a_Sy=float(self._u[0]), phi=float(phi), phi_dot=float(w))


SPEC = MCASpec(name="exMPCFK", family="explicit MPC", thesis="4.6.2, eq. 4.81-4.88",
               params_type=ExMPCFKParams, run=run, stepper=ExMPCFKStepper,
               check=check,
               description="Fang-Kemeny MPC of the tilt-coordination plant with braking law; online QP or "
                           "explicit piecewise-affine law")

__all__ = ["ExMPCFKParams", "ExMPCFKStepper", "SPEC", "build_qp", "controller", "explicit_controller",
           "model", "run"]
