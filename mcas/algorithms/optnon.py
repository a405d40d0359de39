"""OpTNon — nonlinear optimal washout of Telban et al. (2005) (thesis 4.4, eq. 4.54-4.67, A.2).

Perception model: the reduced vestibular models of eq. 4.54 (otolith G_O (s+A0)/(s+B0), canal
G_S τa τ1 s²/((τ1 s+1)(τa s+1)); Tab. B.1/B.2 rows OpTNon, ``mcas.blocks.vestibular``), each
organ output y_o augmented with an optokinetic state z (eq. 4.55-4.57):

    ż = −(1/τ_OK)(y_o + z),    ŷ_PE = y_o + z   (= y_o · τ_OK s/(τ_OK s + 1))

which is the structure eq. 4.57 prints for the canal (third row −T2*·C_Scc, diagonal −T2*, B row
−G_S T2* = −T2*·D_Scc, C = [C_Scc, 1]); eq. 4.56 (lost) is built the same way for the otolith.
τ_OK is not given: a documented parameter (default 2 s).  Inputs u_S = [φ̇_S, a_Sy], simulator
states x_c = [∫S_y, S_y, v_Sy, φ_S], error layout x = [x_e, x_c, x_n] (eq. 4.50-4.51, Tab. B.3),
via ``mcas.blocks.riccati.telban_problem``.

Nonlinear law: at every step η = x_cᵀ Q2 x_c (eq. 4.66, clipped to [0, η_max]) and
u_S = −F(η) x with F(η) from the shifted Riccati equation 4.65
(``mcas.blocks.riccati.solve_shifted_riccati``).  The thesis solves it in real time (A.2: a
Ham–Collins neural iteration); here F(η) is solved exactly on a grid of η values and
interpolated linearly (default; the interpolation error is measured in ``interpolation_error``
and bounded by a test), or solved exactly at every step (``riccati_per_step = true``).  The
state equation 4.67 is advanced with the exact zero-order-hold discretisation of the frozen-η
closed loop (interpolated on the same grid).  Rotation about the head (r_Sz = 0): with the
first-order otolith the −r_Sz φ̈ term of eq. 4.39 would make the model improper.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput, param
from mcas.blocks.lq_tracking import discretise_zoh
from mcas.blocks.riccati import (
    ZERO_STAR,
    WashoutProblem,
    simulator_states,
    solve_shifted_riccati,
    telban_problem,
)
from mcas.blocks.vestibular import vestibular_model
from mcas.kernels import optnon as kernel
from mcas.motion import MCAOutput, Target

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

INPUTS = ("phi_dot", "a_y")
OUTPUTS = ("omega", "f")
XC = ("iiint_a", "iint_a", "int_a", "phi")
_POS = (1e-12, float("inf"))


@dataclass(frozen=True)
class OpTNonParams:
    """OpTNon weights (its Tab. B.7 row is not in the text), τ_OK, Q2, grid.  Defaults = our tuned preset."""

    q1: float = param(65.554928, "-", (1e-6, 1e3), "weight of the roll-rate perception error", log=True)
    q2: float = param(307.05377, "-", (1e-3, 1e4), "weight of the specific-force perception error", log=True)
    r1: float = param(4.8568035, "-", (1e-3, 1e4), "weight of u1 = phi_dot_S", log=True, limits=_POS)
    r2: float = param(479.86863, "-", (1e-3, 1e4), "weight of u2 = a_Sy", log=True, limits=_POS)
    rc1: float = param(0.28443126, "-", (1e-7, 1e2), "weight of x_c1 = int S_y", log=True)
    rc2: float = param(6.1580175e-05, "-", (1e-7, 1e2), "weight of x_c2 = S_y", log=True)
    rc3: float = param(0.029677062, "-", (1e-7, 1e2), "weight of x_c3 = v_Sy", log=True)
    rc4: float = param(2.7609309, "-", (1e-7, 1e5), "weight of x_c4 = phi_S", log=True)
    gamma1: float = param(0.023678131, "1/s", (1e-2, 1e2), "break frequency of the roll-rate noise model",
                          log=True, limits=_POS)
    gamma2: float = param(3.0010908, "1/s", (1e-2, 1e2), "break frequency of the a_Vy noise model", log=True,
                          limits=_POS)
    tau_OK: float = param(0.22003253, "s", (0.1, 20.0), "optokinetic time constant (not given in the thesis)",
                          log=True, limits=_POS)
    Q2_S: float = param(0.11411925, "1/m^2", (0.0, 100.0), "eta weight on S_y (Q2 of eq. 4.66)")
    Q2_v: float = param(0.14233508, "s^2/m^2", (0.0, 100.0), "eta weight on v_Sy (Q2 of eq. 4.66)")
    Q2_phi: float = param(0.0, "1/rad^2", (0.0, 100.0), "eta weight on phi_S (Q2 of eq. 4.66)")
    eta_max: float = param(0.5, "1/s", (0.01, 10.0), "largest eta (eta is clipped to [0, eta_max])",
                           limits=_POS)
    eta_grid: float = param(32.0, "-", (8.0, 512.0), "number of eta grid points of the interpolated F(eta)",
                            limits=(2.0, 4096.0))
    zero_star: float = param(ZERO_STAR, "1/s", (1e-7, 1e-3), "0*: diagonal of A_c", log=True, limits=_POS)
    riccati_per_step: bool = False


def optokinetic(sys: control.StateSpace, tau_OK: float) -> control.StateSpace:
    """Each output y_o gets an optokinetic state z: ż = −(y_o + z)/τ_OK, output y_o + z (eq. 4.57)."""
    A, B, C, D = (np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))
    n, p = A.shape[0], C.shape[0]
    k = 1.0 / tau_OK
    Aa = np.block([[A, np.zeros((n, p))], [-k * C, -k * np.eye(p)]])
    Ba = np.vstack((B, -k * D))
    Ca = np.hstack((C, np.eye(p)))
    import control

    return control.ss(Aa, Ba, Ca, D, inputs=list(sys.input_labels), outputs=list(sys.output_labels))


def problem(p: OpTNonParams) -> WashoutProblem:
    """The augmented system eq. 4.50-4.51 with the optokinetic perception model (r_Sz = 0)."""
    vest = optokinetic(vestibular_model("OpTNon").state_space(INPUTS, OUTPUTS), p.tau_OK)
    A_c, B_c = simulator_states(XC, INPUTS, p.zero_star)
    return telban_problem(vest, A_c, B_c, (p.gamma1, p.gamma2), (p.q1, p.q2), (p.r1, p.r2),
                          (p.rc1, p.rc2, p.rc3, p.rc4))


@dataclass(frozen=True, eq=False)
class FeedbackTable:
    """F(η) and the frozen-η ZOH step (Φ, Γ) of eq. 4.67 on an η grid, linearly interpolated."""

    eta: np.ndarray        # (n,)
    F: np.ndarray          # (n, m, nx) on the full state [x_p, x_n]
    Phi: np.ndarray        # (n, np, np)
    Gam: np.ndarray        # (n, np, m)

    def at(self, eta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        e = self.eta
        i = min(max(int(np.searchsorted(e, eta, side="right")) - 1, 0), e.size - 2)
        w = (eta - e[i]) / (e[i + 1] - e[i])
        return ((1 - w) * self.F[i] + w * self.F[i + 1], (1 - w) * self.Phi[i] + w * self.Phi[i + 1],
                (1 - w) * self.Gam[i] + w * self.Gam[i + 1])


def frozen_step(prob: WashoutProblem, F: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH of eq. 4.67 with F frozen: x_p' = (A_pp − B_p F_p) x_p + (A_pn − B_p F_n) u_V."""
    nn = prob.n_noise
    Fp, Fn = F[:, :-nn], F[:, -nn:]
    A, B = prob.A, prob.B
    return discretise_zoh(A[:-nn, :-nn] - B[:-nn] @ Fp, A[:-nn, -nn:] - B[:-nn] @ Fn, Ts)


