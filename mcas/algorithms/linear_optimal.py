"""Shared machinery of the linear optimal washout MCAs OpS, OpRN, OpT, OpTYM (thesis 4.3, SPEC §4).

An MCA of this family is a ``WashoutStructure`` (vestibular model, input/output order, simulator
states x_c, Sivan or Telban layout) plus a weight set.  ``design`` builds the augmented system and
solves the Riccati equation (``mcas.blocks.riccati``); the washout filters W(s) — a continuous
state-space realisation — are discretised (``mcas.blocks.state_space``, bilinear by default) and
run over the track, or sample by sample by ``WashoutStepper`` (same recursion, equal to 1e-12).

Vehicle input u_V from the scaled target (small angles, f = a + g·φ, eq. 4.39 with r_Sz = 0):
φ_V = Σ Ts·k·ω_Vx (forward rectangular integration, as CLRN), a_Vy = k·f_Vy − g·φ_V; φ̇_V = k·ω_Vx.
Simulator output: u_S = W u_V.  With φ_S in u_S (OpS, OpRN) φ̇_S is its backward difference; with
φ̇_S in u_S (OpT, OpTYM, Fig. 4.8) it is clipped to the tilt-rate limit and integrated to φ_S by
the same rectangular rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mcas.algorithms.base import MCASpec, StepOutput
from mcas.blocks.nonlinear_scale import ASSUMPTIONS as SCALE_ASSUMPTIONS
from mcas.blocks.nonlinear_scale import nonlinear_scale
from mcas.blocks.riccati import (
    WashoutSolution,
    simulator_states,
    sivan_problem,
    solve_washout,
    telban_problem,
)
from mcas.blocks.state_space import DISCRETISATION, DiscreteStateSpace
from mcas.blocks.vestibular import vestibular_model
from mcas.errors import McatuneError
from mcas.motion import G, MCAOutput, Target

OMEGA_TH = float(np.deg2rad(6.0))
"""Rotational threshold ω_th = 6°/s (Tab. 5.9): default tilt-rate limit of Fig. 4.8."""


@dataclass(frozen=True)
class WashoutStructure:
    """What distinguishes OpS / OpRN / OpT / OpTYM besides the weights (Tab. B.1-B.3)."""

    name: str
    vestibular: str
    layout: str                      # "sivan" (eq. 4.30) or "telban" (eq. 4.51)
    inputs: tuple[str, str]          # u order: names among a_y, phi, phi_dot
    outputs: tuple[str, str]         # e order: ("f", "omega") or ("omega", "f")
    xc: tuple[str, ...]              # simulator states x_c (Tab. B.3)
    rc_fields: tuple[str, ...]       # parameter names weighting x_c, in x_c order
    rotates_about_ee: bool = False   # OpT/OpTYM: K_S at the EE, r_Sz below the head (eq. 4.39)
    discretisation: str = DISCRETISATION

    @property
    def rate_input(self) -> bool:
        return "phi_dot" in self.inputs


def _get(p: object, name: str, default: float) -> float:
    return float(getattr(p, name, default))


def design(structure: WashoutStructure, p: object) -> WashoutSolution:
    """Riccati design of W(s) for the weights in ``p`` (fields q1, q2, r1, r2, rc*, gamma1, gamma2,
    zero_star, and r_Sz for the structures rotating about the EE)."""
    r_Sz = _get(p, "r_Sz", 0.0) if structure.rotates_about_ee else 0.0
    vest = vestibular_model(structure.vestibular).state_space(structure.inputs, structure.outputs, r_Sz=r_Sz)
    A_c, B_c = simulator_states(structure.xc, structure.inputs, _get(p, "zero_star", 1e-5))
    q = (_get(p, "q1", 0.0), _get(p, "q2", 0.0))
    r = (_get(p, "r1", 0.0), _get(p, "r2", 0.0))
    rc = tuple(_get(p, f, 0.0) for f in structure.rc_fields)
    gam = (_get(p, "gamma1", 0.0), _get(p, "gamma2", 0.0))
    build = sivan_problem if structure.layout == "sivan" else telban_problem
    try:
        problem = build(vest, A_c, B_c, gam, q, r, rc)
        return solve_washout(problem)
    except McatuneError as exc:
        raise McatuneError(f"{structure.name}: {exc}") from None


def discrete_filters(structure: WashoutStructure, p: object, Ts: float) -> DiscreteStateSpace:
    """W(s) discretised at the track's sample time."""
    return DiscreteStateSpace.from_continuous(design(structure, p).W_matrices, Ts,
                                              method=structure.discretisation)


