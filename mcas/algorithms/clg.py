"""CLG — classical washout in cylindrical coordinates (Giordano et al. 2010; thesis 4.1.2, eq. 4.4-4.12,
Fig. 4.2, Tab. B.4).

The Robocoaster reproduces lateral acceleration by moving the head on a circle about Z_0, so the
washout runs in the cylindrical coordinates ξ = [R, α, z] of the head (eq. 4.4):

1. the scaled vehicle acceleration ᵛa_V = (0, k·f_Vy, 0) (roll/sway problem, K_V ≡ K_S) is expressed
   in the washout frame K_W through the cabin tilt β_W = (φ, θ, 0) and converted by C(ξ) = diag(1, 1/R, 1)
   to ξ̈_in (eq. 4.5);
2. each channel i ∈ {R, α, z} high-passes it with HPa_i = k_i · s/(s + ω_b,i) · s²/(s² + 2ζ_iω_n,i s + ω_n,i²)
   (eq. 4.6; the gain k_i is the thesis's "gain of the high-pass filter", eq. 4.18) and integrates it
   twice to ξ̇, ξ about the nominal head position (R0, 0, z0);
3. the inertial compensator gives the centripetal and Coriolis accelerations ᵂa_IN = [−Rα̇², 2Ṙα̇, 0]
   (eq. 4.8), felt in K_S;
4. the tilt coordinator carries ˢa_T = ˢa_LP − ˢa_IN (eq. 4.9), ˢa_LP = LPa(ᵛa_V) with the complementary
   LPa = 1 − HPa (eq. 4.10): φ_T = asin(a_Ty/(g cos θ_T)), θ_T = −asin(a_Tx/g) (eq. 4.11) — the pitch
   tilt compensates the centripetal term, so CLG hands the plant its own θ;
5. both tilts are rate-limited ("Rate Limit" block), the roll rate k·ω_Vx goes through HPω (eq. 4.12) and
   is integrated; β_W = β_lm + β_HP (small angles), ψ_S = α.

The loop is sequential by nature (C(ξ) divides by the current R, the frame transform and the inertial
compensator feed the tilt back), so ``run`` is the same per-sample recursion as the stepper, a compiled
kernel (``mcas.kernels.clg``); the independent linear parts (LPa on the input, HPω channel) are
vectorised.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput, param
from mcas.blocks.filters import (
    DiscreteFilter,
    Polys,
    complementary,
    highpass_2nd_polys,
    highpass_3rd,
    highpass_3rd_polys,
)
from mcas.errors import McatuneError
from mcas.kernels import clg as kernel
from mcas.motion import CylindricalMotion, MCAOutput, Target
from mcas.plant.profile import PlantProfile

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

OMEGA_TH = float(np.deg2rad(6.0))

CLG_ASSUMPTIONS: tuple[str, ...] = (
    "CLG: HPa_i = k_i*HP1*HP2 discretised by the bilinear (Tustin) transform, the double integration "
    "xi_ddot -> xi_dot -> xi by the trapezoidal rule (the same transform)",
    "CLG: roll/sway problem: vehicle acceleration a_V = (0, k*f_Vy, 0) with K_V = K_S, rotated into the "
    "washout frame K_W by the cabin tilt (phi, theta) of the previous sample (causal, no algebraic loop); "
    "a_Vx = a_Vz = 0 so LPa_R and LPa_z carry nothing",
    "CLG: inertial accelerations (eq. 4.8) expressed in K_S with the previous sample's tilt; "
    "phi_T uses the unlimited theta_T (eq. 4.11 as printed)",
    "CLG: nominal head position R0 = PlantProfile.head_radius, z0 = PlantProfile.head_height "
    "(default profile unless a plant is passed to run)",
    "CLG: roll-rate channel HPw integrated by backward Euler (cumulative sum), as CLRN",
    "CLG: roll and pitch tilt-rate limits default to omega_th = 6 deg/s (Fig. 4.2 'Rate Limit'; "
    "values not in Tab. B.4); channel gains k_i default to 1 (not in Tab. B.4)",
)


@dataclass(frozen=True)
class CLGParams:
    """CLG parameters (Tab. B.4 names per channel; defaults = our tuned preset, MF ≥ 14 at k = 0.4)."""

    alpha_k: float = param(1.0, "-", (0.3, 1.0), "α-channel HPa gain k_α", limits=(0.0, 2.0))
    alpha_omega_n: float = param(0.25, "rad/s", (0.001, 3.0), "α-channel natural frequency ω_n,α",
                                 log=True, limits=(1e-6, math.inf))
    alpha_zeta: float = param(0.8, "-", (0.1, 5.0), "α-channel damping ζ_α", limits=(1e-6, math.inf))
    alpha_omega_b: float = param(0.2, "rad/s", (0.01, 10.0), "α-channel break frequency ω_b,α", log=True)
    R_k: float = param(1.0, "-", (0.0, 1.0), "R-channel HPa gain k_R", limits=(0.0, 2.0))
    R_omega_n: float = param(0.6, "rad/s", (0.01, 10.0), "R-channel natural frequency ω_n,R", log=True,
                             limits=(1e-6, math.inf))
    R_zeta: float = param(1.0, "-", (0.1, 5.0), "R-channel damping ζ_R", limits=(1e-6, math.inf))
    R_omega_b: float = param(20.0, "rad/s", (0.1, 100.0), "R-channel break frequency ω_b,R", log=True)
    z_k: float = param(1.0, "-", (0.0, 1.0), "z-channel HPa gain k_z", limits=(0.0, 2.0))
    z_omega_n: float = param(0.6, "rad/s", (0.01, 10.0), "z-channel natural frequency ω_n,z", log=True,
                             limits=(1e-6, math.inf))
    z_zeta: float = param(1.0, "-", (0.1, 5.0), "z-channel damping ζ_z", limits=(1e-6, math.inf))
    z_omega_b: float = param(20.0, "rad/s", (0.1, 100.0), "z-channel break frequency ω_b,z", log=True)
    hpw_omega_n: float = param(1.0, "rad/s", (0.01, 10.0), "HPω natural frequency (roll-rate channel)",
                               log=True, limits=(1e-6, math.inf))
    hpw_zeta: float = param(1.0, "-", (0.1, 3.0), "HPω damping (roll-rate channel)", limits=(1e-6, math.inf))
    roll_rate_limit: float = param(OMEGA_TH, "rad/s", (0.01, 0.5), "roll tilt-rate limit (= ω_th)",
                                   limits=(1e-9, math.inf))
    pitch_rate_limit: float = param(OMEGA_TH, "rad/s", (0.01, 0.5), "pitch tilt-rate limit (= ω_th)",
                                    limits=(1e-9, math.inf))

    def channel(self, name: str) -> tuple[float, float, float, float]:
        """(k, ω_n, ζ, ω_b) of channel ``name`` ∈ {"R", "alpha", "z"}."""
        return (getattr(self, f"{name}_k"), getattr(self, f"{name}_omega_n"),
                getattr(self, f"{name}_zeta"), getattr(self, f"{name}_omega_b"))


def channel_highpass(k: float, omega_n: float, zeta: float, omega_b: float) -> control.TransferFunction:
    """HPa_i(s) = k_i · s²/(s² + 2ζ_iω_n,i s + ω_n,i²) · s/(s + ω_b,i)  (eq. 4.6, 4.18)."""
    return k * highpass_3rd(omega_n, zeta, omega_b)


def channel_lowpass(k: float, omega_n: float, zeta: float, omega_b: float) -> control.TransferFunction:
    """LPa_i(s) = 1 − HPa_i(s)  (eq. 4.10): DC gain 1, together with HPa_i exactly the identity."""
    return complementary(channel_highpass(k, omega_n, zeta, omega_b))


def channel_lowpass_polys(k: float, omega_n: float, zeta: float, omega_b: float) -> Polys:
    """LPa_i = 1 − HPa_i (eq. 4.10) as (numerator, denominator): (a(s) − k·b(s)) / a(s)."""
    num, den = highpass_3rd_polys(omega_n, zeta, omega_b)
    return np.polysub(den, k * num), den


hp2_trapezoid_step = kernel.hp2_trapezoid_step
"""One trapezoidal step of HP₂ integrated twice (eq. 4.18), see ``mcas.kernels.clg``."""


def first_order_highpass(omega_b: float, Ts: float) -> tuple[float, float, float]:
    """Bilinear HP₁(z) = b0(1 − z⁻¹)/(1 + a1 z⁻¹) of s/(s + ω_b) (eq. 4.6, 4.18) as (b0, b1, a1).

    Closed form of s → (2/Ts)(z − 1)/(z + 1): b0 = −b1 = 2/(2 + ω_b Ts), a1 = (ω_b Ts − 2)/(ω_b Ts + 2),
    the coefficients ``DiscreteFilter.bilinear`` gives (tested), without its ~1 ms design cost.
    """
    d = 2.0 + omega_b * Ts
    return 2.0 / d, -2.0 / d, (omega_b * Ts - 2.0) / d


ClgRow = tuple[float, ...]
"""One sample of ``clg_recursion``: the values named in ``HISTORY``."""

HISTORY = ("R", "R_dot", "R_ddot", "alpha", "alpha_dot", "alpha_ddot", "z", "z_dot", "z_ddot",
           "phi", "theta", "phi_lm", "phi_T", "theta_T", "alpha_u")
"""Names of the per-sample values yielded by ``clg_recursion`` (``alpha_u`` = HP₁ output ξ̈_F,α)."""


def clg_coefficients(p: CLGParams, Ts: float, R0: float, z0: float) -> np.ndarray:
    """The ``mcas.kernels.clg.CLG_COEF`` vector: fixed R/z channel filters, the three HP₁, rate limits."""
    if not R0 > 0.0:
        raise McatuneError(f"nominal head radius R0 must be > 0, got {R0!r}", field="CLG")
    if not (p.roll_rate_limit > 0 and p.pitch_rate_limit > 0):
        raise McatuneError(f"rate limiter: rate must be > 0, got {p.roll_rate_limit!r}, "
                           f"{p.pitch_rate_limit!r}")
    kR, wR, zR, bR = p.channel("R")
    kZ, wZ, zZ, bZ = p.channel("z")
    return np.array([0.5 * Ts, kR, wR, zR, *first_order_highpass(bR, Ts),
                     *first_order_highpass(p.alpha_omega_b, Ts), kZ, wZ, zZ, *first_order_highpass(bZ, Ts),
                     p.roll_rate_limit * Ts, p.pitch_rate_limit * Ts, R0, z0])


def clg_recursion(p: CLGParams, Ts: float, R0: float, z0: float) -> Generator[ClgRow, tuple, None]:
    """The coupled per-sample part of CLG (eq. 4.5-4.11) as a generator, from the neutral state.

    Send ``(f_y, a_lp_y, phi_hp, K_α, ζ_α, ω_n,α)`` — the scaled lateral acceleration, its low-pass
    part LPa·f_y, the roll-rate channel's angle φ_HP of the same sample and the α channel's HP₂
    parameters — and receive the sample's ``HISTORY`` values.  Each channel i ∈ {R, α, z}: HP₁
    (bilinear, direct form II transposed as ``DiscreteFilter``), then ``hp2_trapezoid_step``; then
    the inertial compensator (eq. 4.8), the tilt coordinator (eq. 4.9, 4.11) and the two rate
    limiters: ``mcas.kernels.clg.clg_step``, the step ``run`` loops over.  Prime it with ``next()``.
    """
    c = clg_coefficients(p, Ts, R0, z0)
    st = np.zeros(len(kernel.CLG_STATE))
    buf = np.empty(len(HISTORY))
    step = kernel.clg_step
    row: ClgRow = ()
    while True:
        f, a_lp, phi_hp, K, zeta, omega_n = yield row
        step(st, c, f, a_lp, phi_hp, K, zeta, omega_n, buf)
        row = tuple(buf.tolist())


def nominal_position(plant: PlantProfile | None) -> tuple[float, float]:
    """Nominal head radius and height (R0, z0) of the plant (default profile when None)."""
    plant = PlantProfile() if plant is None else plant
    return plant.head_radius, plant.head_height


def roll_rate_channel(omega_x: np.ndarray, p: CLGParams, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """HPω channel (eq. 4.12): φ̇_HP = HPω·k·ω_Vx and its backward-Euler integral φ_HP."""
    hpw = DiscreteFilter.from_polys(*highpass_2nd_polys(p.hpw_omega_n, p.hpw_zeta), Ts)
    phi_dot_hp = hpw.run(np.asarray(omega_x, dtype=float))
    return np.cumsum(Ts * phi_dot_hp), phi_dot_hp


def assemble_output(target: Target, hist: np.ndarray, phi_dot_hp: np.ndarray,
                    internals: dict[str, np.ndarray], assumptions: tuple[str, ...]) -> MCAOutput:
    """MCAOutput with the cylindrical head motion from the stacked ``clg_recursion`` rows."""
    h = dict(zip(HISTORY, hist, strict=True))
    Ts = target.Ts
    a_Sy = h["R"] * h["alpha_ddot"] + 2.0 * h["R_dot"] * h["alpha_dot"]  # e_α part of eq. 4.7
    phi_dot = np.diff(h["phi_lm"], prepend=0.0) / Ts + phi_dot_hp
    cyl = CylindricalMotion(R=h["R"], alpha=h["alpha"], z=h["z"], theta=h["theta"],
                            R_dot=h["R_dot"], R_ddot=h["R_ddot"], alpha_dot=h["alpha_dot"],
                            alpha_ddot=h["alpha_ddot"], z_dot=h["z_dot"], z_ddot=h["z_ddot"])
    internals = {"phi_T": h["phi_T"], "theta_T": h["theta_T"], "phi_lm": h["phi_lm"], **internals}
    return MCAOutput(t=target.t, a_Sy=a_Sy, phi=h["phi"], phi_dot=phi_dot, rotation_centre=(0.0, 0.0),
                     cylindrical=cyl, internals=internals, assumptions=assumptions)


def run(target: Target, p: CLGParams, plant: PlantProfile | None = None) -> MCAOutput:
    """Whole-track CLG: vectorised LPa and HPω channels, then the coupled per-sample recursion."""
    Ts = target.Ts
    f_y = np.asarray(target.f_y, dtype=float)
    a_lp_y = DiscreteFilter.from_polys(*channel_lowpass_polys(*p.channel("alpha")), Ts).run(f_y)
    phi_hp, phi_dot_hp = roll_rate_channel(target.omega_x, p, Ts)
    c = clg_coefficients(p, Ts, *nominal_position(plant))
    rows = kernel.clg_run(f_y, a_lp_y, phi_hp, p.alpha_k, p.alpha_zeta, p.alpha_omega_n, c)
    return assemble_output(target, rows, phi_dot_hp, {"a_LP_y": a_lp_y}, CLG_ASSUMPTIONS)


class CLGStepper:
    """Sample-by-sample CLG for a real-time loop; equals ``run`` to 1e-12.

    ``last`` holds the full ``HISTORY`` row of the latest step (R, α, z, θ ... for the plant).
    """

    def __init__(self, p: CLGParams, Ts: float, plant: PlantProfile | None = None):
        self.p, self.Ts = p, Ts
        self._lp_flt = DiscreteFilter.from_polys(*channel_lowpass_polys(*p.channel("alpha")), Ts)
        self._hpw_flt = DiscreteFilter.from_polys(*highpass_2nd_polys(p.hpw_omega_n, p.hpw_zeta), Ts)
        self._R0, self._z0 = nominal_position(plant)
        self.reset()

    def reset(self) -> None:
        self._lp = self._lp_flt.stepper()
        self._hpw = self._hpw_flt.stepper()
        self._rec = clg_recursion(self.p, self.Ts, self._R0, self._z0)
        next(self._rec)
        self._phi_hp = 0.0
        self._phi_lm = 0.0
        self.last: ClgRow = ()

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        p = self.p
        w_hp = self._hpw.step(omega_x)
        self._phi_hp += self.Ts * w_hp
        row = self._rec.send((f_y, self._lp.step(f_y), self._phi_hp,
                              p.alpha_k, p.alpha_zeta, p.alpha_omega_n))
        self.last = row
        return step_output(row, w_hp, self, self.Ts)


def step_output(row: ClgRow, w_hp: float, state, Ts: float) -> StepOutput:
    """StepOutput of one ``HISTORY`` row: a_Sy = Rα̈ + 2Ṙα̇ (eq. 4.7), φ_S and φ̇_S (as ``run``).

    ``state._phi_lm`` holds the previous rate-limited roll tilt and is updated.
    """
    R, R_dot, _, _, alpha_dot, alpha_ddot = row[:6]
    phi, phi_lm = row[9], row[11]
    phi_dot = (phi_lm - state._phi_lm) / Ts + w_hp
    state._phi_lm = phi_lm
    return StepOutput(a_Sy=R * alpha_ddot + 2.0 * R_dot * alpha_dot, phi=phi, phi_dot=phi_dot)


SPEC = MCASpec(name="CLG", family="classical washout (cylindrical)", thesis="4.1.2, eq. 4.4-4.12",
               params_type=CLGParams, run=run, stepper=CLGStepper,
               description="Giordano classical washout in cylindrical coordinates R, α, z: 3rd-order HPa "
                           "per channel, inertial (centripetal/Coriolis) compensator, complementary LPa "
                           "tilt coordination in roll and pitch, tilt-rate limit",
               uses_plant=True)
