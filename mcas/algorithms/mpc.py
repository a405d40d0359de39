"""MPC* — implicit MPC motion cueing with a reduced vestibular model (thesis 4.6.1, eq. 4.75-4.80).

Plant (eq. 4.78; eq. 4.79-4.80 are lost and rebuilt from the listed states, SPEC §4):
inputs u = [u1, u2] through first-order lags with break frequencies c1, γ1 to the tilt rate
φ̇ and the head specific force f_Psy (as in ZyRo), states

    x1 otolith state      ẋ1 = −B0 x1 + G_O (A0 − B0) x2          (eq. 4.25, f̂ = x1 + G_O x2)
    x2 = f_Psy            ẋ2 = γ1 (u2 − x2)
    x3 = φ̇_S             ẋ3 = c1 (u1 − x3)
    x4 = φ_S              ẋ4 = x3
    x5 = v_y              ẋ5 = x2 − g x4                          (a_Sy = f_Sy − g φ_S, eq. 4.75)
    x6 = S_y              ẋ6 = x5
    x7 = ω̂_Sx            ẋ7 = E x7 + x8 + G_S/(τ1 τ2) x3          (eq. 4.24 in observable
    x8 canal state        ẋ8 = F x7                                  canonical form)

with E = −(1/τ1 + 1/τ2), F = −1/(τ1 τ2); outputs y = [f̂_Psy, S_y, ω̂_Sx, φ_S] (y1 = x1 + G_O x2),
reference y_ref = [f̂_Vy, 0, 0, 0] with f̂_Vy the same otolith driven by the scaled target.
Reid–Nahon parameters without B1 and τ_a (Tab. B.1/B.2, row OpRN), via ``mcas.blocks.vestibular``.

Each MPC step minimises eq. 4.76 over the prediction horizon N_p with N_c free moves
(inputs held after N_c):  Σ (y − y_ref)ᵀQ(y − y_ref) + uᵀSu + ΔuᵀRΔu  subject to eq. 4.77
|S_y| ≤ S_max, |v_y| ≤ v_max, |φ| ≤ φ_max, |ω| ≤ δ_S, |Δu| ≤ Δu_max, plus |ω̇| = |c1(u1 − ω)| ≤
ω̇_max.  The QP (constant Hessian, ``mcas.blocks.linear_mpc``) is solved by DAQP with warm start.
The MPC runs every T_mpc (a multiple of the track Ts); its input is held (ZOH) in between and the
track-grid samples are the exact ZOH trajectory of the model.  Because φ̇ follows a first-order
lag towards the held u1, |ω| and |ω̇| are extremal at the MPC samples: their bounds hold between
samples too.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput, param
from mcas.blocks.linear_mpc import INTERIOR_MARGIN, OnlineQP, ParametricQP, Prediction, oversampling
from mcas.blocks.lq_tracking import discretise_zoh
from mcas.blocks.state_space import DiscreteStateSpace
from mcas.blocks.vestibular import vestibular_model
from mcas.errors import McatuneError
from mcas.kernels import mpc as kernel
from mcas.motion import G, MCAOutput, Target

VESTIBULAR = "OpRN"
"""Reduced Reid–Nahon vestibular model (eq. 4.24-4.25 with the OpRN row of Tab. B.1/B.2)."""


class MPCParamError(McatuneError):
    """Bad MPC* parameter; the message names the field."""


@dataclass(frozen=True)
class MPCParams:
    """MPC* parameters.  Tab. B.9 is lost: every weight is an mcatune choice (defaults tuned, MF ≥ 14)."""

    T_mpc: float = param(0.125, "s", (0.025, 0.5), "MPC sample time (multiple of the track Ts; as Tab. B.10; "
                         "at most 2 s, an mcatune bound)", limits=(0.001, 2.0), tune=False)
    Np: float = param(20.0, "-", (4.0, 40.0), "prediction horizon (steps, integer)", limits=(1.0, 200.0),
                      integer=True)
    Nc: float = param(4.0, "-", (1.0, 10.0), "control horizon (free moves, integer <= Np)",
                      limits=(1.0, 200.0), integer=True)
    c1: float = param(5.0, "1/s", (0.1, 50.0), "lag break frequency of the tilt-rate input u1", log=True)
    gamma1: float = param(5.0, "1/s", (0.1, 50.0), "lag break frequency of the specific-force input u2",
                          log=True)
    q1: float = param(1.0, "-", (1e-3, 1e3), "weight of the sensed specific-force error", log=True)
    q2: float = param(0.05, "-", (1e-4, 1e2), "weight of S_y (washout)", log=True)
    q3: float = param(0.01, "-", (1e-5, 1e2), "weight of the sensed roll rate", log=True)
    q4: float = param(0.1, "-", (1e-4, 1e3), "weight of the tilt angle", log=True)
    s1: float = param(1.0, "-", (1e-4, 1e3), "weight of u1", log=True)
    s2: float = param(1e-3, "-", (1e-5, 1e2), "weight of u2", log=True)
    r1: float = param(10.0, "-", (1e-3, 1e4), "weight of the increment of u1", log=True)
    r2: float = param(0.1, "-", (1e-4, 1e3), "weight of the increment of u2", log=True)
    S_max: float = param(9.0, "m", (0.5, 9.5), "position limit |S_y| (plant alpha limit pi*R = 9.51 m)")
    v_max: float = param(3.0, "m/s", (0.1, 100.0), "velocity limit |v_y|", log=True)
    phi_max: float = param(0.5, "rad", (0.05, 0.5), "tilt limit |phi_S|", limits=(0.0, math.pi / 2))
    omega_max: float = param(0.09, "rad/s", (0.01, 0.1047), "tilt-rate limit delta_S")
    omega_dot_max: float = param(0.19, "rad/s^2", (0.01, 0.2), "tilt-acceleration limit |c1 (u1 - omega)|")
    du1_max: float = param(1.0, "rad/s", (1e-3, 10.0), "increment limit of u1 per MPC step", log=True)
    du2_max: float = param(2.0, "m/s^2", (1e-3, 20.0), "increment limit of u2 per MPC step", log=True)


def _integer(p: MPCParams, name: str) -> int:
    v = getattr(p, name)
    if not (abs(v - round(v)) < 1e-9 and round(v) >= 1):
        raise MPCParamError(f"must be a positive integer, got {v!r}", field=f"MPC.{name}")
    return int(round(v))


def model(p: MPCParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous (A, B, C) of the rebuilt eq. 4.79-4.80 (states x1..x8, outputs y1..y4)."""
    vest = vestibular_model(VESTIBULAR)
    oto, scc = vest.otolith, vest.canal
    t1, t2 = scc.tau1, scc.tau2
    E, F = -(1.0 / t1 + 1.0 / t2), -1.0 / (t1 * t2)
    K = scc.midband_gain * scc.tau1 / (t1 * t2)       # G_S s/((τ1 s+1)(τ2 s+1)) made monic
    A = np.zeros((8, 8))
    A[0, 0], A[0, 1] = -oto.B0, oto.G_O * (oto.A0 - oto.B0)
    A[1, 1] = -p.gamma1
    A[2, 2] = -p.c1
    A[3, 2] = 1.0
    A[4, 1], A[4, 3] = 1.0, -G
    A[5, 4] = 1.0
    A[6, 6], A[6, 7], A[6, 2] = E, 1.0, K
    A[7, 6] = F
    B = np.zeros((8, 2))
    B[2, 0], B[1, 1] = p.c1, p.gamma1
    C = np.zeros((4, 8))
    C[0, 0], C[0, 1] = 1.0, oto.G_O
    C[1, 5] = 1.0
    C[2, 6] = 1.0
    C[3, 3] = 1.0
    return A, B, C