def _scaled_f(structure: WashoutStructure, p: object, f_y: np.ndarray | float) -> np.ndarray | float:
    if not hasattr(p, "scale_a_max"):
        return f_y
    return nonlinear_scale(f_y, p.scale_s0, p.scale_s1, p.scale_a_max, p.scale_b_max)


def vehicle_inputs(structure: WashoutStructure, p: object, target: Target) -> np.ndarray:
    """u_V (N×2) in the structure's input order from the scaled target."""
    Ts = target.Ts
    omega = np.asarray(target.omega_x, float)
    phi_V = np.cumsum(Ts * omega)
    a_V = np.asarray(_scaled_f(structure, p, target.f_y), float) - G * phi_V
    cols = {"a_y": a_V, "phi": phi_V, "phi_dot": omega}
    return np.column_stack([cols[name] for name in structure.inputs])


def assumptions(structure: WashoutStructure, p: object) -> tuple[str, ...]:
    out = [
        f"{structure.name}: W(s) realised as the closed-loop state space of eq. "
        f"{'4.34' if structure.layout == 'sivan' else '4.53'} (no polynomial expansion), discretised by "
        f"'{structure.discretisation}' and run from rest",
        f"{structure.name}: vehicle input u_V = {list(structure.inputs)}; phi_V = rectangular integral of "
        "k*omega_Vx, a_Vy = k*f_Vy - g*phi_V (small angles, f = a + g*phi)",
        f"{structure.name}: vestibular model '{structure.vestibular}' (Tab. B.1/B.2); sign of g as in "
        "eq. 4.39 (f = a + g*phi), i.e. the -g of eq. 4.29/4.36 is Sivan's frame convention",
        f"{structure.name}: 0* = {_get(p, 'zero_star', 1e-5):g} on the diagonal of A_c (eq. 4.29)",
        f"{structure.name}: white-noise filter C_n = I, so W maps u_V (= x_n) to u_S",
    ]
    if structure.layout == "sivan":
        out.append(f"{structure.name}: the vehicle's x_c states of eq. 4.26 are dropped from the design "
                   "(outside the cost, zero gain; kept they make the CARE unsolvable)")
    if structure.rate_input:
        out.append(f"{structure.name}: phi_dot_S clipped to the tilt-rate limit "
                   f"{_get(p, 'tilt_rate_limit', OMEGA_TH):.4g} rad/s and integrated (rectangular) to phi_S "
                   "(Fig. 4.8)")
    if structure.rotates_about_ee:
        out.append(f"{structure.name}: otolith state space rebuilt from eq. 4.38-4.41 with int(u1) as an "
                   "extra state (eq. 4.43-4.44 lost); r_Sz terms signed as eq. 4.39 gives them, "
                   "c = G_O r_Sz (B0+B1-A0), d = G_O (g + r_Sz B0 B1), feedthrough -G_O r_Sz on u1 "
                   "(eq. 4.45 prints 'B0 + B0' and opposite r_Sz signs)")
        out.extend(SCALE_ASSUMPTIONS)
    return tuple(out)