def feedback_table(p: OpTNonParams, Ts: float) -> FeedbackTable:
    """Exact F(η) (eq. 4.65) and (Φ, Γ) at η = 0 and a geometric grid up to η_max."""
    n = int(round(p.eta_grid))
    prob = problem(p)
    eta = np.concatenate(([0.0], np.geomspace(p.eta_max * 1e-3, p.eta_max, n - 1)))
    Fs, Phis, Gams = [], [], []
    for e in eta:
        F, _ = solve_shifted_riccati(prob, float(e), prob.xc_slice)
        Phi, Gam = frozen_step(prob, F, Ts)
        Fs.append(F)
        Phis.append(Phi)
        Gams.append(Gam)
    return FeedbackTable(eta=eta, F=np.stack(Fs), Phi=np.stack(Phis), Gam=np.stack(Gams))


def interpolation_error(p: OpTNonParams, samples: np.ndarray) -> float:
    """Largest relative error ‖F_interp(η) − F_direct(η)‖_max / ‖F_direct(η)‖_max at the given η."""
    table = feedback_table(p, 0.0125)
    prob = problem(p)
    worst = 0.0
    for e in np.asarray(samples, float):
        F_direct, _ = solve_shifted_riccati(prob, float(e), prob.xc_slice)
        F_int, _, _ = table.at(float(e))
        worst = max(worst, float(np.abs(F_int - F_direct).max() / np.abs(F_direct).max()))
    return worst


