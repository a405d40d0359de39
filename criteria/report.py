"""One call that scores a simulated ride with every criterion of thesis ch. 5.

``evaluate`` computes the well-tuned index (5.3.4), Pouliot's performance indicator
(eq. 5.2), Fischer's good criterion and its normalized form (eq. 5.3-5.13) and the
penalties (Tab. 5.12) once, sharing the cue errors between them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from criteria.cue_errors import cue_errors
from criteria.good_criterion import (
    GoodCriterion,
    NormalizedGoodCriterion,
    good_criterion_from_errors,
    normalized_good_criterion,
)
from criteria.margins import criterion_margins, total_violation
from criteria.penalties import Penalties, penalties
from criteria.performance_indicator import PerformanceIndicator, performance_indicator
from criteria.profile import CriteriaProfile
from criteria.quantities import CueQuantities, cue_quantities, force_signals
from criteria.validation import validate_motion
from criteria.well_tuned_index import WellTunedIndex, well_tuned_index
from mcas.motion import SimulatedMotion

TABLE_COLUMNS = ("x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E", "alpha", "omega_Sx", "omega_dot_Sx",
                 "e_sh", "k_S", "k_a", "MF")
"""Columns of the thesis's criteria tables B.11-B.22."""

DEFAULT_PROFILE = CriteriaProfile()
"""Tab. 5.9 profile used when ``evaluate`` gets none (immutable; equals ``get_profile("default")``)."""


@dataclass(frozen=True)
class CriteriaReport:
    """Everything the criteria say about one ride (see ``as_dict`` for the JSON form)."""

    index: WellTunedIndex
    quantities: CueQuantities
    performance: PerformanceIndicator
    good: GoodCriterion
    normalized_good: NormalizedGoodCriterion
    penalties: Penalties
    profile: CriteriaProfile
    margins: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    """Relative excess of each criterion component over its limit (:mod:`criteria.margins`)."""

    @property
    def violation(self) -> float:
        """Σ of the relative excesses of the components entering MF (0 ⇔ MF = 15)."""
        return total_violation(self.margins, self.profile)

    @property
    def MF(self) -> int:
        return self.index.MF

    @property
    def level(self) -> str:
        return self.index.level

    @property
    def G(self) -> tuple[int, int, int, int]:
        return self.index.G

    @property
    def assumptions(self) -> tuple[str, ...]:
        return self.profile.assumptions

    def as_dict(self) -> dict[str, Any]:
        """JSON-able summary with the keys of the ``simulate --json`` object (SPEC §8)."""
        q = self.quantities
        pitch = self.profile.pitch_in_C2
        bits: dict[str, Any] = {name: dict(comp) for name, comp in self.index.bits.items()}
        bits["combined"] = dict(self.index.combined)
        return {
            "MF": int(self.MF),
            "level": self.level,
            "G": [int(g) for g in self.G],
            "bits": bits,
            "table_row": bits_table_row(self),
            "k_S": q.k_S,
            "k_S1": q.k_S1,
            "k_a": q.k_a,
            "e_f_sh": q.e_f_sh,
            "e_f_sh_surge": q.e_f_sh_surge,
            "max_omega": {"roll": q.max_omega_roll, "pitch": q.max_omega_pitch,
                          "governing": q.max_omega(pitch)},
            "max_omega_dot": {"roll": q.max_omega_dot_roll, "pitch": q.max_omega_dot_pitch,
                              "governing": q.max_omega_dot(pitch)},
            "performance_indicator": {"lambda1": self.performance.lambda1,
                                      "lambda2": self.performance.lambda2},
            "good_criterion": {"lambda1": self.good.lambda1, "lambda2": self.good.lambda2,
                               "partial": dict(self.good.partial)},
            "normalized_good_criterion": {"lambda1": self.normalized_good.lambda1,
                                          "lambda2": self.normalized_good.lambda2},
            "penalties": self.penalties.as_dict(),
            "margins": {name: dict(comp) for name, comp in self.margins.items()},
            "violation": self.violation,
            "profile": self.profile.name,
            "assumptions": list(self.assumptions),
        }


