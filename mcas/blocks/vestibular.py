"""Vestibular models of the optimal washout filters (thesis eq. 4.24-4.25, 4.37-4.50; Tab. B.1, B.2).

One swappable component: an ``OtolithModel`` (lateral specific force f_y -> perceived f̂_y)
and a ``CanalModel`` (roll rate ω_x -> perceived ω̂_x), combined into a ``VestibularModel``
whose ``state_space`` is a continuous python-control ``StateSpace`` with named inputs,
outputs and states, ready for the Riccati design of ``mcas.blocks.riccati``.

Transfer functions (perceived quantities in threshold units):

* otolith, first order (Sivan, Reid-Nahon, eq. 4.25):  G_O (s + A0) / (s + B0);
* otolith, second order (Telban, Young-Meiry, eq. 4.38): G_O (s + A0) / ((s + B0)(s + B1));
* canal, "sivan" gain form (eq. 4.24):  G_S s / ((τ1 s + 1)(τ2 s + 1));
* canal, "telban" gain form (eq. 4.37): G_S τ1 s (τa s)(1 + τL s) / ((τ1 s + 1)(τ2 s + 1)(τa s + 1)),
  each of the factors in τ2, τa, τL present only when the model has it (OpT drops τ2 and τL,
  eq. 4.49).

Specific force of the simulator (small angles, eq. 4.39):  f_y = a_y + g·φ − r_Sz·φ̈.
Sign convention: f_y = a_y + g·φ as in eq. 3.8-3.9 / 4.39 and ``mcas.motion`` (eq. 4.29 and 4.36
print −g: Sivan's frame convention for φ; with our convention the returned tilt has the sign
the plant expects).

Realisation: every organ is written in the observable canonical form that eq. 4.29, 4.36 and
4.47 print (A with the negated denominator coefficients in the first column, C = [1, 0, ...],
D the leading numerator coefficient); ``observable_canonical`` reproduces those printed matrices.
With the roll-rate input φ̇ (OpT, OpTYM: u_S = [φ̇_S, a_Sy]) the otolith needs φ = ∫φ̇: it gets
∫u1 as an extra state (eq. 4.40-4.45; eq. 4.43-4.44 are lost in the thesis and rebuilt so).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from mcas.errors import McatuneError
from mcas.motion import G

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

ROTATION_INPUTS = ("phi", "phi_dot")
"""Rotational input of the vestibular system: the roll angle φ (OpS, OpRN) or its rate φ̇ (OpT...)."""


class VestibularModelError(McatuneError):
    """A vestibular model that cannot be realised; the message names the field."""


def observable_canonical(den: Sequence[float], nums: Sequence[Sequence[float]]
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Observable canonical form of y = Σ_j num_j(s)/den(s) · u_j (the form of eq. 4.29, 4.47).

    Numerators and denominator are divided by the leading denominator coefficient (monic form);
    every numerator must have degree ≤ deg(den) (proper).
    """
    den = np.asarray(den, dtype=float)
    if den.ndim != 1 or den.size < 2 or den[0] == 0:
        raise VestibularModelError(f"denominator must have degree ≥ 1, got {den}",
                                   field="observable_canonical")
    lead = den[0]
    den = den / lead
    n = den.size - 1
    A = np.zeros((n, n))
    A[:, 0] = -den[1:]
    A[:-1, 1:] = np.eye(n - 1)
    B = np.zeros((n, len(nums)))
    D = np.zeros((1, len(nums)))
    for j, num in enumerate(nums):
        num = np.trim_zeros(np.asarray(num, dtype=float), "f")
        if num.size > n + 1:
            raise VestibularModelError(f"numerator {j} of degree {num.size - 1} "
                                       f"exceeds the denominator degree {n} (improper)",
                                       field="observable_canonical")
        num = np.concatenate((np.zeros(n + 1 - num.size), num)) / lead
        D[0, j] = num[0]
        B[:, j] = (num - num[0] * den)[1:]
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return A, B, C, D


