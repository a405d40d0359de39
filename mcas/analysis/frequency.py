"""Frequency-domain analysis of the linear MCAs (thesis 5.2.2c eq. 5.1, Fig. 5.5; 5.2.3a-b).

For an MCA that is (at small signals) linear and time-invariant, the simulated lateral specific
force per unit (scaled) target specific force is the combined transfer function of eq. 5.1:

    TF = ˢf_Sy / ᵛf_Vy = (a_Sy + g·sin φ_S) / ᵛf_Vy ≈ HP + LP,

HP the translational (high-pass) path, LP the tilt-coordination (low-pass) path.  TF = 1 means
perfect tracking; LP* = 1 − HP is the ideal low-pass.  The paths come from the MCA's own filters:

* CLRN: HP = HPa (eq. 4.1), LP = the tilt-coordination low-pass (eq. 4.3): g·sin φ_T = LP·f exactly
  because φ_T = asin(LP·f/g) (eq. 4.11);
* CLG, linearised about its nominal head position: HP = HPa_α (eq. 4.6), LP = LPa_α = 1 − HPa_α
  (eq. 4.10), so TF ≡ 1 (the LP* case of Fig. 5.5);
* OpS, OpRN, OpT, OpTYM: from the Riccati design W(s) (eq. 4.34 / 4.53) — HP = W[a_Sy ← a_Vy],
  LP = g·φ_S/a_Vy; OpT and OpTYM rotate about the EE, r_Sz below the head, so their specific force
  has the extra −r_Sz·φ̈_S of eq. 4.39 (kept as a third term, ``tilt_rate``; it makes TF improper,
  which is why the Bode data are evaluated path by path and summed).

Subject-objective criteria on the HP path (5.2.3):

* Sinacori/Schroeder (5.2.3a): gain and phase of the translational HP at 1 rad/s; "high fidelity
  when the gain at 1 rad/s is in [0.6, 1] and the phase shift smaller than 30°" (thesis text;
  Tab. 5.5, C12, prints A(HP) ≥ 0.6, α_p ≤ 20°).  The medium/low boundary is not in the thesis:
  ``SinacoriBoundaries`` names the value used.
* Zaichik (5.2.3b): levels of the HP break frequency ω_nφ for precision tasks, printed for the
  roll channel: ω_n ≤ 0.7 s⁻¹ high, ω_n ≥ 4 s⁻¹ medium, in between "fixed-base" fidelity.

Rate limiters, asin/sin, the nonlinear input scale (A.3) and the CLG inertial compensator are
ignored: the analysis is small-signal, every such simplification is in ``assumptions``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from mcas.algorithms.base import MCASpec
from mcas.blocks.filters import highpass_2nd, highpass_3rd, lowpass_2nd
from mcas.errors import McatuneError
from mcas.motion import G

LINEAR_MCAS = ("CLRN", "CLG", "OpS", "OpRN", "OpT", "OpTYM")
"""MCAs with a (small-signal) linear time-invariant specific-force path."""

NOT_LTI_REASONS: Mapping[str, str] = {
    "ADRN": "coordinated adaptive washout: its gains p1..p3 adapt every step (eq. 4.13-4.17)",
    "ADSK": "hybrid classical-adaptive washout: K, zeta, omega_n of HP2 adapt every step (eq. 4.18-4.19)",
    "OpTNon": "nonlinear optimal washout: the feedback depends on eta = x_c' Q2 x_c (eq. 4.54-4.67)",
    "ZyRo": "non-causal optimal tracking solved over the whole track (eq. 4.68-4.74)",
    "MPC": "model-predictive control: a constrained QP every step (eq. 4.75-4.80)",
    "exMPCFK": "explicit MPC: a piecewise-affine law with a braking law (eq. 4.81-4.88)",
}

DEFAULT_OMEGA = np.logspace(-2.0, 2.0, 401)
"""Default frequency grid of the Bode plots, rad/s (the decade range of Fig. 5.5)."""


class FrequencyAnalysisError(McatuneError):
    """Bad input to a frequency analysis; the message names the field."""


class NotLinearMCAError(FrequencyAnalysisError):
    """The MCA has no linear time-invariant transfer function."""


# ---------------------------------------------------------------------------------------------
# criteria boundaries (named, overridable)


@dataclass(frozen=True)
class SinacoriBoundaries:
    """Sinacori (1977) / Schroeder (1999) motion-fidelity regions of the HP at ``frequency``.

    Gains are k·|HP(jω)|, phases the magnitude of the phase distortion in degrees.  High: the
    thesis (5.2.3a) — gain in [0.6, 1], phase < 30° (Tab. 5.5 C12 prints 20°: set
    ``high_phase_deg=20`` for that reading).  Medium: our rectangular reading of the published
    charts (not in the thesis).  Everything else is low.
    """

    frequency: float = 1.0
    high_gain_min: float = 0.6
    gain_max: float = 1.0
    high_phase_deg: float = 30.0
    medium_gain_min: float = 0.4
    medium_phase_deg: float = 60.0

    def __post_init__(self) -> None:
        for name in ("frequency", "high_gain_min", "gain_max", "high_phase_deg", "medium_gain_min",
                     "medium_phase_deg"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise FrequencyAnalysisError(f"must be > 0, got {v!r}", field=f"SinacoriBoundaries.{name}")
        if not self.medium_gain_min <= self.high_gain_min <= self.gain_max:
            raise FrequencyAnalysisError("need medium_gain_min <= high_gain_min <= "
                                         f"gain_max, got {self.medium_gain_min}, {self.high_gain_min}, "
                                         f"{self.gain_max}", field="SinacoriBoundaries")
        if self.high_phase_deg > self.medium_phase_deg:
            raise FrequencyAnalysisError("high_phase_deg must not exceed "
                                         f"medium_phase_deg, got {self.high_phase_deg} > "
                                         f"{self.medium_phase_deg}", field="SinacoriBoundaries")

    def region(self, gain: float, phase_deg: float) -> str:
        """'high', 'medium' or 'low' for a gain and a phase distortion (degrees, sign ignored)."""
        phase = abs(phase_deg)
        if self.high_gain_min <= gain <= self.gain_max and phase <= self.high_phase_deg:
            return "high"
        if self.medium_gain_min <= gain <= self.gain_max and phase <= self.medium_phase_deg:
            return "medium"
        return "low"

    @property
    def assumptions(self) -> tuple[str, ...]:
        return (f"Sinacori/Schroeder: evaluated at {self.frequency:g} rad/s on the translational HP "
                "path, gain = k*|HP|; high fidelity = gain in "
                f"[{self.high_gain_min:g}, {self.gain_max:g}] and phase distortion <= "
                f"{self.high_phase_deg:g} deg (thesis 5.2.3a; Tab. 5.5 C12 prints 20 deg)",
                f"Sinacori/Schroeder: medium fidelity = gain in [{self.medium_gain_min:g}, "
                f"{self.gain_max:g}] and phase distortion <= {self.medium_phase_deg:g} deg — a "
                "rectangular reading of the Sinacori (1977)/Schroeder (1999) charts, not given in the "
                "thesis (override SinacoriBoundaries)")


@dataclass(frozen=True)
class ZaichikLevels:
    """Zaichik et al. (2010) fidelity levels of a HP break frequency (thesis 5.2.3b, as printed).

    ω_n ≤ ``high_max`` → high; ω_n ≥ ``medium_min`` → medium; in between → fixed-base.
    """

    high_max: float = 0.7
    medium_min: float = 4.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.high_max) and np.isfinite(self.medium_min)
                and 0 < self.high_max < self.medium_min):
            raise FrequencyAnalysisError(f"need 0 < high_max < medium_min, got "
                                         f"high_max={self.high_max!r}, medium_min={self.medium_min!r}",
     field="ZaichikLevels")

    def level(self, omega_n: float) -> str:
        if omega_n <= self.high_max:
            return "high"
        if omega_n >= self.medium_min:
            return "medium"
        return "fixed-base"

    @property
    def assumptions(self) -> tuple[str, ...]:
        return (f"Zaichik: omega_n <= {self.high_max:g} 1/s high, >= {self.medium_min:g} 1/s medium, "
                "in between fixed-base fidelity (thesis 5.2.3b, printed for the roll channel of "
                "precision tasks; applied to the lateral HP as well, our extension)",)


# ---------------------------------------------------------------------------------------------
# the specific-force paths of one MCA


@dataclass(frozen=True)
class SpecificForcePaths:
    """The linear paths of eq. 5.1 per unit scaled target specific force k·f_Vy.

    ``translational`` = a_Sy/f (HP), ``tilt`` = g·φ_S/f (LP), ``tilt_rate`` = φ̇_S/f for the
    −r_Sz·φ̈_S term of eq. 4.39 (None when the tilt is about the head, r_Sz = 0),
    ``roll_highpass`` = the roll-rate channel HPω (ω_S/ω_V) where the MCA has one.
    ``break_frequencies`` names the MCA's parameter break frequencies (rad/s).
    """

    mca: str
    translational: Any
    tilt: Any
    Ts: float
    tilt_rate: Any = None
    r_Sz: float = 0.0
    roll_highpass: Any = None
    break_frequencies: Mapping[str, float] = field(default_factory=dict)
    assumptions: tuple[str, ...] = ()

    def combined(self) -> Any:
        """HP + LP (eq. 5.1) as one python-control system; only when r_Sz = 0 (else improper)."""
        if self.r_Sz != 0.0:
            raise FrequencyAnalysisError(f"with r_Sz = {self.r_Sz} the combined TF has the "
                                         "improper -r_Sz*s*phi_dot term; use bode() (path by path)",
                                         field=f"{self.mca}")
        return self.translational + self.tilt

    def ideal_tilt(self) -> Any:
        """LP* = 1 − HP, the low-pass that makes TF ≡ 1 (thesis 5.2.2c)."""
        return 1 - self.translational


def _structures() -> dict[str, Any]:
    from mcas.algorithms import oprn, ops, opt

    return {"OpS": ops.STRUCTURE, "OpRN": oprn.STRUCTURE, "OpT": opt.OPT, "OpTYM": opt.OPTYM}


def _check_params(spec: MCASpec, params: Any) -> Any:
    if params is None:
        return spec.params_type()
    if not isinstance(params, spec.params_type):
        raise FrequencyAnalysisError(f"expected {spec.params_type.__name__} for {spec.name}, "
                                     f"got {type(params).__name__}", field="params")
    return params


def _clrn(p: Any, Ts: float) -> SpecificForcePaths:
    return SpecificForcePaths(
        mca="CLRN", Ts=Ts,
        translational=highpass_3rd(p.hp_omega_n, p.hp_zeta, p.hp_omega_b),
        tilt=lowpass_2nd(p.lp_omega_n, p.lp_zeta),
        roll_highpass=highpass_2nd(p.hpw_omega_n, p.hpw_zeta),
        break_frequencies={"lateral": p.hp_omega_n, "tilt": p.lp_omega_n, "roll": p.hpw_omega_n},
        assumptions=("CLRN frequency analysis: HP = HPa (eq. 4.1), LP = tilt low-pass (eq. 4.3); "
                     "g*sin(phi_T) = LP*f exactly (asin tilt coordination, eq. 4.11); the tilt-rate "
                     f"limit ({p.tilt_rate_limit:.4g} rad/s) is ignored (small-signal analysis)",))


def _clg(p: Any, Ts: float) -> SpecificForcePaths:
    from mcas.algorithms.clg import channel_highpass, channel_lowpass

    ch = p.channel("alpha")
    return SpecificForcePaths(
        mca="CLG", Ts=Ts, translational=channel_highpass(*ch), tilt=channel_lowpass(*ch),
        roll_highpass=highpass_2nd(p.hpw_omega_n, p.hpw_zeta),
        break_frequencies={"lateral": p.alpha_omega_n, "roll": p.hpw_omega_n},
        assumptions=("CLG frequency analysis: linearised about the nominal head radius R0 with "
                     "alpha_dot = 0 (C(xi) = 1/R0, inertial compensator terms are second order): "
                     "HP = HPa_alpha (eq. 4.6), LP = LPa_alpha = 1 - HPa_alpha (eq. 4.10); rate "
                     "limits ignored (small-signal analysis)",))


def _optimal(spec: MCASpec, p: Any, Ts: float) -> SpecificForcePaths:
    from mcas.algorithms import linear_optimal as lo

    structure = _structures()[spec.name]
    sol = lo.design(structure, p)
    W = sol.W
    out = {name.removesuffix("_S"): i for i, name in enumerate(W.output_labels)}
    j_a = list(W.input_labels).index("a_y_V")
    s0 = float(getattr(p, "scale_s0", 1.0))
    notes = [f"{spec.name} frequency analysis: paths from the Riccati design W(s) (eq. "
             f"{'4.34' if structure.layout == 'sivan' else '4.53'}): HP = W[a_Sy <- a_Vy], "
             "LP = g*phi_S/a_Vy (small angles, f = a + g*phi); phi_V = 0 (planar track)"]
    if hasattr(p, "scale_s0"):
        notes.append(f"{spec.name} frequency analysis: nonlinear input scale (A.3) replaced by its slope "
                     f"at 0, s0 = {s0:g}")
    hp = s0 * W[out["a_y"], j_a]
    if structure.rate_input:
        i_phi = structure.xc.index("phi")
        tilt = (s0 * G) * sol.W_xc[i_phi, j_a]
        rate = s0 * W[out["phi_dot"], j_a]
        r_Sz = float(getattr(p, "r_Sz", 0.0)) if structure.rotates_about_ee else 0.0
        notes.append(f"{spec.name} frequency analysis: phi_S from the x_c state of W_xc (integral of "
                     f"phi_dot_S); tilt-rate clipping ignored; rotation about the EE adds "
                     f"-r_Sz*s*phi_dot_S (eq. 4.39, r_Sz = {r_Sz:g} m)")
        return SpecificForcePaths(mca=spec.name, Ts=Ts, translational=hp, tilt=tilt, tilt_rate=rate,
                                  r_Sz=r_Sz, assumptions=tuple(notes))
    tilt = (s0 * G) * W[out["phi"], j_a]
    return SpecificForcePaths(mca=spec.name, Ts=Ts, translational=hp, tilt=tilt, assumptions=tuple(notes))


def linear_transfer_functions(spec: MCASpec | str, params: Any = None, Ts: float = 0.0125
                              ) -> SpecificForcePaths:
    """The specific-force paths HP, LP (eq. 5.1) of a linear MCA, continuous time.

    ``Ts`` is the sample time the MCA runs at (used by ``bode(..., discrete=True)``).  Raises
    ``NotLinearMCAError`` for the adaptive, nonlinear, predictive and non-causal MCAs.
    """
    if isinstance(spec, str):
        from mcas.registry import get_mca

        spec = get_mca(spec)
    if not (isinstance(Ts, (int, float)) and np.isfinite(Ts) and Ts > 0):
        raise FrequencyAnalysisError(f"must be a positive sample time in s, got {Ts!r}", field="Ts")
    if spec.name not in LINEAR_MCAS:
        reason = NOT_LTI_REASONS.get(spec.name, "no linear realisation")
        raise NotLinearMCAError(f"{spec.name} is not a linear time-invariant MCA ({reason}); frequency "
                                f"analysis covers {', '.join(LINEAR_MCAS)}")
    p = _check_params(spec, params)
    if spec.name == "CLRN":
        return _clrn(p, float(Ts))
    if spec.name == "CLG":
        return _clg(p, float(Ts))
    return _optimal(spec, p, float(Ts))


# ---------------------------------------------------------------------------------------------
# Bode data, Sinacori point, Zaichik levels


def _omega_grid(omega: Any) -> np.ndarray:
    w = DEFAULT_OMEGA if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise FrequencyAnalysisError("must be a non-empty 1-D array of positive finite frequencies "
                                     "in rad/s", field="omega")
    if np.any(np.diff(w) <= 0):
        raise FrequencyAnalysisError("frequencies must be strictly increasing", field="omega")
    return w


def frequency_response(system: Any, omega: np.ndarray, Ts: float | None = None) -> np.ndarray:
    """Complex response of a python-control system on ``omega`` (rad/s), by
    ``control.frequency_response``; with ``Ts`` the system is first discretised (Tustin)."""
    if Ts is not None:
        system = control.sample_system(system, Ts, method="tustin")
    resp = control.frequency_response(system, np.asarray(omega, dtype=float))
    if not np.allclose(resp.omega, omega):  # pragma: no cover - guards a python-control behaviour change
        raise FrequencyAnalysisError("python-control changed the frequency grid", field="omega")
    return np.asarray(resp.complex, dtype=complex).reshape(-1)


@dataclass(frozen=True)
class BodeData:
    """HP, LP and TF = HP + LP (eq. 5.1) on a frequency grid (Fig. 5.5)."""

    mca: str
    omega: np.ndarray
    hp: np.ndarray
    lp: np.ndarray
    total: np.ndarray
    discrete: bool = False

    def magnitude_db(self, which: str = "total") -> np.ndarray:
        return 20.0 * np.log10(np.abs(self._pick(which)))

    def phase_deg(self, which: str = "total") -> np.ndarray:
        """Unwrapped phase; the HP is anchored at the highest frequency (where it passes), LP and TF at
        the lowest, each into (−180°, 180°] there (so the HP at 1 rad/s shows its phase lead)."""
        ph = np.degrees(np.unwrap(np.angle(self._pick(which))))
        ref = ph[-1] if which == "hp" else ph[0]
        return ph - 360.0 * np.ceil((ref - 180.0) / 360.0)

    def _pick(self, which: str) -> np.ndarray:
        if which not in ("hp", "lp", "total"):
            raise FrequencyAnalysisError(f"must be 'hp', 'lp' or 'total', got {which!r}", field="which")
        return getattr(self, which)

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"mca": self.mca, "discrete": self.discrete, "omega": self.omega.tolist()}
        for name in ("hp", "lp", "total"):
            out[f"{name}_db"] = self.magnitude_db(name).tolist()
            out[f"{name}_phase_deg"] = self.phase_deg(name).tolist()
        return out


def bode(paths: SpecificForcePaths, omega: Any = None, *, discrete: bool = False) -> BodeData:
    """Bode data of HP, LP and HP + LP (eq. 5.1, Fig. 5.5), continuous or as run (Tustin at Ts).

    The −r_Sz·φ̈_S term of a rotation below the head is added to LP as −r_Sz·jω·(φ̇_S/f).
    """
    w = _omega_grid(omega)
    Ts = paths.Ts if discrete else None
    if discrete and w[-1] >= np.pi / paths.Ts:
        raise FrequencyAnalysisError(f"discrete Bode data need omega < pi/Ts = {np.pi / paths.Ts:.4g} "
                                     f"rad/s, got up to {w[-1]:.4g}", field="omega")
    hp = frequency_response(paths.translational, w, Ts)
    lp = frequency_response(paths.tilt, w, Ts)
    if paths.tilt_rate is not None and paths.r_Sz != 0.0:
        lp = lp - paths.r_Sz * 1j * w * frequency_response(paths.tilt_rate, w, Ts)
    return BodeData(mca=paths.mca, omega=w, hp=hp, lp=lp, total=hp + lp, discrete=discrete)


@dataclass(frozen=True)
class SinacoriPoint:
    """The HP at the Sinacori frequency: |HP|, k·|HP|, phase, and the fidelity region."""

    mca: str
    frequency: float
    k: float
    hp_gain: float
    gain: float
    phase_deg: float
    region: str
    boundaries: SinacoriBoundaries

    def as_dict(self) -> dict[str, Any]:
        return {"mca": self.mca, "frequency": self.frequency, "k": self.k, "hp_gain": self.hp_gain,
                "gain": self.gain, "phase_deg": self.phase_deg, "phase_distortion_deg": abs(self.phase_deg),
                "region": self.region, "boundaries": dataclasses.asdict(self.boundaries)}


def sinacori(paths: SpecificForcePaths, k: float = 1.0,
             boundaries: SinacoriBoundaries | None = None) -> SinacoriPoint:
    """Sinacori/Schroeder point of the translational HP (thesis 5.2.3a): gain k·|HP(j·1)|, phase."""
    b = SinacoriBoundaries() if boundaries is None else boundaries
    if not (np.isfinite(k) and k > 0):
        raise FrequencyAnalysisError(f"must be a positive scale factor, got {k!r}", field="k")
    h = frequency_response(paths.translational, np.array([b.frequency]))[0]
    phase = float(np.degrees(np.angle(h)))
    gain = float(k * abs(h))
    return SinacoriPoint(mca=paths.mca, frequency=b.frequency, k=float(k), hp_gain=float(abs(h)), gain=gain,
                         phase_deg=phase, region=b.region(gain, phase), boundaries=b)


def corner_frequency(system: Any, omega: Any = None) -> float | None:
    """Lowest frequency where |H| reaches 1/√2 of its maximum over ``omega`` (−3 dB corner of a
    high-pass), log-interpolated; None when |H| is already there at the first frequency."""
    w = _omega_grid(np.logspace(-3.0, 3.0, 1201) if omega is None else omega)
    mag = np.abs(frequency_response(system, w))
    level = mag.max() / np.sqrt(2.0)
    above = np.nonzero(mag >= level)[0]
    i = int(above[0])
    if i == 0:
        return None
    lw = np.log10(w[i - 1:i + 1])
    return float(10 ** np.interp(level, mag[i - 1:i + 1], lw))


@dataclass(frozen=True)
class ZaichikPoint:
    """Zaichik level of one channel's HP break frequency."""

    channel: str
    break_frequency: float
    source: str
    level: str

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def zaichik(paths: SpecificForcePaths, levels: ZaichikLevels | None = None) -> tuple[ZaichikPoint, ...]:
    """Zaichik levels (thesis 5.2.3b) of the roll and the lateral HP break frequency.

    The MCA's break-frequency parameter is used where it has one (CLRN ω_nHP, ω_nHPω; CLG ω_n,α);
    for the optimal filters the −3 dB corner of W[a_Sy ← a_Vy] stands in for it.
    """
    lv = ZaichikLevels() if levels is None else levels
    points = []
    for channel in ("roll", "lateral"):
        if channel in paths.break_frequencies:
            w, src = float(paths.break_frequencies[channel]), "parameter omega_n of the HP"
        elif channel == "lateral":
            corner = corner_frequency(paths.translational)
            if corner is None:
                continue
            w, src = corner, "-3 dB corner of the translational HP"
        else:
            continue
        points.append(ZaichikPoint(channel=channel, break_frequency=w, source=src, level=lv.level(w)))
    return tuple(points)


