"""The smooth variant "s-curve-smooth" of the default ride (SPEC §2, thesis 5.4.1, A.4).

Same speed, straights and S-curve duration S as the reconstructed "s-curve", but the
lateral acceleration over the S-curve is one smooth period

    a_Vy(τ) = A · sin(2πτ) · |sin(2πτ)|,   τ = (t − t_in) / S ∈ [0, 1],

zero with zero jerk at both ends of the S (no clothoid kinks).  κ = a_Vy / v² and the XY
path follows from eq. A.8-A.9 as for every planar track.

Decision (the thesis is silent, SPEC leaves the choice): by default A is chosen so each
hairpin turns the heading by exactly π like the default s-curve — the geometric invariant
of the "two centres C1, C2 on either side" construction of A.4:

    Δψ = (1/v) ∫_0^{S/2} A sin²(2πτ) dt = A·S / (4v) = π   ⇒   A = 4πv/S ≈ 2.248 m/s².

The peak is then lower than the thesis's 2.575 m/s² (max(k·f_Vy) = 0.90 m/s² at k = 0.4
instead of 1.03).  ``peak`` overrides A (e.g. 2.575 keeps the thesis's peak; each hairpin
then turns by A·S/(4v) ≈ 3.60 rad and the exit straight is still parallel to the entry).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mcas.errors import McatuneError
from mcas.tracks.s_curve import SCurveParams
from mcas.tracks.track import DEFAULT_TS, Track, track_from_lateral_acceleration

_S_CURVE = SCurveParams()
"""The reconstructed s-curve, whose speed, straights and S-curve duration the smooth variant keeps."""


@dataclass(frozen=True)
class SmoothSCurveParams:
    """Parameters of the smooth S-curve.  ``peak = None`` selects A = 4πv/S (π per hairpin)."""

    v: float = _S_CURVE.v                        # m/s
    straight_in: float = _S_CURVE.straight_in    # s
    s_curve: float = _S_CURVE.s_curve            # s
    straight_out: float = _S_CURVE.straight_out  # s
    peak: float | None = None   # m/s², A; None: heading change π per hairpin
    Ts: float = DEFAULT_TS

    def __post_init__(self) -> None:
        for name in ("v", "s_curve", "Ts"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise McatuneError(f"SmoothSCurveParams.{name} must be a positive finite number, "
                                   f"got {value!r}")
        for name in ("straight_in", "straight_out"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise McatuneError(f"SmoothSCurveParams.{name} must be a finite number >= 0, got {value!r}")
        if self.peak is not None and (not np.isfinite(self.peak) or self.peak <= 0):
            raise McatuneError("SmoothSCurveParams.peak must be None or a positive finite number, "
                             f"got {self.peak!r}")

    @property
    def amplitude(self) -> float:
        """A in m/s²: ``peak`` or, by default, 4πv/S so each hairpin turns the heading by π."""
        return self.peak if self.peak is not None else 4 * np.pi * self.v / self.s_curve

    @property
    def hairpin_heading(self) -> float:
        """Heading change of one hairpin A·S/(4v) (rad)."""
        return self.amplitude * self.s_curve / (4 * self.v)


def smooth_s_profile(tau: np.ndarray, amplitude: float) -> np.ndarray:
    """a_Vy = A·sin(2πτ)·|sin(2πτ)| for τ ∈ [0, 1), exactly zero elsewhere (also at τ = 1)."""
    tau = np.asarray(tau, dtype=float)
    s = np.sin(2 * np.pi * tau)
    return np.where((tau >= 0) & (tau < 1), amplitude * s * np.abs(s), 0.0)


def s_curve_smooth(params: SmoothSCurveParams = SmoothSCurveParams()) -> Track:
    """The smooth S-curve track: straight, smooth left and right hairpins, straight."""
    p = params
    total = p.straight_in + p.s_curve + p.straight_out
    n = int(round(total / p.Ts)) + 1
    t = np.arange(n) * p.Ts
    a = smooth_s_profile((t - p.straight_in) / p.s_curve, p.amplitude)
    if p.peak is None:
        choice = (f"A = 4*pi*v/S = {p.amplitude:.4f} m/s^2 so each hairpin turns the heading by pi "
                  "like the default s-curve (peak below the thesis's 2.575 m/s^2)")
    else:
        choice = (f"A = {p.amplitude:.4f} m/s^2 given; heading change per hairpin "
                  f"{p.hairpin_heading:.4f} rad")
    assumptions = (
        "track s-curve-smooth: a_Vy = A*sin(2*pi*tau)*|sin(2*pi*tau)| over the S-curve "
        f"(tau in [0, 1], S = {p.s_curve} s), straights as the default s-curve (SPEC §2); {choice}",
    )
    return track_from_lateral_acceleration(
        "s-curve-smooth", t, a, p.v,
        description=f"Smooth S-curve at {p.v} m/s (variant of thesis 5.4.1)",
        assumptions=assumptions)
