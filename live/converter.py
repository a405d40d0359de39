"""The circular trajectory converter sample by sample (thesis 4.7, Fig. 4.15): the EE pose of the
whole-ride plant (``mcas.plant.robocoaster.simulate_plant``) computed online from one MCA step.

Only the pose is needed online, and every part of it is causal: the rotation centre's α from
S_y/R_c (S_y, v_y from the MCA when it integrates them, else the plant's trapezoid rule), the pitch θ
from the centripetal compensation (eq. 4.8, 4.11) through the same rate/acceleration limiter
(``mcas.blocks.rate_limiter.RateLimiter``), ψ = α, and the EE position of eq. 3.3 and 3.2 through the
plant's own compiled sample kernel (``ee_pose_sample``).  Native cylindrical MCAs (CLG, ADSK) give
(R, α, z, θ) directly.
"""

from __future__ import annotations

import math

import numpy as np

from mcas.algorithms.base import StepOutput
from mcas.blocks.rate_limiter import RateLimiter
from mcas.errors import FieldError
from mcas.motion import G
from mcas.plant.pose_sample import ee_pose_sample
from mcas.plant.profile import PlantProfile


class CircularConverter:
    """EE pose [x_E, y_E, z_E, φ_E, θ_E, ψ_E] of each MCA step, written into (and returned as) ``pose``."""

    def __init__(self, profile: PlantProfile, Ts: float, rotation_centre: tuple[float, float] = (0.0, 0.0)):
        d_fwd, d_up = (float(v) for v in rotation_centre)
        self.profile, self.Ts = profile, float(Ts)
        self.R_c = profile.head_radius - d_fwd
        if not self.R_c > 0.0:
            raise FieldError("rotation_centre", f"forward offset {d_fwd} m puts the centre of rotation at "
                                                f"radius {self.R_c} m (must be > 0)")
        self.z_c = profile.head_height - d_up
        self._d = np.array([d_fwd, 0.0, d_up])
        self._ee_offset = np.array([profile.b_E, 0.0, profile.a_E])
        self._sc, self._m, self._p_H = np.empty((6, 1)), np.empty((3, 3)), np.empty(3)
        self.pose = np.empty(6)
        self._pitch = (RateLimiter(self.Ts, profile.pitch_margin * profile.pitch_rate_limit,
                                   profile.pitch_margin * profile.pitch_accel_limit)
                       if profile.compensate_centripetal else None)
        self.reset()

    def reset(self) -> None:
        self._k = 0
        self._a = self._v = self._S = 0.0
        if self._pitch is not None:
            self._pitch.reset()

    def step(self, out: StepOutput) -> np.ndarray:
        if out.cylindrical is not None:
            R, alpha, z, theta = out.cylindrical
            ee_pose_sample(R, alpha, z, out.phi, theta, alpha, self._d, self._ee_offset, self._sc, self._m,
                           self._p_H, self.pose)
            return self.pose
        Ts, first = self.Ts, self._k == 0
        a = out.a_Sy
        if out.S_y is not None and out.v_y is None:
            raise FieldError("stepper.v_y", "an MCA that gives S_y must give v_y (the plant would "
                                            "differentiate S_y centrally, which needs the next sample)")
        if out.v_y is not None:
            v = out.v_y
        else:
            v = 0.0 if first else self._v + Ts * (a + self._a) / 2.0
        if out.S_y is not None:
            S = out.S_y
        else:
            S = 0.0 if first else self._S + Ts * (v + self._v) / 2.0
        self._k += 1
        self._a, self._v, self._S = a, v, S
        alpha, alpha_dot = S / self.R_c, v / self.R_c
        theta = 0.0
        if self._pitch is not None:
            load = self.profile.head_radius * alpha_dot**2 / G
            theta = self._pitch.step(-math.asin(min(max(load, -1.0), 1.0)))
        ee_pose_sample(self.R_c, alpha, self.z_c, out.phi, theta, alpha, self._d, self._ee_offset, self._sc,
                       self._m, self._p_H, self.pose)
        return self.pose