class _Core:
    """The sequential recursion shared by ``run`` and the stepper."""

    def __init__(self, p: OpTNonParams, Ts: float):
        self.p, self.Ts = p, Ts
        self.prob = problem(p)
        self.table = None if p.riccati_per_step else feedback_table(p, Ts)
        xc = self.prob.xc_slice
        self.xc = xc
        self.Q2 = np.array([0.0, p.Q2_S, p.Q2_v, p.Q2_phi])
        self.nn = self.prob.n_noise
        self.x = np.zeros(self.prob.A.shape[0] - self.nn)

    def reset(self) -> None:
        self.x = np.zeros_like(self.x)

    def gains(self, eta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.table is not None:
            return self.table.at(eta)
        F, _ = solve_shifted_riccati(self.prob, eta, self.prob.xc_slice)
        Phi, Gam = frozen_step(self.prob, F, self.Ts)
        return F, Phi, Gam

    def step(self, u_V: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """u_S, x_c (before the update) and η for one sample of the vehicle input u_V = [φ̇_V, a_Vy]."""
        xc = self.x[self.xc]
        if self.table is not None:
            t = self.table
            u_S, x_new = np.empty(t.F.shape[1]), np.empty_like(self.x)
            eta = kernel.step(self.x, u_V, t.eta, t.F, t.Phi, t.Gam, self.Q2, self.xc.start, self.p.eta_max,
                              u_S, x_new)
            self.x = x_new
            return u_S, xc, eta
        eta = min(max(float(xc @ (self.Q2 * xc)), 0.0), self.p.eta_max)
        F, Phi, Gam = self.gains(eta)
        u_S = -(F[:, :-self.nn] @ self.x + F[:, -self.nn:] @ u_V)
        self.x = Phi @ self.x + Gam @ u_V
        return u_S, xc, eta


ASSUMPTIONS = (
    "OpTNon: weights (Tab. B.7 row missing), tau_OK, Q2 and eta_max are mcatune choices",
    "OpTNon: optokinetic state per organ output, z' = -(y + z)/tau_OK, perceived y + z (eq. 4.57 structure; "
    "eq. 4.56 rebuilt the same way); perception errors in specific force and roll rate",
    "OpTNon: eta shift of eq. 4.65 applied to the simulator states x_c only (the washout it is meant to "
    "speed up); shifting the error states fails: the canal's slow mode -1/tau_a is nearly uncontrollable; "
    "u_S = -F(eta) x",
    "OpTNon: F(eta) and the ZOH step of eq. 4.67 solved exactly on an eta grid and interpolated linearly "
    "(unless riccati_per_step); rotation about the head (r_Sz = 0)",
)


def run(target: Target, p: OpTNonParams) -> MCAOutput:
    """Whole track: η, F(η), u_S and the state update each sample (inherently sequential)."""
    core = _Core(p, target.Ts)
    uV = np.column_stack((target.omega_x, target.f_y))
    if core.table is not None:
        t = core.table
        uS, xc, eta = kernel.run(uV, core.x, t.eta, t.F, t.Phi, t.Gam, core.Q2, core.xc.start, p.eta_max)
        return MCAOutput(t=target.t, a_Sy=uS[:, 1], phi=xc[:, 3], phi_dot=uS[:, 0], S_y=xc[:, 1],
                         v_y=xc[:, 2], internals={"eta": eta}, assumptions=ASSUMPTIONS)
    n = uV.shape[0]
    uS = np.zeros((n, 2))
    xc = np.zeros((n, 4))
    eta = np.zeros(n)
    for k in range(n):
        uS[k], xc[k], eta[k] = core.step(uV[k])
    return MCAOutput(t=target.t, a_Sy=uS[:, 1], phi=xc[:, 3], phi_dot=uS[:, 0], S_y=xc[:, 1], v_y=xc[:, 2],
                     internals={"eta": eta}, assumptions=ASSUMPTIONS)


class OpTNonStepper:
    """Sample-by-sample OpTNon; the recursion of ``run``."""

    def __init__(self, p: OpTNonParams, Ts: float):
        self._core = _Core(p, Ts)

    def reset(self) -> None:
        self._core.reset()

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        u_S, xc, _ = self._core.step(np.array([omega_x, f_y]))
        return StepOutput(a_Sy=float(u_S[1]), phi=float(xc[3]), phi_dot=float(u_S[0]), S_y=float(xc[1]),
                          v_y=float(xc[2]))


SPEC = MCASpec(name="OpTNon", family="nonlinear optimal washout", thesis="4.4, eq. 4.54-4.67",
               params_type=OpTNonParams, run=run, stepper=OpTNonStepper,
               description="Telban nonlinear optimal washout: Riccati feedback F(eta) with eta = x_c'Q2 x_c, "
                           "vestibular + optokinetic perception")
