"""The data objects that flow track -> scale -> MCA -> plant -> criteria.

Conventions (SPEC §1, thesis ch. 3): SI units, uniform time grid, Bryant angles
roll φ, pitch θ, yaw ψ (eq. 3.3, ``R = Rot(Z,ψ)·Rot(Y,θ)·Rot(X,φ)``).  All vector
maths is right-handed with Z up; the lateral axis ``Y_S`` is the tangential
direction ``e_α`` of the Robocoaster circle.  With that choice the thesis's own
formulas hold with their printed signs: ``f_y = a_y + g·sinφ`` (eq. 3.8-3.9) and
``f_y ≈ a_Sy + g·φ − r_Sz·φ̈`` for a rotation centre below the head (eq. 4.39).
The thesis calls the positive lateral direction "to the right"; it is the same
axis, only named differently.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mcas.errors import FieldError

if TYPE_CHECKING:  # pragma: no cover
    from mcas.plant.profile import PlantProfile
    from mcas.plant.robot_check import RobotCheck
    from mcas.tracks.track import Track

G = 9.81
"""Gravity acceleration used throughout the thesis (m/s², ch. 3.4)."""


@dataclass(frozen=True)
class Target:
    """A track with the outer scale factor k applied (thesis Fig. 5.11).

    ``f_y`` and ``omega_x`` are the *scaled* MCA inputs ``k·f_Vy`` and ``k·ω_Vx``;
    the unscaled ones stay reachable through ``track``.
    """

    track: Track
    k: float

    @property
    def t(self) -> np.ndarray:
        return self.track.t

    @property
    def Ts(self) -> float:
        return self.track.Ts

    @property
    def f_y(self) -> np.ndarray:
        return self.k * self.track.f_y

    @property
    def omega_x(self) -> np.ndarray:
        return self.k * self.track.omega_x


def scale(track: Track, k: float) -> Target:
    """Apply the outer scale factor k to a track (thesis Fig. 5.11)."""
    if not np.isfinite(k) or k <= 0:
        raise FieldError("scale", f"k must be a positive finite number, got {k!r}")
    return Target(track=track, k=float(k))


@dataclass(frozen=True)
class CylindricalMotion:
    """Head (K_S ≡ K_Ps) motion given natively in cylindrical coordinates (eq. 4.4).

    Produced by CLG and ADSK (thesis 4.1.2, 4.2.2), which carry their own inertial
    compensation; the plant then uses ``theta`` as given instead of its own
    centripetal compensation.  Derivatives that are ``None`` are computed by the
    plant with second-order central differences (``numpy.gradient``).
    """

    R: np.ndarray
    alpha: np.ndarray
    z: np.ndarray
    theta: np.ndarray
    R_dot: np.ndarray | None = None
    R_ddot: np.ndarray | None = None
    alpha_dot: np.ndarray | None = None
    alpha_ddot: np.ndarray | None = None
    z_dot: np.ndarray | None = None
    z_ddot: np.ndarray | None = None


@dataclass(frozen=True)
class MCAOutput:
    """What every MCA hands to the plant (SPEC §3).

    ``a_Sy`` is the lateral (tangential) acceleration of the rotation centre along
    its circle, ``phi`` the roll tilt φ_S.  ``S_y``/``v_y`` may be given when the
    MCA integrates them itself (state-space MCAs); otherwise the plant integrates
    ``a_Sy`` with the trapezoidal rule.  ``rotation_centre`` is the head position
    relative to the centre of rotation in the simulator frame, (forward, up) in m:
    (0, 0) rotates about the head (K_S ≡ K_Ps); OpT/OpTYM rotate about the EE,
    r_Sz = 0.55 m below the head (eq. 4.39).
    """

    t: np.ndarray
    a_Sy: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray | None = None
    S_y: np.ndarray | None = None
    v_y: np.ndarray | None = None
    rotation_centre: tuple[float, float] = (0.0, 0.0)
    cylindrical: CylindricalMotion | None = None
    internals: Mapping[str, np.ndarray] = field(default_factory=dict)
    assumptions: tuple[str, ...] = ()


@dataclass(frozen=True)
class SimulatedMotion:
    """The ride as the passenger feels it and as the robot moves (SPEC §3).

    Head quantities are in the head frame K_Ps (full nonlinear specific force,
    eq. 3.7-3.8); angular velocities are body rates of K_S obtained from the
    Bryant-angle rates by inverting eq. 3.4-3.5.  ``ee_pose`` columns are
    ``[x_E, y_E, z_E, φ_E, θ_E, ψ_E]`` in K_0; ``robot`` the robot's axis histories and whether it
    can drive the ride (the KRSS check, ``mcas.plant.robot_check``).
    """

    target: Target
    t: np.ndarray
    a_Sy: np.ndarray
    f_x: np.ndarray
    f_y: np.ndarray
    f_z: np.ndarray
    omega_x: np.ndarray
    omega_y: np.ndarray
    omega_z: np.ndarray
    omega_dot_x: np.ndarray
    omega_dot_y: np.ndarray
    omega_dot_z: np.ndarray
    S_y: np.ndarray
    alpha: np.ndarray
    R: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    theta: np.ndarray
    psi: np.ndarray
    ee_pose: np.ndarray
    plant: PlantProfile
    mca_name: str = ""
    internals: Mapping[str, np.ndarray] = field(default_factory=dict)
    assumptions: tuple[str, ...] = ()
    robot: RobotCheck | None = None

    EE_POSE_COLUMNS = ("x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E")

    @property
    def Ts(self) -> float:
        return float(self.t[1] - self.t[0])

    @property
    def f_Vy(self) -> np.ndarray:
        """Scaled target lateral specific force k·f_Vy."""
        return self.target.f_y

    @property
    def f_Vx(self) -> np.ndarray:
        """Scaled target surge specific force (zero: roll/sway problem, SPEC §2)."""
        return np.zeros_like(self.t)

    @property
    def omega_Vx(self) -> np.ndarray:
        """Scaled target roll rate k·ω_Vx."""
        return self.target.omega_x

    @property
    def omega_Vy(self) -> np.ndarray:
        """Target pitch rate (zero for planar tracks)."""
        return np.zeros_like(self.t)
