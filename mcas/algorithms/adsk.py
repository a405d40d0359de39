"""ADSK — hybrid classical-adaptive washout (Schweig & Kammers 2011; thesis 4.2.2, eq. 4.18-4.19, Fig. 4.4,
Tab. B.6).

CLG (``mcas.algorithms.clg``) with an "ADAPT" block in the α channel: HPa_α = HP₁·HP₂,
HP₁ = s/(s + ω_b) fixed and HP₂ = K s²/(s² + 2ζω_n s + ω_n²) (eq. 4.18), whose K, ζ, ω_n are re-chosen
every sample to minimise (eq. 4.19)

    J = ½[w_a(ξ̈_F − ξ̈_HP)² + w_v ξ̇_HP² + w_s ξ_HP² + w_k(K − K0)² + w_ζ(ζ − ζ0)² + w_ω(ω_n − ω_n0)²]

with ξ̈_F the HP₁ output, ξ̈_HP, ξ̇_HP, ξ_HP the α channel's filtered acceleration, velocity and
position (rad/s², rad/s, rad) and (K0, ζ0, ω_n0) the initial values (the CLG α-channel fields).

The thesis minimised J with MATLAB's fminunc at every step; here (SPEC §4) one Gauss-Newton step per
sample: the sensitivities σ_p = ∂ξ_HP/∂p, σ̇_p, σ̈_p follow from differentiating the channel's
trapezoidal recursion (the same ``hp2_trapezoid_step`` driven by ∂(Ku − 2ζω_nξ̇ − ω_n²ξ)/∂p), the
gradient is g = −w_a e σ̈ + w_v ξ̇ σ̇ + w_s ξ σ + W(p − p0) with e = ξ̈_F − ξ̈_HP, the Gauss-Newton
Hessian H = w_a σ̈σ̈ᵀ + w_v σ̇σ̇ᵀ + w_s σσᵀ + W (W = diag(w_k, w_ζ, w_ω), positive definite), and
p ← clip(p − γ·H⁻¹g, bounds) — the exact minimiser of the local quadratic model of J when γ = 1.
The complementary low-pass LPa_α = 1 − HPa_α(t) (eq. 4.10) uses the same adapted parameters.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput, param
from mcas.algorithms.clg import (
    CLG_ASSUMPTIONS,
    HISTORY,
    CLGParams,
    ClgRow,
    assemble_output,
    clg_coefficients,
    first_order_highpass,
    nominal_position,
    roll_rate_channel,
    step_output,
)
from mcas.blocks.filters import DiscreteFilter, highpass_2nd_polys
from mcas.errors import McatuneError
from mcas.kernels import clg as kernel
from mcas.motion import MCAOutput, Target
from mcas.plant.profile import PlantProfile

ADSK_ASSUMPTIONS: tuple[str, ...] = (
    "ADSK: fminunc per step replaced by one Gauss-Newton step per sample on the instantaneous cost "
    "eq. 4.19 (sensitivities of the trapezoidal alpha-channel recursion, step fraction adapt_step), "
    "adapted K, zeta, omega_n clipped to [K_min, K_max], [zeta_min, zeta_max], [omega_n_min, omega_n_max]",
    "ADSK: the complementary low-pass LPa_alpha = 1 - HPa_alpha(t) is realised as f_y minus the adapted "
    "HPa_alpha applied to f_y (same time-varying parameters as the alpha channel)",
    "ADSK: R and z channels fixed as in CLG (thesis 5.4.2); only the alpha channel adapts",
)


class ADSKParameterError(McatuneError):
    """Inconsistent ADSK parameters; the message names the field."""


@dataclass(frozen=True)
class ADSKParams(CLGParams):
    """ADSK parameters: the CLG fields (α channel = initial values K0, ζ0, ω_n0, and ω_b) + Tab. B.6 weights.

    Defaults = our tuned preset (MF ≥ 14 at k = 0.4); the thesis values are the ``thesis`` preset.
    The α-channel fields are redeclared only for their ADSK defaults and meaning (initial values).
    """

    alpha_k: float = param(1.0, "-", (0.5, 1.0), "initial α-channel HP₂ gain K0", limits=(0.0, 2.0))
    alpha_omega_n: float = param(0.4, "rad/s", (0.01, 3.0), "initial α-channel natural frequency ω_n0",
                                 log=True, limits=(1e-6, math.inf))
    alpha_zeta: float = param(0.6, "-", (0.1, 5.0), "initial α-channel damping ζ0", limits=(1e-6, math.inf))
    alpha_omega_b: float = param(0.1, "rad/s", (0.01, 10.0), "α-channel HP₁ break frequency ω_b (fixed)",
                                 log=True)
    w_a: float = param(0.6, "s⁴", (0.01, 1000.0), "weight of the acceleration error ξ̈_F − ξ̈_HP", log=True)
    w_v: float = param(30.0, "s²", (0.01, 1000.0), "weight of the α-channel velocity ξ̇_HP", log=True)
    w_s: float = param(2.0, "-", (0.01, 1000.0), "weight of the α-channel position ξ_HP (washout)", log=True)
    w_k: float = param(10.0, "-", (0.01, 1000.0), "weight of K − K0", log=True, limits=(1e-12, math.inf))
    w_zeta: float = param(65.0, "-", (0.01, 1000.0), "weight of ζ − ζ0", log=True, limits=(1e-12, math.inf))
    w_omega: float = param(75.0, "s²", (0.01, 1000.0), "weight of ω_n − ω_n0", log=True,
                           limits=(1e-12, math.inf))
    adapt_step: float = param(0.5, "-", (0.0, 1.0), "fraction of the Gauss-Newton step taken per sample "
                              "(0 freezes the parameters: CLG)", limits=(0.0, 1.0))
    K_min: float = param(0.99, "-", (0.0, 1.0), "lower bound of the adapted gain K", limits=(0.0, 2.0))
    K_max: float = param(1.0, "-", (0.5, 2.0), "upper bound of the adapted gain K", limits=(0.0, 2.0))
    zeta_min: float = param(0.5, "-", (0.05, 2.0), "lower bound of the adapted damping ζ",
                            limits=(1e-6, math.inf))
    zeta_max: float = param(3.0, "-", (0.5, 10.0), "upper bound of the adapted damping ζ",
                            limits=(1e-6, math.inf))
    omega_n_min: float = param(0.15, "rad/s", (0.001, 1.0), "lower bound of the adapted ω_n "
                               "(the thesis restricted the natural frequency)", log=True,
                               limits=(1e-6, math.inf))
    omega_n_max: float = param(1.0, "rad/s", (0.01, 3.0), "upper bound of the adapted ω_n", log=True,
                               limits=(1e-6, math.inf))

    def __post_init__(self) -> None:
        for name, init in (("K", "alpha_k"), ("zeta", "alpha_zeta"), ("omega_n", "alpha_omega_n")):
            lo, hi, v = getattr(self, f"{name}_min"), getattr(self, f"{name}_max"), getattr(self, init)
            if not lo <= hi:
                raise ADSKParameterError(f"{name}_min = {lo} must not exceed {name}_max = {hi}", field="ADSK")
            if not lo <= v <= hi:
                raise ADSKParameterError(f"initial value {init} = {v} outside its adaptation bounds "
                                         f"[{name}_min, {name}_max] = [{lo}, {hi}]", field="ADSK")


AdskSample = tuple[ClgRow, float, float, float, float]
"""(CLG row, K, ζ, ω_n used for this sample, instantaneous cost J of eq. 4.19)."""


def adsk_coefficients(p: ADSKParams, Ts: float) -> np.ndarray:
    """The ``mcas.kernels.clg.ADSK_COEF`` vector: initial α parameters, weights, step, bounds, HP₁."""
    return np.array([p.alpha_k, p.alpha_zeta, p.alpha_omega_n, p.w_a, p.w_v, p.w_s, p.w_k, p.w_zeta,
                     p.w_omega, p.adapt_step, p.K_min, p.zeta_min, p.omega_n_min, p.K_max, p.zeta_max,
                     p.omega_n_max, *first_order_highpass(p.alpha_omega_b, Ts)])


def adsk_recursion(p: ADSKParams, Ts: float, R0: float, z0: float) -> Generator[AdskSample, tuple, None]:
    """ADSK per sample: send ``(f_y, phi_hp)``, receive ``(row, K, ζ, ω_n, J)``; prime with ``next()``.

    Runs the CLG recursion with the current α-channel parameters, then adapts them (eq. 4.19):
    ``mcas.kernels.clg.adsk_step``, the step ``run`` loops over.
    """
    c, ca = clg_coefficients(p, Ts, R0, z0), adsk_coefficients(p, Ts)
    st = np.zeros(len(kernel.CLG_STATE))
    sa = np.zeros(len(kernel.ADSK_STATE))
    sa[4:7] = ca[0:3]
    row, used = np.empty(len(HISTORY)), np.empty(4)
    step = kernel.adsk_step
    out: AdskSample = ((), p.alpha_k, p.alpha_zeta, p.alpha_omega_n, 0.0)
    while True:
        f, phi_hp = yield out
        step(sa, st, c, ca, f, phi_hp, row, used)
        out = (tuple(row.tolist()), *used.tolist())


def run(target: Target, p: ADSKParams, plant: PlantProfile | None = None) -> MCAOutput:
    """Whole-track ADSK: vectorised HPω channel, then the adaptive per-sample recursion."""
    Ts = target.Ts
    f_y = np.asarray(target.f_y, dtype=float)
    phi_hp, phi_dot_hp = roll_rate_channel(target.omega_x, p, Ts)
    rows, adapted = kernel.adsk_run(f_y, phi_hp, clg_coefficients(p, Ts, *nominal_position(plant)),
                                    adsk_coefficients(p, Ts))
    internals = {"K": adapted[0], "zeta": adapted[1], "omega_n": adapted[2], "J_ADSK": adapted[3]}
    return assemble_output(target, rows, phi_dot_hp, internals, CLG_ASSUMPTIONS + ADSK_ASSUMPTIONS)


class ADSKStepper:
    """Sample-by-sample ADSK for a real-time loop; equals ``run`` to 1e-12.

    ``last`` holds the latest (CLG row, K, ζ, ω_n, J).
    """

    def __init__(self, p: ADSKParams, Ts: float, plant: PlantProfile | None = None):
        self.p, self.Ts = p, Ts
        self._hpw_flt = DiscreteFilter.from_polys(*highpass_2nd_polys(p.hpw_omega_n, p.hpw_zeta), Ts)
        self._R0, self._z0 = nominal_position(plant)
        self.reset()

    def reset(self) -> None:
        self._hpw = self._hpw_flt.stepper()
        self._rec = adsk_recursion(self.p, self.Ts, self._R0, self._z0)
        next(self._rec)
        self._phi_hp = 0.0
        self._phi_lm = 0.0
        self.last: AdskSample | tuple = ()

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        w_hp = self._hpw.step(omega_x)
        self._phi_hp += self.Ts * w_hp
        self.last = self._rec.send((f_y, self._phi_hp))
        return step_output(self.last[0], w_hp, self, self.Ts)


ADAPTED = ("K", "zeta", "omega_n")
"""Names of the adapted α-channel parameters (histories in ``MCAOutput.internals``)."""

SPEC = MCASpec(name="ADSK", family="hybrid classical-adaptive washout", thesis="4.2.2, eq. 4.18-4.19",
               params_type=ADSKParams, run=run, stepper=ADSKStepper,
               description="CLG with the α channel's HP₂ gain K, damping ζ and natural frequency ω_n "
                           "adapted every sample by a Gauss-Newton step on the cost of eq. 4.19",
               uses_plant=True)