def run(structure: WashoutStructure, target: Target, p: object) -> MCAOutput:
    """Whole-track run of a linear optimal washout MCA (vectorised)."""
    Ts = target.Ts
    W = discrete_filters(structure, p, Ts)
    u_V = vehicle_inputs(structure, p, target)
    u_S, x = W.run(u_V, return_states=True)
    col = {name: j for j, name in enumerate(structure.inputs)}
    a_Sy = u_S[:, col["a_y"]]
    internals = {"phi_V": u_V[:, col["phi"]] if "phi" in col else np.cumsum(Ts * u_V[:, col["phi_dot"]])}
    if structure.rate_input:
        lim = _get(p, "tilt_rate_limit", OMEGA_TH)
        phi_dot_W = u_S[:, col["phi_dot"]]
        phi_dot = np.clip(phi_dot_W, -lim, lim)
        phi = np.cumsum(Ts * phi_dot)
        internals["phi_dot_W"] = phi_dot_W
    else:
        phi = u_S[:, col["phi"]]
        phi_dot = np.diff(phi, prepend=0.0) / Ts
    rc = (0.0, _get(p, "r_Sz", 0.0)) if structure.rotates_about_ee else (0.0, 0.0)
    return MCAOutput(t=target.t, a_Sy=a_Sy, phi=phi, phi_dot=phi_dot, rotation_centre=rc,
                     internals=internals, assumptions=assumptions(structure, p))


class WashoutStepper:
    """Sample-by-sample linear optimal washout; equals ``run`` to 1e-12."""

    def __init__(self, structure: WashoutStructure, p: object, Ts: float):
        self.structure, self.p, self.Ts = structure, p, Ts
        self._W = discrete_filters(structure, p, Ts).stepper()
        self._col = {name: j for j, name in enumerate(structure.inputs)}
        self._lim = _get(p, "tilt_rate_limit", OMEGA_TH)
        self.reset()

    def reset(self) -> None:
        self._W.reset()
        self._phi_V = 0.0
        self._phi = 0.0

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput:
        Ts = self.Ts
        self._phi_V += Ts * omega_x
        a_V = float(_scaled_f(self.structure, self.p, f_y)) - G * self._phi_V
        vals = {"a_y": a_V, "phi": self._phi_V, "phi_dot": omega_x}
        u_S = self._W.step(np.array([vals[name] for name in self.structure.inputs]))
        a = float(u_S[self._col["a_y"]])
        if self.structure.rate_input:
            phi_dot = min(self._lim, max(-self._lim, float(u_S[self._col["phi_dot"]])))
            self._phi += Ts * phi_dot
            return StepOutput(a_Sy=a, phi=self._phi, phi_dot=phi_dot)
        phi = float(u_S[self._col["phi"]])
        phi_dot = (phi - self._phi) / Ts
        self._phi = phi
        return StepOutput(a_Sy=a, phi=phi, phi_dot=phi_dot)



@dataclass(frozen=True)
class WashoutMCA:
    """One MCA of the family: ``run``, ``stepper`` and ``design`` of its structure, and its registry entry."""

    structure: WashoutStructure

    def run(self, target: Target, p: object) -> MCAOutput:
        """Whole-track run (W(s) of eq. 4.34 / 4.53 as a discrete state-space recursion)."""
        return run(self.structure, target, p)

    def stepper(self, p: object, Ts: float) -> WashoutStepper:
        """Sample-by-sample run (equals ``run`` to 1e-12)."""
        return WashoutStepper(self.structure, p, Ts)

    def design(self, p: object) -> WashoutSolution:
        """F, P and W(s) of one parameter set (the Riccati design of eq. 4.30-4.34 / 4.51-4.53)."""
        return design(self.structure, p)

    def spec(self, params_type: type, thesis: str, description: str) -> MCASpec:
        return MCASpec(name=self.structure.name, family="linear optimal washout", thesis=thesis,
                       params_type=params_type, run=self.run, stepper=self.stepper, description=description)