def horizons(p: MPCParams) -> tuple[int, int]:
    """(Np, Nc); MPCParamError unless both are positive integers with Nc <= Np."""
    Np, Nc = _integer(p, "Np"), _integer(p, "Nc")
    if Nc > Np:
        raise MPCParamError(f"control horizon {Nc} must not exceed the prediction horizon Np = {Np}",
                            field="MPC.Nc")
    return Np, Nc


def build_qp(p: MPCParams, Ts: float | None = None) -> tuple[ParametricQP, np.ndarray, np.ndarray]:
    """QP in θ = [x (8), f̂_V ref, u_prev (2)]; returns (qp, Φ, Γ): the ZOH transitions of the model
    over m·Ts, m = 0..T_mpc/Ts, for the track sample time Ts (default T_mpc), the last one the
    MPC's step A_d, B_d.  They are the powers of the one-sample pair e^{[[A, B], [0, 0]]·Ts}."""
    Np, Nc = horizons(p)
    Ts = p.T_mpc if Ts is None else Ts
    ratio = check_sample_time(p, Ts)
    A, B, C = model(p)
    Phi, Gam = kernel.held_powers(*discretise_zoh(A, B, Ts), ratio + 1)
    Ad, Bd = Phi[ratio], Gam[ratio]
    pred = Prediction.build(Ad, Bd, Np, Nc, n_extra=3)
    ref = np.zeros((4, 11))
    ref[0, 8] = -1.0                                   # y1 − f̂_V
    yw = np.array([p.q1, p.q2, p.q3, p.q4])
    costs = [pred.signal(range(1, Np + 1), Cx=C, Et=ref) + (np.tile(yw, Np),),
             pred.signal(range(Np), Du=np.eye(2)) + (np.tile([p.s1, p.s2], Np),),
             pred.input_increments(slice(9, 11)) + (np.tile([p.r1, p.r2], Nc),)]
    sel = np.zeros((4, 8))
    sel[0, 5] = sel[1, 4] = sel[2, 3] = sel[3, 2] = 1.0     # S_y, v_y, φ, ω
    xmax = np.array([p.S_max, p.v_max, p.phi_max, p.omega_max])
    wd = np.zeros((1, 8))
    wd[0, 2] = -p.c1
    cons = [pred.signal(range(1, Np + 1), Cx=sel) + (-np.tile(xmax, Np), np.tile(xmax, Np)),
            pred.signal(range(Nc), Cx=wd, Du=np.array([[p.c1, 0.0]])) + (-p.omega_dot_max, p.omega_dot_max),
            pred.input_increments(slice(9, 11)) + (-np.tile([p.du1_max, p.du2_max], Nc),
                                                   np.tile([p.du1_max, p.du2_max], Nc))]
    return ParametricQP.from_terms(costs, cons), Phi, Gam


