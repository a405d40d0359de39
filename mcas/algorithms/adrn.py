"""ADRN — Reid-Nahon coordinated adaptive washout, roll/sway (thesis 4.2.1, eq. 4.13-4.17, Fig. 4.3).

Per sample, with the scaled inputs f_y = k·f_Vy and φ̇_d = k·ω_Vx:

* desired acceleration (eq. 4.13, lateral row of a_d = ⁰R_S·f_sc + ⁰g with
  f_sc = (0, f_y, g) and ⁰g = (0, 0, −g), Z up):  a_dy = f_y·cos φ_S − g·sin φ_S;
  desired tilt rate φ̇_d = T_S·ω_sc = ω_x (roll only, θ_S = 0 in the MCA);
* sway channel "Adaptive #1" (eq. 4.14):  a_Sy = p1·a_dy − k_y1·Ṡ_y − k_y2·S_y;
* roll channel "Adaptive #2" (eq. 4.15):  φ̇_S = σ·LIM(p2·a_dy) + p3·φ̇_d;
* instantaneous cost (eq. 4.16)
  J = ½{(a_dy − a_Sy)² + w1(φ̇_d − φ̇_S)² + ρ[w2·Ṡ_y² + w3·S_y² + w4·φ̇_S² + w5·φ_S²
        + w6(p1 − p10)² + w7(p2 − p20)² + w8(p3 − p30)²]};
* steepest descent (eq. 4.17):  ṗ_i = −G_i·∂J/∂p_i, p_i kept in [p_i,min, p_i,max].

Because a_dy contains the simulator's own tilt, the cost's first term is the specific-force
error; the tilt rate p2·a_dy drives φ_S to tan φ_S = f_y/g, at which a_dy = 0 and the sway
channel washes out — this is the "coordination".

Reconstructions where the printed text is garbled (each also in ``ASSUMPTIONS``):

* eq. 4.17 prints ``p_i = −G_i ∂J/∂p_i``; Reid & Nahon (1985) integrate ṗ_i = −G_i ∂J/∂p_i
  (adaptive law); here by forward Euler at Ts.
* eq. 4.16 prints ``w_3 S_y``; read as w3·S_y² (a position penalty, like every other term).
* ∂J/∂p_i needs the sensitivities ∂S_y/∂p_i, ∂Ṡ_y/∂p_i, ∂φ_S/∂p_i (the "large number of
  differential equations" of 4.2.1): they are propagated exactly as derivatives of the
  discrete recursion with p frozen over the step (the gradient/MIT-rule convention).
* sign of p2: Tab. B.5 gives p20 = −0.121 in Reid & Nahon's frame (Z down, positive roll
  lowers the right side, a positive sway force needs negative roll).  Here f_y = a_y + g·sin φ
  (mcas.motion), so σ = −1: the printed p2 values keep their sign and still give a stable,
  coordinated tilt (the tilt follows f_y with time constant 1/(|p2|·g)).
* LIM (the "nonlinear module" of 5.4.2 that keeps the angular velocity below its threshold and
  the tilt valid): the tilt-coordination rate σ·p2·a_dy is clipped to ±``tilt_rate_limit``
  (default ω_th = 6°/s) and, with priority, so that the next tilt stays within
  ±``tilt_angle_limit`` (default 30°, the Aubert bound of C1*).  Its derivative is 1 inside,
  0 on the rate limit and −φ_S,p/Ts (exact) on the angle limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput, param
from mcas.errors import McatuneError
from mcas.kernels import adrn as kernel
from mcas.motion import MCAOutput, Target

OMEGA_TH = math.radians(6.0)
"""Rotational threshold ω_th (Tab. 5.9), the default tilt-rate limit of LIM."""

TILT_MAX = math.radians(30.0)
"""Tilt bound of C1* (Aubert effect), the default angle limit of LIM."""

SIGMA = -1.0
"""Sign between Reid & Nahon's roll (Z down) and mcatune's roll (f_y = a_y + g·sin φ)."""

ASSUMPTIONS = (
    "ADRN: eq. 4.17 read as the adaptive law dp_i/dt = -G_i dJ/dp_i (Reid & Nahon 1985), "
    "integrated by forward Euler at Ts; p_i clipped to [p_i_min, p_i_max] after each step",
    "ADRN: eq. 4.16 'w_3 S_y' read as w3*S_y^2",
    "ADRN: dJ/dp_i from sensitivities dS_y/dp_i, dv_y/dp_i, dphi_S/dp_i propagated as exact "
    "derivatives of the discrete recursion with p frozen over the step",
    "ADRN: eq. 4.13 lateral row a_dy = f_y cos(phi_S) - g sin(phi_S) with f_sc = (0, k f_Vy, g); "
    "phi_dot_d = k omega_Vx (T_S = I for roll only)",
    "ADRN: p2 in Reid & Nahon's sign (Tab. B.5 p20 = -0.121; Z down), applied as "
    "phi_dot_S = -LIM(p2 a_dy) + p3 phi_dot_d in mcatune's frame (f_y = a_y + g sin phi)",
    "ADRN: LIM = tilt-coordination rate clipped to +-tilt_rate_limit and, with priority, to keep "
    "|phi_S| <= tilt_angle_limit (text: 'restricts the tilt rates to yield valid tilt angles')",
    "ADRN: states S_y, v_y by constant-acceleration steps, phi_S by forward Euler; rotation about "
    "the head (K_S = K_Ps)",
)


class ADRNParameterError(McatuneError):
    """Inconsistent ADRN parameters; the message names the field."""


@dataclass(frozen=True)
class ADRNParams:
    """ADRN parameters (Tab. B.5 names; the Tab. B.5 values are the ``thesis`` preset).

    Defaults = our tuned preset (MF = 14 at k = 0.4 on the default s-curve, plant and criteria;
    found by a TPE search over G1, G2, p10, p20, k_y1, k_y2, w1, w2, w3, w6, w7, then k_y1/k_y2 raised
    for a well-damped sway washout, ζ ≈ 0.8).  G3, p30, ρ, w4, w5, w8 keep the Tab. B.5 values.
    """

    G1: float = param(1.38, "1/((m/s²)²·s)", (1e-4, 100.0), "adaptation gain G_1 of p1 (eq. 4.17)", log=True)
    G2: float = param(0.00547, "[p2]²/((m/s²)²·s)", (1e-6, 1.0), "adaptation gain G_2 of p2 (eq. 4.17)",
                      log=True)
    G3: float = param(0.0108, "1/((m/s²)²·s)", (1e-6, 10.0), "adaptation gain G_3 of p3 (eq. 4.17)", log=True)
    p10: float = param(0.92, "-", (0.0, 1.5), "initial/reference sway gain p_10 (eq. 4.14)")
    p20: float = param(-0.195, "rad·s/m", (-1.0, -0.01),
                       "initial/reference tilt gain p_20, Reid-Nahon sign (eq. 4.15)",
                       limits=(-math.inf, 0.0))
    p30: float = param(0.7, "-", (0.0, 1.5), "initial/reference roll-rate gain p_30 (eq. 4.15)")
    rho: float = param(1.0, "-", (0.01, 100.0), "weight ρ of the motion/parameter terms (eq. 4.16)",
                       log=True)
    k_y1: float = param(0.25, "1/s", (1e-4, 10.0), "sway velocity feedback k_y1 (eq. 4.14)", log=True)
    k_y2: float = param(0.024, "1/s²", (1e-4, 10.0), "sway position feedback k_y2 (eq. 4.14)", log=True)
    w1: float = param(2.98, "(m/s²)²/(rad/s)²", (1e-4, 100.0), "weight of the tilt-rate error (eq. 4.16)",
                      log=True)
    w2: float = param(0.000269, "1/s²", (1e-6, 10.0), "weight of Ṡ_y² (eq. 4.16)", log=True)
    w3: float = param(4.0e-5, "1/s⁴", (1e-7, 10.0), "weight of S_y² (eq. 4.16, read as squared)", log=True)
    w4: float = param(0.0, "(m/s²)²/(rad/s)²", (0.0, 10.0), "weight of φ̇_S² (eq. 4.16)")
    w5: float = param(0.0, "(m/s²)²/rad²", (0.0, 10.0), "weight of φ_S² (eq. 4.16)")
    w6: float = param(0.0578, "(m/s²)²", (1e-4, 1000.0), "weight of (p1 − p10)² (eq. 4.16)", log=True)
    w7: float = param(0.0409, "(m/s²)²/(rad·s/m)²", (1e-3, 10000.0), "weight of (p2 − p20)² (eq. 4.16)",
                      log=True)
    w8: float = param(46.45, "(m/s²)²", (1e-3, 10000.0), "weight of (p3 − p30)² (eq. 4.16)", log=True)
    tilt_rate_limit: float = param(OMEGA_TH, "rad/s", (0.01, 0.5),
                                   "LIM: tilt-coordination rate limit (default ω_th)")
    tilt_angle_limit: float = param(TILT_MAX, "rad", (0.05, 1.2), "LIM: tilt angle limit (default 30°)",
                                    limits=(0.0, math.pi / 2))
    p1_min: float = param(0.0, "-", (0.0, 1.0), "lower bound of p1")
    p1_max: float = param(1.5, "-", (1.0, 3.0), "upper bound of p1")
    p2_min: float = param(-1.0, "rad·s/m", (-3.0, -0.1), "lower bound of p2 (Reid-Nahon sign)",
                          limits=(-math.inf, 0.0))
    p2_max: float = param(0.0, "rad·s/m", (-0.1, 0.0), "upper bound of p2 (0: tilt never reverses)",
                          limits=(-math.inf, 0.0))
    p3_min: float = param(0.0, "-", (0.0, 1.0), "lower bound of p3")
    p3_max: float = param(1.5, "-", (1.0, 3.0), "upper bound of p3")

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ADRNParameterError(f"must be a finite number, got {v!r}", field=f.name)
            lo, hi = f.metadata.get("limits", (-math.inf, math.inf))
            if not lo <= v <= hi:
                raise ADRNParameterError(f"{v} outside its admissible range "
                                         f"[{lo}, {hi}]", field=f.name)
        for name in ("tilt_rate_limit", "tilt_angle_limit"):
            if not getattr(self, name) > 0:
                raise ADRNParameterError(f"must be > 0, got {getattr(self, name)!r}",
                                         field=name)
        for i in (1, 2, 3):
            lo, p0, hi = (getattr(self, f"p{i}_min"), getattr(self, f"p{i}0"), getattr(self, f"p{i}_max"))
            if not lo <= p0 <= hi:
                raise ADRNParameterError(f"{p0} outside [p{i}_min, p{i}_max] = "
                                         f"[{lo}, {hi}]", field=f"p{i}0")


def adaptation_cost(p: ADRNParams, a_dy, a_Sy, phi_dot_d, phi_dot, S_y, v_y, phi, p1, p2, p3):
    """Instantaneous ADRN cost J (eq. 4.16, w3·S_y² reading); works on floats or numpy arrays."""
    motion = (p.w2 * v_y**2 + p.w3 * S_y**2 + p.w4 * phi_dot**2 + p.w5 * phi**2
              + p.w6 * (p1 - p.p10) ** 2 + p.w7 * (p2 - p.p20) ** 2 + p.w8 * (p3 - p.p30) ** 2)
    return 0.5 * ((a_dy - a_Sy) ** 2 + p.w1 * (phi_dot_d - phi_dot) ** 2 + p.rho * motion)


class ADRNStepper:
    """Sample-by-sample ADRN (eq. 4.13-4.17) for a real-time loop; ``run`` is this loop.

    State: S_y, v_y, φ_S, the adaptive p1..p3 and the nine sensitivities ∂(S_y, v_y, φ_S)/∂p_i.
    ``step`` returns the output of the current sample, then advances states and parameters.
    Attributes ``p1, p2, p3, S_y, v_y, cost`` (J, eq. 4.16) and ``grad`` (∂J/∂p_i) describe the
    last sample returned.
    """

    def __init__(self, p: ADRNParams, Ts: float):
        if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
            raise ADRNParameterError(f"sample time Ts must be a positive number, got {Ts!r}", field="ADRN")
        self.params, self.Ts = p, float(Ts)
        self.reset()

    def reset(self) -> None:
        p = self.params
        self._c = np.array([getattr(p, name) for name in kernel.COEF[:-2]] + [self.Ts, SIGMA])
        self._st = np.zeros(15)
        self._st[3:6] = (p.p10, p.p20, p.p30)
        self._out = np.empty(len(kernel.OUT))
        self.p1, self.p2, self.p3 = p.p10, p.p20, p.p30
        self.S_y = self.v_y = self.cost = 0.0
        self.grad = (0.0, 0.0, 0.0)

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        out = self._out
        kernel.step(self._st, self._c, float(f_y), float(omega_x), out)
        a_Sy, phi, phi_dot, self.S_y, self.v_y, self.p1, self.p2, self.p3, self.cost, *grad = out.tolist()
        self.grad = tuple(grad)
        return StepOutput(a_Sy=a_Sy, phi=phi, phi_dot=phi_dot)


def run(target: Target, p: ADRNParams) -> MCAOutput:
    """Whole-track ADRN: the stepper's kernel over every sample (sequential adaptation, eq. 4.17)."""
    f_y = np.ascontiguousarray(target.f_y, dtype=float)
    w_x = np.ascontiguousarray(target.omega_x, dtype=float)
    st = ADRNStepper(p, target.Ts)
    out = kernel.run(f_y, w_x, st._st, st._c)
    return MCAOutput(t=target.t, a_Sy=out[:, 0], phi=out[:, 1], phi_dot=out[:, 2],
                     S_y=out[:, 3], v_y=out[:, 4],
                     internals={"p1": out[:, 5], "p2": out[:, 6], "p3": out[:, 7], "J_ADRN": out[:, 8]},
                     assumptions=ASSUMPTIONS)


SPEC = MCASpec(name="ADRN", family="coordinated adaptive washout", thesis="4.2.1, eq. 4.13-4.17",
               params_type=ADRNParams, run=run, stepper=ADRNStepper,
               description="Reid-Nahon coordinated adaptive washout: sway and tilt gains p1..p3 "
                           "adapted each step by steepest descent on the instantaneous cost")