@dataclass(frozen=True)
class OtolithModel:
    """Otolith f̂/f = G_O (s + A0)/(s + B0) [·1/(s + B1)] (eq. 4.25, 4.38; Tab. B.1).

    ``B1 = 0`` means the first-order model.  G_O in s²/m (threshold units per m/s²),
    A0, B0, B1 in 1/s, ``delta_Oto`` the perception threshold in m/s².
    """

    name: str
    G_O: float
    A0: float
    B0: float
    B1: float = 0.0
    delta_Oto: float = 0.17
    source: str = ""

    def __post_init__(self) -> None:
        for fld in ("G_O", "A0", "B0", "delta_Oto"):
            v = getattr(self, fld)
            if not (np.isfinite(v) and v > 0):
                raise VestibularModelError(f"otolith {self.name!r}: {fld} must be > 0, got {v!r}")
        if not (np.isfinite(self.B1) and self.B1 >= 0):
            raise VestibularModelError(f"otolith {self.name!r}: B1 must be ≥ 0 (0 = first order), "
                                       f"got {self.B1!r}")

    @property
    def order(self) -> int:
        return 2 if self.B1 > 0 else 1

    @property
    def numerator(self) -> np.ndarray:
        return self.G_O * np.array([1.0, self.A0])

    @property
    def denominator(self) -> np.ndarray:
        den = np.array([1.0, self.B0])
        return np.polymul(den, [1.0, self.B1]) if self.B1 > 0 else den

    @property
    def dc_gain(self) -> float:
        """G_O·A0/B0 [/B1]: threshold units per m/s² of sustained specific force."""
        return float(self.numerator[-1] / self.denominator[-1])

    def transfer_function(self) -> control.TransferFunction:
        """f̂_y / f_y as a python-control transfer function."""
        import control

        return control.tf(self.numerator, self.denominator, inputs="f", outputs="f_hat")


@dataclass(frozen=True)
class CanalModel:
    """Semicircular canal ω̂/ω (eq. 4.24, 4.37, 4.49; Tab. B.2).

    ``gain_form = "sivan"``: G_S s/((τ1 s+1)(τ2 s+1)), G_S in s²/rad (mid-band gain G_S/τ1);
    ``gain_form = "telban"``: G_S τ1 s (τa s)(1+τL s)/((τ1 s+1)(τ2 s+1)(τa s+1)), G_S in s/rad
    (mid-band gain G_S).  A time constant of 0 means the factor is absent.  ``delta_Scc`` in rad/s.
    """

    name: str
    G_S: float
    tau1: float
    tau2: float = 0.0
    tau_a: float = 0.0
    tau_L: float = 0.0
    gain_form: str = "telban"
    delta_Scc: float = float(np.deg2rad(2.0))
    source: str = ""

    def __post_init__(self) -> None:
        for fld in ("G_S", "tau1"):
            v = getattr(self, fld)
            if not (np.isfinite(v) and v > 0):
                raise VestibularModelError(f"canal {self.name!r}: {fld} must be > 0, got {v!r}")
        for fld in ("tau2", "tau_a", "tau_L"):
            v = getattr(self, fld)
            if not (np.isfinite(v) and v >= 0):
                raise VestibularModelError(f"canal {self.name!r}: {fld} must be ≥ 0 (0 = absent), got {v!r}")
        if self.gain_form not in ("sivan", "telban"):
            raise VestibularModelError(f"canal {self.name!r}: gain_form must be 'sivan' or 'telban', "
                                       f"got {self.gain_form!r}")

    @property
    def midband_gain(self) -> float:
        """Gain between the canal's break frequencies (1/threshold, s/rad)."""
        return self.G_S / self.tau1 if self.gain_form == "sivan" else self.G_S

    @property
    def numerator(self) -> np.ndarray:
        num = np.array([self.midband_gain * self.tau1, 0.0])   # K·τ1 s
        if self.tau_a > 0:
            num = np.polymul(num, [self.tau_a, 0.0])
        if self.tau_L > 0:
            num = np.polymul(num, [self.tau_L, 1.0])
        return num

    @property
    def denominator(self) -> np.ndarray:
        den = np.array([self.tau1, 1.0])
        for tau in (self.tau2, self.tau_a):
            if tau > 0:
                den = np.polymul(den, [tau, 1.0])
        return den

    @property
    def poles(self) -> np.ndarray:
        return np.array([-1.0 / t for t in (self.tau1, self.tau2, self.tau_a) if t > 0])

    def transfer_function(self) -> control.TransferFunction:
        """ω̂_x / ω_x as a python-control transfer function (zero DC gain: the canal washes out)."""
        import control

        return control.tf(self.numerator, self.denominator, inputs="omega", outputs="omega_hat")


