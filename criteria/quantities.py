"""The scalar quantities the well-tuned index and the penalties are built from (Tab. 5.8, 5.12).

Computed once per ride from a ``SimulatedMotion``; ``well_tuned_index`` and ``penalties``
are pure functions of these numbers and the profile.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from criteria import kernels
from criteria.cue_errors import CueErrors, cue_errors
from criteria.profile import CriteriaProfile
from criteria.scale_factors import global_scale_factor, mca_scale_factor, translational_ratio
from mcas.motion import SimulatedMotion

POSE_COORDINATES = (*SimulatedMotion.EE_POSE_COLUMNS, "alpha")
"""Coordinates of the workspace box: the EE pose z = [x_E … ψ_E] and the circle angle α."""


@dataclass(frozen=True)
class CueQuantities:
    """Extremes, scale factors and cue errors of one simulated ride (SI units).

    ``pose_min``/``pose_max``: z^min, z^max per box coordinate (Tab. 5.12 remark 2);
    ``max_abs_phi``/``max_abs_theta``: max|φ_S|, max|θ_S| (C1*); ``max_omega_*`` and
    ``max_omega_dot_*``: max|ω_S|, max|ω̇_S| per axis (C2*); ``f_T`` = h·max|ω̇_Sx| (C5 of
    Tab. 5.5); ``k``, ``k_S1``, ``k_S``, ``k_a`` (eq. 5.15, C5*); ``e_f_sh``/``e_f_sh_surge``
    lateral and surge max shape errors (C3*, Tab. 6.1); ``phi_final`` φ_S(t_f) (J_Wo).
    """

    pose_min: Mapping[str, float]
    pose_max: Mapping[str, float]
    max_abs_phi: float
    max_abs_theta: float
    max_omega_roll: float
    max_omega_pitch: float
    max_omega_dot_roll: float
    max_omega_dot_pitch: float
    f_T: float
    k: float
    k_S1: float
    k_S: float
    k_a: float
    e_f_sh: float
    e_f_sh_surge: float
    phi_final: float

    def max_omega(self, pitch: bool) -> float:
        """Governing max|ω_S| over the axes C2* covers (roll, and pitch if ``pitch``)."""
        return max(self.max_omega_roll, self.max_omega_pitch) if pitch else self.max_omega_roll

    def max_omega_dot(self, pitch: bool) -> float:
        """Governing max|ω̇_S| over the axes C2* covers."""
        return max(self.max_omega_dot_roll, self.max_omega_dot_pitch) if pitch else self.max_omega_dot_roll

    def max_shape_error(self, surge: bool) -> float:
        """Governing e*_f,sh over the axes C3* covers (lateral, and surge if ``surge``)."""
        return max(self.e_f_sh, self.e_f_sh_surge) if surge else self.e_f_sh


def _series(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def force_signals(motion: SimulatedMotion) -> tuple[np.ndarray, np.ndarray]:
    """(f_V, f_S) as (2, N) arrays, rows surge x and lateral y; f_V is the scaled target."""
    return np.vstack((motion.f_Vx, motion.f_Vy)), np.vstack((motion.f_x, motion.f_y))


def cue_quantities(motion: SimulatedMotion, profile: CriteriaProfile,
                   force_errors: CueErrors | None = None) -> CueQuantities:
    """Evaluate the scalar criteria quantities of ``motion`` (eq. 5.4-5.5, 5.15, Tab. 5.8).

    ``force_errors`` may pass the already computed ``cue_errors`` of ``force_signals``.
    """
    if force_errors is None:
        force_errors = cue_errors(*force_signals(motion))
    lo, hi = kernels.pose_extremes(np.ascontiguousarray(motion.ee_pose, dtype=float), _series(motion.alpha))
    abs_shape = kernels.row_max_abs(np.ascontiguousarray(force_errors.shape))
    rate = [kernels.max_abs(_series(x)) for x in (motion.omega_x, motion.omega_y, motion.omega_dot_x,
                                                   motion.omega_dot_y)]
    k_S1 = mca_scale_factor(motion.f_y, motion.f_Vy)
    return CueQuantities(
        pose_min=dict(zip(POSE_COORDINATES, lo.tolist(), strict=True)),
        pose_max=dict(zip(POSE_COORDINATES, hi.tolist(), strict=True)),
        max_abs_phi=float(kernels.max_abs(_series(motion.phi))),
        max_abs_theta=float(kernels.max_abs(_series(motion.theta))),
        max_omega_roll=float(rate[0]),
        max_omega_pitch=float(rate[1]),
        max_omega_dot_roll=float(rate[2]),
        max_omega_dot_pitch=float(rate[3]),
        f_T=profile.h * float(rate[2]),
        k=float(motion.target.k),
        k_S1=k_S1,
        k_S=global_scale_factor(motion.target.k, k_S1),
        k_a=translational_ratio(motion.a_Sy, motion.f_Vy),
        e_f_sh=float(abs_shape[1]),
        e_f_sh_surge=float(abs_shape[0]),
        phi_final=float(np.asarray(motion.phi)[-1]),
    )