@dataclass(frozen=True)
class FrequencyAnalysis:
    """Bode data, Sinacori point and Zaichik levels of one linear MCA, with the assumptions in force."""

    paths: SpecificForcePaths
    bode: BodeData
    sinacori: SinacoriPoint
    zaichik: tuple[ZaichikPoint, ...]
    assumptions: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        return {"mca": self.paths.mca, "bode": self.bode.as_dict(), "sinacori": self.sinacori.as_dict(),
                "zaichik": [z.as_dict() for z in self.zaichik],
                "break_frequencies": dict(self.paths.break_frequencies),
                "assumptions": list(self.assumptions)}


def analyze_frequency(spec: MCASpec | str, params: Any = None, *, Ts: float = 0.0125, k: float = 1.0,
                      omega: Any = None, discrete: bool = False,
                      sinacori_boundaries: SinacoriBoundaries | None = None,
                      zaichik_levels: ZaichikLevels | None = None) -> FrequencyAnalysis:
    """Everything of 5.2.2c and 5.2.3a-b for one linear MCA at outer scale ``k``."""
    paths = linear_transfer_functions(spec, params, Ts)
    sb = SinacoriBoundaries() if sinacori_boundaries is None else sinacori_boundaries
    zl = ZaichikLevels() if zaichik_levels is None else zaichik_levels
    return FrequencyAnalysis(paths=paths, bode=bode(paths, omega, discrete=discrete),
                             sinacori=sinacori(paths, k, sb), zaichik=zaichik(paths, zl),
                             assumptions=(*paths.assumptions, *sb.assumptions, *zl.assumptions))