@dataclass(frozen=True)
class VestibularModel:
    """Otolith + canal: perceived [f̂_y, ω̂_x] from the simulator (or vehicle) motion."""

    name: str
    otolith: OtolithModel
    canal: CanalModel

    def state_space(self, inputs: Sequence[str] = ("a_y", "phi"), outputs: Sequence[str] = ("f", "omega"),
                    r_Sz: float = 0.0) -> control.StateSpace:
        """Continuous state space, inputs a permutation of (``a_y``, ``phi`` | ``phi_dot``).

        Built once per (model, inputs, outputs, r_Sz) and process (``_cached_state_space``): the
        optimal-washout MCAs ask for it on every evaluation and no MCA parameter enters it.
        """
        return _cached_state_space(self, tuple(inputs), tuple(outputs), float(r_Sz))

    def _build_state_space(self, inputs: tuple[str, ...], outputs: tuple[str, ...],
                           r_Sz: float) -> control.StateSpace:
        """Continuous state space, inputs a permutation of (``a_y``, ``phi`` | ``phi_dot``).

        Outputs are a permutation of (``f``, ``omega``) (= f̂_y, ω̂_x); the state vector is the
        organs' observable canonical states in the same order as the outputs (eq. 4.29: otolith
        first for OpS; eq. 4.36, 4.50: canal first), followed by ∫φ̇ when the rotation input is φ̇
        (eq. 4.40-4.45).  ``r_Sz`` is the head height above the rotation centre (eq. 4.39).
        """
        inputs, outputs = tuple(inputs), tuple(outputs)
        rot = [name for name in inputs if name in ROTATION_INPUTS]
        if len(inputs) != 2 or "a_y" not in inputs or len(rot) != 1:
            raise VestibularModelError(f"vestibular {self.name!r}: inputs must be 'a_y' and one of "
                                       f"{ROTATION_INPUTS}, got {inputs}")
        if sorted(outputs) != ["f", "omega"]:
            raise VestibularModelError(f"vestibular {self.name!r}: outputs must be a permutation of "
                                       f"('f', 'omega'), got {outputs}")
        if not (np.isfinite(r_Sz) and r_Sz >= 0):
            raise VestibularModelError(f"vestibular {self.name!r}: r_Sz must be ≥ 0, got {r_Sz!r}")
        rate_input = rot[0] == "phi_dot"
        oto, scc = self.otolith, self.canal
        # --- otolith driven by a_y and the rotation input: f = a + gφ − r_Sz φ̈ (eq. 4.39)
        # in terms of the rotation input v: φ = v (or ∫v), φ̈ = s²v (or s·v).
        if rate_input:
            # inputs of the canonical form: [a_y, v = φ̇, x_I = ∫φ̇] (x_I closed back as a state)
            nums = [oto.numerator, np.polymul(oto.numerator, [-r_Sz, 0.0]), G * oto.numerator]
        else:
            nums = [oto.numerator, np.polymul(oto.numerator, [-r_Sz, 0.0, G])]
        try:
            Ao, Bo, Co, Do = observable_canonical(oto.denominator, nums)
        except VestibularModelError as exc:
            raise VestibularModelError(f"vestibular {self.name!r}: otolith with r_Sz = {r_Sz} and input "
                                       f"{rot[0]!r} is improper ({exc})") from None
        # --- canal driven by the rotation input (ω = v, or s·φ)
        cnum = scc.numerator if rate_input else np.polymul(scc.numerator, [1.0, 0.0])
        try:
            Ac, Bc, Cc, Dc = observable_canonical(scc.denominator, [cnum])
        except VestibularModelError as exc:
            raise VestibularModelError(f"vestibular {self.name!r}: canal with input {rot[0]!r} is "
                                       f"improper ({exc})") from None
        no, nc = Ao.shape[0], Ac.shape[0]
        ni = 1 if rate_input else 0
        n = no + nc + ni
        # blocks in output order
        offs = {}
        pos = 0
        for name in outputs:
            offs[name] = pos
            pos += no if name == "f" else nc
        io, ic, iI = offs["f"], offs["omega"], no + nc
        col = {name: j for j, name in enumerate(inputs)}
        ja, jr = col["a_y"], col[rot[0]]
        A = np.zeros((n, n))
        B = np.zeros((n, 2))
        C = np.zeros((2, n))
        D = np.zeros((2, 2))
        A[io:io + no, io:io + no] = Ao
        A[ic:ic + nc, ic:ic + nc] = Ac
        B[io:io + no, ja] = Bo[:, 0]
        B[io:io + no, jr] = Bo[:, 1]
        B[ic:ic + nc, jr] = Bc[:, 0]
        rf, rw = outputs.index("f"), outputs.index("omega")
        C[rf, io:io + no] = Co[0]
        C[rw, ic:ic + nc] = Cc[0]
        D[rf, ja], D[rf, jr] = Do[0, 0], Do[0, 1]
        D[rw, jr] = Dc[0, 0]
        states = [f"{outputs[0]}{k}" for k in range(no if outputs[0] == "f" else nc)]
        states += [f"{outputs[1]}{k}" for k in range(no if outputs[1] == "f" else nc)]
        if rate_input:
            A[io:io + no, iI] = Bo[:, 2]
            C[rf, iI] = Do[0, 2]
            B[iI, jr] = 1.0
            states.append("int_phi_dot")
        import control

        return control.ss(A, B, C, D, inputs=list(inputs), outputs=[f"{o}_hat" for o in outputs],
                          states=[s.replace("f", "oto").replace("omega", "scc") for s in states])