def check_sample_time(p: MPCParams, Ts: float) -> int:
    """Track samples per MPC step; MPCParamError unless T_mpc is a whole number of them."""
    return oversampling(p.T_mpc, Ts, "MPC.T_mpc", MPCParamError)


def check(p: MPCParams, Ts: float) -> None:
    """MPCParamError unless ``run`` can start: whole-sample T_mpc and valid horizons."""
    check_sample_time(p, Ts)
    horizons(p)


@lru_cache(maxsize=8)
def reference_otolith(Ts: float) -> DiscreteStateSpace:
    """The vehicle's otolith f̂_V = G_O(s + A0)/(s + B0)·k·f_Vy on the track grid (Tustin).

    Fixed (no parameter of MPC* enters it): designed once per sample time and process."""
    import control

    tf = vestibular_model(VESTIBULAR).otolith.transfer_function()
    return DiscreteStateSpace.from_continuous(control.ss(tf), Ts)


_SENSED_REFERENCE: dict[tuple[float, bytes], np.ndarray] = {}
_SENSED_REFERENCE_LOCK = threading.Lock()
SENSED_REFERENCE_RIDES = 8
"""Rides whose f̂_V ``sensed_reference`` keeps (a tuning study evaluates one ride many times)."""


def sensed_reference(f_y: np.ndarray, Ts: float) -> np.ndarray:
    """f̂_V of ``reference_otolith`` over the ride (read-only).  No parameter of MPC* enters it:
    kept for the last ``SENSED_REFERENCE_RIDES`` rides, keyed by the samples themselves."""
    f_y = np.ascontiguousarray(f_y, dtype=float)
    key = (Ts, f_y.tobytes())
    out = _SENSED_REFERENCE.get(key)
    if out is None:
        out = np.ascontiguousarray(reference_otolith(Ts).run(f_y[:, None])[:, 0])
        out.flags.writeable = False
        with _SENSED_REFERENCE_LOCK:        # the service may simulate in threads
            while len(_SENSED_REFERENCE) >= SENSED_REFERENCE_RIDES:
                del _SENSED_REFERENCE[next(iter(_SENSED_REFERENCE))]
            _SENSED_REFERENCE[key] = out
    return out


@dataclass(frozen=True, eq=False)
class _Design:
    qp: ParametricQP
    Ad: np.ndarray
    Bd: np.ndarray
    Phi: np.ndarray     # (ratio + 1, 8, 8) ZOH transition over m·Ts
    Gam: np.ndarray     # (ratio + 1, 8, 2)
    ratio: int
    ref: DiscreteStateSpace

    @classmethod
    def make(cls, p: MPCParams, Ts: float) -> _Design:
        ratio = check_sample_time(p, Ts)
        qp, Phi, Gam = build_qp(p, Ts)
        return cls(qp=qp, Ad=Phi[ratio], Bd=Gam[ratio], Phi=Phi, Gam=Gam, ratio=ratio,
                   ref=reference_otolith(Ts))


