"""The plant's EE pose one sample at a time, for the live ride (``live.converter``).

The same arithmetic as the whole-ride plant (``mcas.plant.robocoaster``: eq. 3.3, then eq. 3.2), on
caller-owned buffers so a real-time loop allocates nothing. Kept in a module of its own: the offline
ride never calls it, so its compiled code is not part of what every ride needs (the compile notice
of the CLI counts those).
"""

from __future__ import annotations

import math

from mcas.kernels import compiled
from mcas.plant.robocoaster import _place, _rotation


@compiled
def ee_pose_sample(R, alpha, z, phi, theta, psi, d, ee_offset, sc, m, p_H, ee):
    """One sample's EE pose ``ee`` (6,) [x_E, y_E, z_E, φ, θ, ψ] from the rotation centre's
    cylindrical coordinates (R, α, z) and the cabin's Bryant angles: eq. 3.3 then eq. 3.2, the
    arithmetic of the whole-ride plant (``_head_motion``).  ``sc`` (6, 1), ``m`` (3, 3) and ``p_H`` (3,)
    are caller-owned scratch buffers, so a real-time loop allocates nothing."""
    sc[0, 0], sc[1, 0] = math.sin(phi), math.cos(phi)
    sc[2, 0], sc[3, 0] = math.sin(theta), math.cos(theta)
    sc[4, 0], sc[5, 0] = math.sin(psi), math.cos(psi)
    _rotation(sc, 0, m)
    _place(m, R, math.cos(alpha), math.sin(alpha), z, d, ee_offset, p_H, ee)
    ee[3], ee[4], ee[5] = phi, theta, psi