def _deg(v: float) -> float:
    return float(np.deg2rad(v))


_OTOLITHS = {
    "OpS": OtolithModel("OpS", G_O=2.16, A0=0.076, B0=0.19, delta_Oto=0.47, source="Tab. B.1 (OpS)"),
    "OpRN": OtolithModel("OpRN", G_O=5.86, A0=0.076, B0=0.19, delta_Oto=0.17, source="Tab. B.1 (OpRN)"),
    "Young-Meiry": OtolithModel("Young-Meiry", G_O=8.82, A0=0.076, B0=0.19, B1=1.5, delta_Oto=0.17,
                                source="Tab. B.1 (OpTYM)"),
    "Telban": OtolithModel("Telban", G_O=294.12, A0=0.1, B0=0.2, B1=62.5, delta_Oto=0.17,
                           source="Tab. B.1 (OpT)"),
    "OpTNon": OtolithModel("OpTNon", G_O=294.12, A0=0.1, B0=0.2, delta_Oto=0.17, source="Tab. B.1 (OpTNon)"),
}

_CANALS = {
    "OpS": CanalModel("OpS", G_S=233.0, tau1=5.9, tau2=0.003, gain_form="sivan", delta_Scc=_deg(1.45),
                      source="Tab. B.2 (OpS; G_S in s^2/rad, threshold printed in deg/s^2)"),
    "OpRN": CanalModel("OpRN", G_S=118.55, tau1=6.1, tau2=0.1, gain_form="sivan", delta_Scc=_deg(3.0),
                       source="Tab. B.2 (OpRN; G_S read in s^2/rad: G_S/tau1 = 1/(3 deg/s))"),
    "Young-Meiry": CanalModel("Young-Meiry", G_S=28.6479, tau1=5.73, tau2=0.005, tau_a=80.0, tau_L=0.06,
                              gain_form="telban", delta_Scc=_deg(2.0), source="Tab. B.2 (OpTYM)"),
    "Telban": CanalModel("Telban", G_S=28.6479, tau1=5.73, tau_a=80.0, gain_form="telban",
                         delta_Scc=_deg(2.0),
                         source="Tab. B.2 (OpT row lists tau2, tau_L, but eq. 4.49 removes both)"),
    "OpTNon": CanalModel("OpTNon", G_S=28.6479, tau1=5.73, tau_a=80.0, gain_form="telban",
                         delta_Scc=_deg(2.0), source="Tab. B.2 (OpTNon)"),
}

VESTIBULAR_MODELS: dict[str, VestibularModel] = {
    "OpS": VestibularModel("OpS", _OTOLITHS["OpS"], _CANALS["OpS"]),
    "OpRN": VestibularModel("OpRN", _OTOLITHS["OpRN"], _CANALS["OpRN"]),
    # OpTYM: Young-Meiry otolith with Telban's full canal (eq. 4.46-4.48)
    "Young-Meiry": VestibularModel("Young-Meiry", _OTOLITHS["Young-Meiry"], _CANALS["Young-Meiry"]),
    # OpT: Telban otolith with the reduced canal (eq. 4.49)
    "Telban": VestibularModel("Telban", _OTOLITHS["Telban"], _CANALS["Telban"]),
    "OpTNon": VestibularModel("OpTNon", _OTOLITHS["OpTNon"], _CANALS["OpTNon"]),
}
"""The vestibular models of Tab. B.1/B.2 by name (aliases: OpT = Telban, OpTYM = Young-Meiry)."""

_ALIASES = {"opt": "Telban", "optym": "Young-Meiry", "youngmeiry": "Young-Meiry"}


@lru_cache(maxsize=64)
def _cached_state_space(model: VestibularModel, inputs: tuple[str, ...], outputs: tuple[str, ...],
                        r_Sz: float) -> control.StateSpace:
    return model._build_state_space(inputs, outputs, r_Sz)


def vestibular_model(name: str) -> VestibularModel:
    """Look a vestibular model up by name (case-insensitive; OpT/OpTYM aliases)."""
    key = str(name).lower().replace("_", "-")
    key = _ALIASES.get(key.replace("-", ""), key)
    for known, model in VESTIBULAR_MODELS.items():
        if known.lower() == str(key).lower():
            return model
    raise McatuneError(f"unknown vestibular model {name!r}; known: {', '.join(VESTIBULAR_MODELS)} "
                     "(aliases OpT, OpTYM)")