ASSUMPTIONS = (
    "MPC*: eq. 4.79-4.80 rebuilt from the listed states (otolith, f through gamma1, phi_dot through c1, phi, "
    "v_y, S_y, canal in observable canonical form); lags as break frequencies like ZyRo",
    "MPC*: Tab. B.9 lost: weights, horizons, T_mpc = 0.125 s and limits are mcatune choices; y_ref held "
    "constant over the horizon (causal, no preview)",
    "MPC*: |omega_dot| = |c1 (u1 - omega)| <= omega_dot_max added to eq. 4.77; input held (ZOH) between MPC "
    "samples, track samples are the exact ZOH trajectory",
    "MPC*: vehicle sensed specific force from the same otolith, Tustin-discretised on the track grid",
)


def _outputs(x: np.ndarray) -> tuple:
    """(a_Sy, φ, φ̇, S_y, v_y) from states (…, 8)."""
    return x[..., 1] - G * x[..., 3], x[..., 3], x[..., 2], x[..., 5], x[..., 4]


def run(target: Target, p: MPCParams) -> MCAOutput:
    """Whole track: one warm-started QP per MPC step, exact ZOH trajectory on the track grid."""
    d = _Design.make(p, target.Ts)
    ctrl = OnlineQP(d.qp)
    f_hat_V = sensed_reference(target.f_y, target.Ts)
    n = f_hat_V.size
    J = -(-n // d.ratio)
    xs = np.zeros((J, 8))
    us = np.zeros((J, 2))
    x, u = np.zeros(8), np.zeros(2)
    theta = np.zeros(11)
    loop = (np.ascontiguousarray(d.Ad), np.ascontiguousarray(d.Bd), *ctrl.interior_data, INTERIOR_MARGIN,
            np.empty(d.qp.n_U), *ctrl.held_law, *ctrl.qp_buffers, xs, us)
    j = kernel.segment(0, J, False, d.ratio, f_hat_V, x, u, theta, 8, True, *loop)
    while j < J:
        u[:] = ctrl.solve_loaded(theta)[:2]  # a bound is near: the QP (DAQP)
        j = kernel.segment(j, J, True, d.ratio, f_hat_V, x, u, theta, 8, True, *loop)
    xf = kernel.zoh_trajectory(np.ascontiguousarray(d.Phi), np.ascontiguousarray(d.Gam), xs, us, d.ratio, n)
    u1, u2 = np.repeat(us.T, d.ratio, axis=1)[:, :n]      # the held inputs on the track grid
    a, phi, phi_dot, S, v = _outputs(xf)
    oto_G = vestibular_model(VESTIBULAR).otolith.G_O
    return MCAOutput(t=target.t, a_Sy=a, phi=phi, phi_dot=phi_dot, S_y=S, v_y=v,
                     internals={"f_hat_S": xf[:, 0] + oto_G * xf[:, 1], "f_hat_V": f_hat_V,
                                "omega_hat_S": xf[:, 6], "u1": u1, "u2": u2,
                                "omega_dot": p.c1 * (u1 - xf[:, 2])},
                     assumptions=ASSUMPTIONS)


class MPCStepper:
    """Sample-by-sample MPC* (the same QPs, in the same order, as ``run``)."""

    def __init__(self, p: MPCParams, Ts: float):
        self.p, self.Ts = p, Ts
        self._d = _Design.make(p, Ts)
        self._ctrl = OnlineQP(self._d.qp)
        self.reset()

    def reset(self) -> None:
        self._x, self._u = np.zeros(8), np.zeros(2)
        self._ref = self._d.ref.stepper()
        self._ctrl.reset()
        self._n = 0
        self._theta = np.zeros(11)

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        d = self._d
        f_hat_V = float(self._ref.step(np.array([f_y]))[0])
        m = self._n % d.ratio
        if m == 0:
            if self._n > 0:
                self._x = d.Ad @ self._x + d.Bd @ self._u
            self._theta[:8], self._theta[8], self._theta[9:] = self._x, f_hat_V, self._u
            self._u = self._ctrl.solve(self._theta)[:2]
        self._n += 1
        xf = d.Phi[m] @ self._x + d.Gam[m] @ self._u
        a, phi, phi_dot, _, _ = _outputs(xf)
        return StepOutput(a_Sy=float(a), phi=float(phi), phi_dot=float(phi_dot))


SPEC = MCASpec(name="MPC", family="implicit MPC (MPC*)", thesis="4.6.1, eq. 4.75-4.80",
               params_type=MPCParams, run=run, stepper=MPCStepper, check=check,
               description="MPC* with input lags and the reduced Reid-Nahon vestibular model; one QP per "
                           "MPC step (DAQP, warm start)")