def evaluate(motion: SimulatedMotion, profile: CriteriaProfile | None = None) -> CriteriaReport:
    """Score ``motion`` against ``profile`` (default: Tab. 5.9, ``CriteriaProfile()``).

    Raises ``criteria.validation.MotionInputError`` (a ``ValueError``) naming the field and
    row of a malformed motion.
    """
    profile = DEFAULT_PROFILE if profile is None else profile
    if not isinstance(profile, CriteriaProfile):
        raise TypeError(f"evaluate: profile must be a CriteriaProfile, got {type(profile).__name__}")
    validate_motion(motion)
    Ts = motion.Ts
    f_V, f_S = force_signals(motion)
    omega_V = np.vstack((motion.omega_Vx, motion.omega_Vy))
    omega_S = np.vstack((motion.omega_x, motion.omega_y))
    force = cue_errors(f_V, f_S)
    rotation = cue_errors(omega_V, omega_S)
    q = cue_quantities(motion, profile, force_errors=force)
    good = good_criterion_from_errors(force, rotation, f_V, omega_V, omega_S, motion.omega_z, Ts,
                                      profile.derivative_scheme)
    return CriteriaReport(
        index=well_tuned_index(q, motion.plant.limits, profile),
        quantities=q,
        performance=performance_indicator(f_V, f_S, omega_V, omega_S, Ts, profile.a_max, profile.omega_max,
                                          profile.derivative_scheme, profile.pi_error_measure),
        good=good,
        normalized_good=normalized_good_criterion(good, profile.delta_O, profile.delta_S),
        penalties=penalties(q, motion.plant.limits, profile),
        profile=profile,
        margins=criterion_margins(q, motion.plant.limits, profile),
    )


def bits_table_row(report: CriteriaReport) -> dict[str, int]:
    """One row of a Tab. B.11-style criteria table (``TABLE_COLUMNS``) of a scored ride."""
    return table_row(report.index, report.profile)


def table_row(index: WellTunedIndex, profile: CriteriaProfile) -> dict[str, int]:
    """One row of a Tab. B.11-style criteria table (``TABLE_COLUMNS``) from a well-tuned index.

    Where the criteria have more components than the table has columns, a column shows the
    AND of the components that belong to it (as they enter MF): ``phi_E``/``theta_E`` include
    the |φ_S|/|θ_S| tilt bound, ``omega_Sx`` and ``omega_dot_Sx`` include pitch when
    ``pitch_in_C2`` (``omega_dot_Sx`` also f_T ≤ k_fT), ``e_sh`` includes the surge shape
    error when ``surge_in_C3``.  The row therefore determines MF like the thesis's tables.
    """
    bits: Mapping[str, Mapping[str, int]] = index.bits
    c1, c2, c3 = bits["C1"], bits["C2"], bits["C3"]
    pitch = profile.pitch_in_C2
    surge = profile.surge_in_C3
    row = {name: int(c1[name]) for name in ("x_E", "y_E", "z_E", "psi_E", "alpha")}
    row["phi_E"] = int(c1["phi_E"] and c1["phi_S"])
    row["theta_E"] = int(c1["theta_E"] and c1["theta_S"])
    row["omega_Sx"] = int(c2["omega_Sx"] and (c2["omega_Sy"] or not pitch))
    row["omega_dot_Sx"] = int(c2["omega_dot_Sx"] and c2["f_T"] and (c2["omega_dot_Sy"] or not pitch))
    row["e_sh"] = int(c3["e_sh"] and (c3["e_sh_surge"] or not surge))
    row["k_S"] = int(bits["C4"]["k_S"])
    row["k_a"] = int(bits["C5"]["k_a"])
    row["MF"] = int(index.MF)
    return {name: row[name] for name in TABLE_COLUMNS}
