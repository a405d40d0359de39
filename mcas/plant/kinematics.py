"""The robot that moves the cabin: a serial chain from a standard Denavit-Hartenberg table (thesis 3.1).

The thesis's robot is a KUKA KR500/1 TÜV Robocoaster; it starts at the axis values of eq. 3.1 with
the EE at eq. 3.2, K_E's X_E down, Z_E forward (radially out), Y_E left (3.2.2), and the
controller receives axis value sets every 12 ms (3.1).  The shipped table (``data/robocoaster.yaml``,
``robot:``) is the KR 500-1 of the FreeCAD robot workbench, ``src/Mod/Robot/Lib/Kuka/kr500_1.csv``.

Conventions (standard DH, as the table): link i is T_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i) with the
joint angle θ_i = theta_i + rot_dir_i·q_i; the axis ranges, speeds and accelerations are on q.
Internally everything is SI (m, rad, rad/s); the controller's convention (A1..A6 in degrees) is
``degrees``/``radians``.  The EE frame K_E is the flange frame moved by ``flange_to_ee``.

``forward`` is the chain's product; ``inverse`` the closed-form solution of a chain with a spherical
wrist (axes 4-6 intersect; the KUKA family: d2 = d3 = 0, α2 = 0, |α1| = |α3| = |α4| = |α5| = 90°,
a4 = a5 = a6 = d5 = 0): the wrist centre gives A1 (front branch) and the planar A2/A3 triangle, the
rest of the rotation gives A4-A6.  Of the two elbow and two wrist branches it takes the one nearest
the previous axis values (2π-unwrapped), so a ride followed from ``q_start`` (eq. 3.1) stays on
eq. 3.1's configuration.  At a wrist singularity (sin θ5 = 0) the A4/A6 split is not determined:
A4 is held at its previous value and A6 takes the rest, so the history stays continuous.

The kinematic plant is selected by the profile (``robot.kind``, :data:`KINEMATICS_KINDS`); anything
with the :class:`Kinematics` members (a hexapod, say) can stand in without touching MCAs or criteria.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any, Protocol

import numpy as np

from mcas.errors import FieldError
from mcas.kernels import compiled, inlined

REACHABLE = 0
"""``inverse`` status: the pose is reachable and the wrist regular."""
WRIST_SINGULAR = 1
"""``inverse`` status bit: sin θ5 = 0, A4 held, A6 takes the rest of the rotation."""
OUT_OF_REACH = 2
"""``inverse`` status bit: the wrist centre is beyond the arm's stretch (or inside its fold); the axes
are those of the nearest stretched/folded arm."""
A1_HELD = 4
"""Internal ``_directions`` bit: the wrist centre is on the A1 axis, A1 is held at the previous value."""

SINGULAR_EPS = 1e-12
"""|sin θ5| below which the wrist counts as exactly singular (A4 held)."""

EE_START_ORIENTATION = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""K_E at the start pose in K_0 (3.2.2): columns X_E = −Z_0 (down), Y_E = Y_0 (left), Z_E = X_0 (forward)."""
EE_START = tuple(float(v) for v in EE_START_ORIENTATION.ravel())
""":data:`EE_START_ORIENTATION` row-major, a compile-time constant of the compiled loops."""


def degrees(q: Any) -> np.ndarray:
    """Axis values in the controller's convention (degrees) from radians."""
    return np.rad2deg(np.asarray(q, dtype=float))


def radians(q_deg: Any) -> np.ndarray:
    """Axis values in radians from the controller's degrees."""
    return np.deg2rad(np.asarray(q_deg, dtype=float))


class Kinematics(Protocol):
    """What the plant needs from a kinematic plant: the axes of an EE pose history and their limits.

    Limits are sequences over the axes in SI (rad, rad/s, rad/s² for revolute axes; ``limit_arrays``
    as float arrays); ``axis_unit`` is the unit the reports use ("deg" for revolute axes) and
    ``to_report_unit`` converts to it.  A hexapod would be another implementation (actuator
    lengths in m), selected by the profile's ``robot.kind`` (:data:`KINEMATICS_KINDS`).
    """

    kind: str
    name: str
    axis_names: tuple[str, ...]
    axis_unit: str
    q_min: tuple[float, ...]
    q_max: tuple[float, ...]
    qd_max: tuple[float, ...]
    qdd_max: tuple[float, ...]
    assumptions: tuple[str, ...]

    def solve(self, poses: np.ndarray, trig: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Q (n, axes), status (n,), reach margin (n,) in m) of an EE pose history (n, 6); ``trig``
        the sines and cosines of its angles (6, n) when the caller has them (``bryant_trig``)."""

    @property
    def limit_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q_min, q_max, qd_max, qdd_max) as float arrays over the axes (SI)."""

    def forward_many(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(P (n, 3), Rs (n, 3, 3)) of the EE for axis values Q."""

    def to_report_unit(self, q: np.ndarray) -> np.ndarray:
        """Axis values (or rates, accelerations) in ``axis_unit``."""


@dataclass(frozen=True)
class SerialRobot:
    """A 6-axis serial robot from a standard DH table (internally m, rad, rad/s, rad/s²).

    ``dh`` rows are (a, alpha, d, theta, rot_dir) per axis; ``q_start`` is the start pose (eq. 3.1);
    ``flange_to_ee`` the EE origin in the flange frame (m), ``flange_to_ee_rotation`` K_E's axes in
    the flange frame (row-major 3×3; identity: K_E is the flange frame).
    """

    name: str
    dh: tuple[tuple[float, float, float, float, float], ...]
    q_min: tuple[float, ...]
    q_max: tuple[float, ...]
    qd_max: tuple[float, ...]
    qdd_max: tuple[float, ...]
    q_start: tuple[float, ...]
    flange_to_ee: tuple[float, float, float] = (0.0, 0.0, 0.0)
    flange_to_ee_rotation: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    source: str = ""
    assumptions: tuple[str, ...] = ()
    kind: str = "serial"
    axis_names: tuple[str, ...] = ("A1", "A2", "A3", "A4", "A5", "A6")
    axis_unit: str = "deg"

    def __post_init__(self) -> None:
        check_spherical_wrist(self.dh)

    @cached_property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dh (6, 5), flange->EE rotation (3, 3), flange->EE offset (3,)) for the compiled kernels."""
        rotation = np.array(self.flange_to_ee_rotation, dtype=float).reshape(3, 3)
        return np.array(self.dh, dtype=float), rotation, np.array(self.flange_to_ee, dtype=float)

    @cached_property
    def start(self) -> np.ndarray:
        """``q_start`` as an array (rad)."""
        return np.array(self.q_start, dtype=float)

    @cached_property
    def geometry(self) -> tuple[float, ...]:
        """The inverse kinematics' per-robot constants (``_geometry``), a tuple: the compiled loops take
        it by value (an array handed to their helpers would be reference-counted every sample)."""
        return tuple(float(v) for v in _geometry(*self.arrays, self.start))

    @cached_property
    def limit_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q_min, q_max, qd_max, qdd_max) as arrays (rad, rad/s, rad/s²)."""
        return tuple(np.array(v, dtype=float) for v in (self.q_min, self.q_max, self.qd_max, self.qdd_max))

    def solve(self, poses: np.ndarray, trig: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        poses = np.ascontiguousarray(poses, dtype=float)
        if trig is None:
            trig = bryant_trig(*(np.ascontiguousarray(poses[:, j]) for j in (3, 4, 5)))
        Qt, status, reach = _axes_kernel(self.arrays[0], self.geometry, poses, trig, self.start)
        return Qt.T, status, reach

    def forward_many(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return forward_many(self, Q)

    def to_report_unit(self, q: np.ndarray) -> np.ndarray:
        return degrees(q)


def check_spherical_wrist(dh: tuple[tuple[float, ...], ...], where: str = "robot.dh") -> None:
    """Refuse a DH table the closed-form inverse does not solve (a FieldError naming the entry)."""
    if len(dh) != 6 or any(len(row) != 5 for row in dh):
        raise FieldError(where, "a serial robot needs 6 rows of (a, alpha, d, theta, rot_dir)")
    zero = {(1, 2): "d", (2, 2): "d", (3, 0): "a", (4, 0): "a", (4, 2): "d", (5, 0): "a"}
    for (i, j), name in zero.items():
        if abs(dh[i][j]) > 1e-12:
            raise FieldError(f"{where}.{i}.{name}", "must be 0 for the spherical-wrist inverse kinematics")
    if abs(dh[1][1]) > 1e-12:
        raise FieldError(f"{where}.1.alpha", "must be 0 (A2 and A3 parallel)")
    for i in (0, 2, 3, 4):
        if abs(abs(dh[i][1]) - math.pi / 2) > 1e-9:
            raise FieldError(f"{where}.{i}.alpha", "must be +-90 deg for the spherical-wrist inverse")
    for i, row in enumerate(dh):
        if row[4] not in (1.0, -1.0):
            raise FieldError(f"{where}.{i}.rot_dir", f"must be 1 or -1, got {row[4]!r}")
    if abs(dh[1][0]) < 1e-9 or abs(dh[2][0]) + abs(dh[3][2]) < 1e-9:
        raise FieldError(f"{where}.1.a", "the arm's links (a2 and a3/d4) must have length")


# --- compiled kernels


@compiled
def _link(dh, i, q, out):
    """Homogeneous 4×4 of DH link i at axis value q (joint angle theta + rot_dir·q) into ``out``."""
    a, alpha, d = dh[i, 0], dh[i, 1], dh[i, 2]
    th = dh[i, 3] + dh[i, 4] * q
    ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = ct, -st * ca, st * sa, a * ct
    out[1, 0], out[1, 1], out[1, 2], out[1, 3] = st, ct * ca, -ct * sa, a * st
    out[2, 0], out[2, 1], out[2, 2], out[2, 3] = 0.0, sa, ca, d
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@compiled
def _forward_into(dh, R_fe, p_fe, q, p_out, R_out):
    """EE position and K_E rotation in K_0 for axis values q (rad): T = T_1⋯T_6 · T_flange→EE."""
    T = np.eye(4)
    L = np.empty((4, 4))
    for i in range(6):
        _link(dh, i, q[i], L)
        T = T @ L
    for r in range(3):
        p_out[r] = T[r, 3] + T[r, 0] * p_fe[0] + T[r, 1] * p_fe[1] + T[r, 2] * p_fe[2]
        for c in range(3):
            R_out[r, c] = T[r, 0] * R_fe[0, c] + T[r, 1] * R_fe[1, c] + T[r, 2] * R_fe[2, c]


@compiled
def _forward_many_kernel(dh, R_fe, p_fe, Q):
    n = Q.shape[0]
    P = np.empty((n, 3))
    Rs = np.empty((n, 3, 3))
    for k in range(n):
        _forward_into(dh, R_fe, p_fe, Q[k], P[k], Rs[k])
    return P, Rs


@inlined
def _near(x, ref):
    """x shifted by a multiple of 2π to lie nearest ``ref``."""
    return x + 2.0 * math.pi * math.floor((ref - x) * (0.5 / math.pi) + 0.5)


@compiled
def _geometry(dh, R_fe, p_fe, q_start):
    """Per-robot constants of the inverse (see ``_directions``): sin/cos of every α (0-11),
    L = |(a3, d4·sin α3)| (12), β = atan2(d4·sin α3, a3) (13), the arm's stretch and fold (14, 15),
    cos/sin β (16, 17), the elbow branch of ``q_start`` (18: sign of γ = θ3 − β, −1 or +1), 1 when K_E
    is the flange frame (no flange→EE transform to apply) else 0 (19), a1, d1, a2, d6 (20-23), the
    flange→EE rotation row-major (24-32) and offset (33-35)."""
    g = np.empty(36)
    for i in range(6):
        g[2 * i], g[2 * i + 1] = math.sin(dh[i, 1]), math.cos(dh[i, 1])
    for i in (0, 2, 3, 4):  # the ±90° twists (check_spherical_wrist): exactly ±1 and 0
        g[2 * i], g[2 * i + 1] = (1.0 if g[2 * i] > 0.0 else -1.0), 0.0
    e = dh[3, 2] * g[4]
    g[12] = math.hypot(dh[2, 0], e)
    g[13] = math.atan2(e, dh[2, 0])
    g[14] = abs(dh[1, 0]) + g[12]
    g[15] = abs(abs(dh[1, 0]) - g[12])
    g[16], g[17] = math.cos(g[13]), math.sin(g[13])
    g[18] = -1.0 if _near(dh[2, 3] + dh[2, 4] * q_start[2] - g[13], 0.0) < 0.0 else 1.0
    g[19] = 1.0 if np.all(R_fe == np.eye(3)) and np.all(p_fe == 0.0) else 0.0
    g[20], g[21], g[22], g[23] = dh[0, 0], dh[0, 2], dh[1, 0], dh[5, 2]
    for i in range(3):
        for j in range(3):
            g[24 + 3 * i + j] = R_fe[i, j]
        g[33 + i] = p_fe[i]
    return g


@inlined
def _step(x, y, ref, c_ref, s_ref):
    """The angle of the vector (x, y) nearest ``ref`` (cos/sin of ``ref`` given).

    ref + atan2(ref × v, ref · v): for the small step of one sample the atan is its series
    (|t| < 1e-3: 3 terms, |t| < 0.05: 7 terms; error < 1e-20), so a ride needs no atan2 per angle
    and sample.
    """
    dot = x * c_ref + y * s_ref
    cross = y * c_ref - x * s_ref
    if dot > 0.0:
        a = abs(cross)
        if a < 1e-3 * dot:
            t = cross / dot
            u = t * t
            return ref + t * (1.0 + u * (-1.0 / 3.0 + u * (1.0 / 5.0)))
        if a < 0.05 * dot:
            t = cross / dot
            u = t * t
            return ref + t * (1.0 + u * (-1.0 / 3.0 + u * (1.0 / 5.0 + u * (-1.0 / 7.0 + u * (
                1.0 / 9.0 + u * (-1.0 / 11.0 + u * (1.0 / 13.0)))))))
    return ref + math.atan2(cross, dot)


@inlined
def _directions(geo, p0, p1, p2, R, elbow, c1_held, s1_held):
    """The per-sample half of the closed-form IK of the spherical-wrist chain: no state but the elbow.

    For EE position (p0, p1, p2) and K_E rotation ``R`` (9 entries, row-major) returns the directions
    of every joint angle as a 15-tuple (cos/sin of θ1, θ2, γ = θ3 − β, and on the σ = +1 wrist branch
    of θ4, θ5, θ6 up to a positive factor; then M00, M10, M20 of R3ᵀ·R_f for a singular wrist), the
    status bits (with :data:`A1_HELD` when the wrist centre is on the A1 axis: then A1 is held at
    (``c1_held``, ``s1_held``)) and the reach margin of the wrist centre (m, < 0 out of reach).
    ``elbow`` is the sign of γ = θ3 − β of the branch followed (:func:`_elbow`).  Which multiple of
    2π, and which wrist branch σ, is :func:`_follow`'s, so the long arithmetic of a sample does not
    wait for the previous sample's.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    status = 0
    # flange pose: R_f = R·R_feᵀ, p_f = p − R_f·p_fe (the EE itself when K_E is the flange frame)
    if geo[19] > 0.5:
        f00, f01, f02, f10, f11, f12, f20, f21, f22 = R
        pf0, pf1, pf2 = p0, p1, p2
    else:
        f00 = r00 * geo[24] + r01 * geo[25] + r02 * geo[26]
        f01 = r00 * geo[27] + r01 * geo[28] + r02 * geo[29]
        f02 = r00 * geo[30] + r01 * geo[31] + r02 * geo[32]
        f10 = r10 * geo[24] + r11 * geo[25] + r12 * geo[26]
        f11 = r10 * geo[27] + r11 * geo[28] + r12 * geo[29]
        f12 = r10 * geo[30] + r11 * geo[31] + r12 * geo[32]
        f20 = r20 * geo[24] + r21 * geo[25] + r22 * geo[26]
        f21 = r20 * geo[27] + r21 * geo[28] + r22 * geo[29]
        f22 = r20 * geo[30] + r21 * geo[31] + r22 * geo[32]
        pf0 = p0 - (f00 * geo[33] + f01 * geo[34] + f02 * geo[35])
        pf1 = p1 - (f10 * geo[33] + f11 * geo[34] + f12 * geo[35])
        pf2 = p2 - (f20 * geo[33] + f21 * geo[34] + f22 * geo[35])
    # wrist centre W = p_f − d6·z5 with z5 = R_f·(0, sin α6, cos α6)
    d6, s6, c6 = geo[23], geo[10], geo[11]
    W0 = pf0 - d6 * (f01 * s6 + f02 * c6)
    W1 = pf1 - d6 * (f11 * s6 + f12 * c6)
    W2 = pf2 - d6 * (f21 * s6 + f22 * c6)
    # A1: front branch, the arm plane through Z_0 and W
    h = math.sqrt(W0 * W0 + W1 * W1)
    # W in frame 1 (R1 = Rz(θ1)·Rx(α1)): its x and y; z is 0 (d2 = d3 = 0); x = h − a1 on the front branch
    a1 = geo[20]
    if h < 1e-12:
        status |= A1_HELD
        c1, s1 = c1_held, s1_held
        wx = c1 * (W0 - a1 * c1) + s1 * (W1 - a1 * s1)
    else:
        inv = 1.0 / h
        c1, s1 = W0 * inv, W1 * inv
        wx = h - a1
    sa1, sa3 = geo[0], geo[4]   # sin α1, sin α3 = ±1 (cos = 0)
    wy = sa1 * (W2 - geo[21])
    # A2/A3: the triangle of a2 and L, γ = θ3 − β on the elbow branch followed
    a2, L = geo[22], geo[12]
    rho2 = wx * wx + wy * wy
    rho = math.sqrt(rho2)
    reach = min(geo[14] - rho, rho - geo[15])
    cg = (rho2 - a2 * a2 - L * L) / (2.0 * a2 * L)
    if cg > 1.0 or cg < -1.0:
        status |= OUT_OF_REACH
        cg = min(1.0, max(-1.0, cg))
    sg = elbow * math.sqrt(1.0 - cg * cg)
    c3, s3 = cg * geo[16] - sg * geo[17], sg * geo[16] + cg * geo[17]
    # θ2 = angle of w − angle of u = (a2 + L·cos γ, L·sin γ); |(x2, y2)| = |w|·|u|, |u|² by the
    # law of cosines (no wait for sin γ)
    ux, uy = a2 + L * cg, L * sg
    x2, y2 = wx * ux + wy * uy, wy * ux - wx * uy
    inv = 1.0 / math.sqrt(rho2 * (a2 * a2 + L * L + 2.0 * a2 * L * cg))
    c2, s2 = x2 * inv, y2 * inv
    # R3 = Rz(θ1)Rx(α1)·Rz(θ2 + θ3)Rx(α3) (α2 = 0; the ±90° twists make it sparse)
    c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
    s13 = sa1 * sa3
    m00, m01, m02 = c1 * c23, s1 * s13, c1 * s23 * sa3
    m10, m11, m12 = s1 * c23, -c1 * s13, s1 * s23 * sa3
    m20, m22 = sa1 * s23, -c23 * s13    # m21 = 0
    # G = R_f·Rx(α6)ᵀ: columns g0 = f0, g1 = c6·f1 + s6·f2, g2 = −s6·f1 + c6·f2
    g21 = c6 * f21 + s6 * f22
    g02, g12, g22 = -s6 * f01 + c6 * f02, -s6 * f11 + c6 * f12, -s6 * f21 + c6 * f22
    # M = R3ᵀ·G = Rz(θ4)Rx(α4)Rz(θ5)Rx(α5)Rz(θ6) (the entries the wrist needs)
    M00 = m00 * f00 + m10 * f10 + m20 * f20
    M02 = m00 * g02 + m10 * g12 + m20 * g22
    M10 = m01 * f00 + m11 * f10
    M12 = m01 * g02 + m11 * g12
    M20 = m02 * f00 + m12 * f10 + m22 * f20
    M21 = m02 * (c6 * f01 + s6 * f02) + m12 * (c6 * f11 + s6 * f12) + m22 * g21
    M22 = m02 * g02 + m12 * g12 + m22 * g22
    s4, s5 = geo[6], geo[8]
    c5 = -M22 * s4 * s5
    r5 = math.sqrt(M02 * M02 + M12 * M12)
    if r5 < SINGULAR_EPS:
        status |= WRIST_SINGULAR
    # σ = +1 wrist branch, (cos, sin) up to a positive factor: _step needs only their direction
    d = (c1, s1, c2, s2, cg, sg, s5 * M02, s5 * M12, c5, r5, s4 * M20, -s4 * M21, M00, M10, M20)
    return d, status, reach


@inlined
def _follow(geo, d, status, th, cs):
    """The in-order half of the IK: every angle of the directions ``d`` (:func:`_directions`) on the
    branch nearest the previous sample's, whose DH joint angles are ``th`` and their cos/sin ``cs`` (for
    A3 those of γ = θ3 − β; for A4-A6 up to a positive factor); returns this sample's (th, cs)."""
    c1, s1, c2, s2, cg, sg, c4, sn4, cc5, sn5, c6v, s6v, M00, M10, M20 = d
    if status & A1_HELD:
        t1, c1, s1 = th[0], cs[0], cs[1]
    else:
        t1 = _step(c1, s1, th[0], cs[0], cs[1])
    t2 = _step(c2, s2, th[1], cs[2], cs[3])
    t3 = _step(cg, sg, th[2] - geo[13], cs[4], cs[5]) + geo[13]
    if status & WRIST_SINGULAR:
        # θ5 = 0 or π: A4 held, A6 from N = (Rz(θ4)Rx(α4)Rz(θ5)Rx(α5))ᵀ·M = Rz(θ6)
        t4, c4, sn4 = th[3], math.cos(th[3]), math.sin(th[3])
        cc5, sn5 = (1.0 if cc5 >= 0.0 else -1.0), 0.0
        t5 = _step(cc5, sn5, th[4], cs[8], cs[9])
        s4, ca4, s5, ca5 = geo[6], geo[7], geo[8], geo[9]
        # columns 0 and 1 of A = Rz(θ4)Rx(α4)Rz(θ5)Rx(α5)
        x0, x1, x2 = cc5, sn5, 0.0
        y0, y1, y2 = -sn5 * ca5, cc5 * ca5, s5
        x1, x2 = ca4 * x1 - s4 * x2, s4 * x1 + ca4 * x2
        y1, y2 = ca4 * y1 - s4 * y2, s4 * y1 + ca4 * y2
        n00 = (c4 * x0 - sn4 * x1) * M00 + (sn4 * x0 + c4 * x1) * M10 + x2 * M20
        n10 = (c4 * y0 - sn4 * y1) * M00 + (sn4 * y0 + c4 * y1) * M10 + y2 * M20
        inv = 1.0 / math.sqrt(n00 * n00 + n10 * n10)
        c6v, s6v = n00 * inv, n10 * inv
        t6 = _step(c6v, s6v, th[5], cs[10], cs[11])
    else:
        # σ = +1 branch; σ = −1 is θ4 + π, −θ5, θ6 + π: take the one nearest the previous axes
        t4 = _step(c4, sn4, th[3], cs[6], cs[7])
        t5 = _step(cc5, sn5, th[4], cs[8], cs[9])
        t6 = _step(c6v, s6v, th[5], cs[10], cs[11])
        # σ = −1 moves the wrist by at least 2π − (σ = +1's move): only a move ≥ π/2 needs the comparison
        moved = abs(t4 - th[3]) + abs(t5 - th[4]) + abs(t6 - th[5])
        if moved >= 0.5 * math.pi:
            b4, b5, b6 = _near(t4 + math.pi, th[3]), _near(-t5, th[4]), _near(t6 + math.pi, th[5])
            if abs(b4 - th[3]) + abs(b5 - th[4]) + abs(b6 - th[5]) < moved:
                t4, t5, t6 = b4, b5, b6
                c4, sn4, sn5, c6v, s6v = -c4, -sn4, -sn5, -c6v, -s6v
    return (t1, t2, t3, t4, t5, t6), (c1, s1, c2, s2, cg, sg, c4, sn4, cc5, sn5, c6v, s6v)


@inlined
def _elbow(geo, cs):
    """The sign of γ = θ3 − β of the previous sample (``cs[5]``; at 0 the start pose's, ``geo[18]``)."""
    return -1.0 if cs[5] < 0.0 or (cs[5] == 0.0 and geo[18] < 0.0) else 1.0


@inlined
def _state(dh, geo, q):
    """The IK's state at axis values q: the DH joint angles θ and their cos/sin (for A3 those of
    γ = θ3 − β), as tuples."""
    th = (dh[0, 3] + dh[0, 4] * q[0], dh[1, 3] + dh[1, 4] * q[1], dh[2, 3] + dh[2, 4] * q[2],
          dh[3, 3] + dh[3, 4] * q[3], dh[4, 3] + dh[4, 4] * q[4], dh[5, 3] + dh[5, 4] * q[5])
    g = th[2] - geo[13]
    cs = (math.cos(th[0]), math.sin(th[0]), math.cos(th[1]), math.sin(th[1]), math.cos(g), math.sin(g),
          math.cos(th[3]), math.sin(th[3]), math.cos(th[4]), math.sin(th[4]),
          math.cos(th[5]), math.sin(th[5]))
    return th, cs


@inlined
def _solve_sample(dh, geo, p0, p1, p2, R, q_prev, q_out):
    """Closed-form IK of the spherical-wrist chain for EE position (p0, p1, p2) and K_E rotation ``R``
    (9 entries row-major): axis values (rad) into ``q_out`` on the branch nearest ``q_prev`` (may be
    the same array); returns the status bits.  Nothing allocated: the live ride calls it every RSI cycle.
    """
    th, cs = _state(dh, geo, q_prev)
    d, status, _ = _directions(geo, p0, p1, p2, R, _elbow(geo, cs), cs[0], cs[1])
    th, cs = _follow(geo, d, status, th, cs)
    for i in range(6):
        q_out[i] = (th[i] - dh[i, 3]) * dh[i, 4]
    return status & (WRIST_SINGULAR | OUT_OF_REACH)


@compiled(fastmath=True)
def _inverse_kernel(dh, geo, p, R, q_prev, q_out):
    """:func:`_solve_sample` of a position (3,) and rotation (3, 3)."""
    Rt = (R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1], R[2, 2])
    return _solve_sample(dh, geo, p[0], p[1], p[2], Rt, q_prev, q_out)


@compiled(fastmath=True)
def _pose_inverse_kernel(dh, geo, pose, q_prev, q_out):
    """:func:`_solve_sample` of a plant EE pose row [x_E, y_E, z_E, φ, θ, ψ] (eq. 3.3 times K_E's start
    orientation)."""
    R = _bryant_rotation(math.sin(pose[3]), math.cos(pose[3]), math.sin(pose[4]), math.cos(pose[4]),
                         math.sin(pose[5]), math.cos(pose[5]), EE_START)
    return _solve_sample(dh, geo, pose[0], pose[1], pose[2], R, q_prev, q_out)


@compiled
def bryant_trig(phi, theta, psi):
    """(6, n): sin φ, cos φ, sin θ, cos θ, sin ψ, cos ψ of Bryant angle histories (eq. 3.3), computed
    once for the plant's rates, its rotations and the robot's inverse kinematics."""
    n = phi.size
    sc = np.empty((6, n))
    for k in range(n):
        sc[0, k], sc[1, k] = math.sin(phi[k]), math.cos(phi[k])
        sc[2, k], sc[3, k] = math.sin(theta[k]), math.cos(theta[k])
        sc[4, k], sc[5, k] = math.sin(psi[k]), math.cos(psi[k])
    return sc


@inlined
def _times_column(a, b, c, R0, j):
    """The row (a, b, c) times column j of R0 (9 entries, row-major)."""
    return a * R0[j] + b * R0[3 + j] + c * R0[6 + j]


@inlined
def _bryant_rotation(sf, cf, st, ct, sp, cp, R0):
    """Rz(ψ)·Ry(θ)·Rx(φ) (eq. 3.3) from the sines and cosines of φ, θ, ψ (:func:`bryant_trig`) times R0,
    both as 9 entries row-major."""
    m00, m01, m02 = cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf
    m10, m11, m12 = sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf
    m20, m21, m22 = -st, ct * sf, ct * cf
    return (_times_column(m00, m01, m02, R0, 0), _times_column(m00, m01, m02, R0, 1),
            _times_column(m00, m01, m02, R0, 2), _times_column(m10, m11, m12, R0, 0),
            _times_column(m10, m11, m12, R0, 1), _times_column(m10, m11, m12, R0, 2),
            _times_column(m20, m21, m22, R0, 0), _times_column(m20, m21, m22, R0, 1),
            _times_column(m20, m21, m22, R0, 2))


@compiled
def _pose_rotation(phi, theta, psi):
    """K_E's rotation (3, 3) at the cabin's Bryant angles (eq. 3.3 times K_E's start orientation)."""
    R = _bryant_rotation(math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi),
                         math.cos(psi), EE_START)
    return np.array(R).reshape(3, 3)


@compiled(fastmath=True)
def _axes_kernel(dh, geo, poses, sc, q_start):
    """The axes of a whole EE pose history (n, 6) followed from ``q_start``: (Qᵀ (6, n), status, reach);
    ``sc`` the sines and cosines of the pose angles (:func:`bryant_trig`).  The arithmetic of
    :func:`_solve_sample`, sample after sample, its state in registers (tuples) instead of arrays and
    K_E's start orientation a compile-time constant; no array is handed to a helper inside the loop
    (numba would reference-count it every sample)."""
    n = poses.shape[0]
    Qt = np.empty((6, n))
    status = np.empty(n, dtype=np.int64)
    reach = np.empty(n)
    th, cs = _state(dh, geo, q_start)
    elbow = _elbow(geo, cs)    # the elbow branch never changes along a ride (sin γ keeps its sign)
    for k in range(n):
        R = _bryant_rotation(sc[0, k], sc[1, k], sc[2, k], sc[3, k], sc[4, k], sc[5, k], EE_START)
        d, s, m = _directions(geo, poses[k, 0], poses[k, 1], poses[k, 2], R, elbow, cs[0], cs[1])
        th, cs = _follow(geo, d, s, th, cs)
        status[k] = s & (WRIST_SINGULAR | OUT_OF_REACH)
        reach[k] = m
        for i in range(6):
            Qt[i, k] = (th[i] - dh[i, 3]) * dh[i, 4]
    return Qt, status, reach


# --- public API


def forward(robot: SerialRobot, q: Any) -> tuple[np.ndarray, np.ndarray]:
    """EE position (3,) in K_0 [m] and K_E rotation (3, 3) for axis values q (6,) in rad."""
    dh, R_fe, p_fe = robot.arrays
    p, R = np.empty(3), np.empty((3, 3))
    _forward_into(dh, R_fe, p_fe, np.ascontiguousarray(q, dtype=float), p, R)
    return p, R


def forward_many(robot: SerialRobot, Q: Any) -> tuple[np.ndarray, np.ndarray]:
    """EE positions (n, 3) and rotations (n, 3, 3) for axis values Q (n, 6) in rad."""
    dh, R_fe, p_fe = robot.arrays
    return _forward_many_kernel(dh, R_fe, p_fe, np.ascontiguousarray(np.atleast_2d(Q), dtype=float))


def ee_pose_to_matrix(pose6: Any) -> tuple[np.ndarray, np.ndarray]:
    """Position and K_E rotation of a plant EE pose row [x_E, y_E, z_E, φ_E, θ_E, ψ_E].

    The position is absolute in K_0; the angles are the cabin's Bryant angles (eq. 3.3), the
    rotation of K_E relative to its start pose, so ⁰R_E = Rz(ψ)·Ry(θ)·Rx(φ)·⁰R_E(0) with ⁰R_E(0)
    = :data:`EE_START_ORIENTATION` (K_E is fixed in the cabin, K_S = K_0 at the start).
    """
    pose = np.asarray(pose6, dtype=float)
    return pose[:3].copy(), _pose_rotation(float(pose[3]), float(pose[4]), float(pose[5]))


def inverse(robot: SerialRobot, p: Any, R: Any, q_prev: Any) -> tuple[np.ndarray, int]:
    """Axis values (6,) rad reaching EE position p and K_E rotation R, on the branch nearest ``q_prev``.

    Status: :data:`REACHABLE`, or the bits :data:`WRIST_SINGULAR` / :data:`OUT_OF_REACH`.
    """
    q = np.empty(6)
    p, R, q_prev = (np.ascontiguousarray(a, dtype=float) for a in (p, R, q_prev))
    return q, int(_inverse_kernel(robot.arrays[0], robot.geometry, p, R, q_prev, q))


def inverse_pose_into(robot: SerialRobot, pose: np.ndarray, q_prev: np.ndarray, q_out: np.ndarray) -> int:
    """:func:`inverse` of a plant EE pose row (6,) into ``q_out`` (rad; may be ``q_prev`` itself), the
    status returned: no array allocated, for a real-time loop (the live ride, every RSI cycle)."""
    return int(_pose_inverse_kernel(robot.arrays[0], robot.geometry, pose, q_prev, q_out))


def axes_from_poses(robot: SerialRobot, poses: Any) -> tuple[np.ndarray, np.ndarray]:
    """Axis values Q (n, 6) rad and status (n,) of a whole EE pose history (n, 6), from ``q_start``."""
    Q, status, _ = robot.solve(np.atleast_2d(poses))
    return Q, status


# --- profile block

KR500_1_SOURCE = "FreeCAD robot workbench, src/Mod/Robot/Lib/Kuka/kr500_1.csv (KUKA KR 500-1, standard DH)"

def robot_assumptions(qdd_max_deg: tuple[float, ...]) -> tuple[str, ...]:
    """The readings of the shipped robot where the KUKA table and the thesis are silent."""
    qdd = ", ".join(f"A{i + 1} {v:g}" for i, v in enumerate(qdd_max_deg))
    return (
        "robot: KUKA KR 500-1 from the FreeCAD robot workbench table kr500_1.csv (standard DH, axis "
        "ranges and speeds); the Robocoaster's TUeV settings may restrict them further (not in the thesis)",
        f"robot: axis acceleration limits ({qdd} deg/s^2, plant profile robot.qdd_max) are an mcatune "
        "default, not in the KUKA table nor the thesis",
        "robot: K_E is the flange frame (no tool offset, robot.flange_to_ee); FK(eq. 3.1) lands 10 mm from "
        "eq. 3.2 with K_E's orientation",
        "robot: inverse kinematics on the front, eq. 3.1 branch (nearest previous axes); at a wrist "
        "singularity (A5 = 0) A4 is held and A6 takes the rest",
    )


def _floats(value: Any, n: int, where: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise FieldError(where, f"expected {n} numbers, got {value!r}") from None
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise FieldError(where, f"expected {n} finite numbers, got {value!r}")
    return out


def serial_robot_from_mapping(data: Mapping[str, Any], where: str = "robot") -> SerialRobot:
    """A :class:`SerialRobot` from the profile's ``robot`` block (lengths mm, angles deg, as the table).

    ``dh`` rows: [a mm, alpha deg, d mm, theta deg, rot_dir, q_max deg, q_min deg, qd_max deg/s];
    ``qdd_max`` deg/s² per axis; ``q_start`` deg (eq. 3.1); ``flange_to_ee`` mm;
    ``flange_to_ee_rotation`` 3×3 rows.
    """
    unknown = sorted(set(data) - {"kind", "name", "source", "dh", "qdd_max", "q_start", "flange_to_ee",
                                  "flange_to_ee_rotation", "assumptions"})
    if unknown:
        raise FieldError(f"{where}.{unknown[0]}", "unknown robot field")
    rows = data.get("dh")
    if not isinstance(rows, (list, tuple)) or len(rows) != 6:
        raise FieldError(f"{where}.dh", "expected 6 rows [a, alpha, d, theta, rot_dir, q_max, q_min, qd_max]")
    table = [_floats(row, 8, f"{where}.dh.{i}") for i, row in enumerate(rows)]
    for i, row in enumerate(table):
        if not row[6] < row[5]:
            raise FieldError(f"{where}.dh.{i}", "q_min must be below q_max")
        if not row[7] > 0:
            raise FieldError(f"{where}.dh.{i}", "axis speed qd_max must be > 0")
    dh = tuple((r[0] / 1000.0, math.radians(r[1]), r[2] / 1000.0, math.radians(r[3]), r[4]) for r in table)
    check_spherical_wrist(dh, f"{where}.dh")
    qdd = _floats(data.get("qdd_max"), 6, f"{where}.qdd_max")
    if not all(v > 0 for v in qdd):
        raise FieldError(f"{where}.qdd_max", "axis accelerations must be > 0")
    q_start = _floats(data.get("q_start"), 6, f"{where}.q_start")
    rotation = _floats(np.ravel(data.get("flange_to_ee_rotation", np.eye(3))), 9,
                       f"{where}.flange_to_ee_rotation")
    Rm = np.array(rotation).reshape(3, 3)
    if not np.allclose(Rm @ Rm.T, np.eye(3), atol=1e-9) or not np.linalg.det(Rm) > 0:
        raise FieldError(f"{where}.flange_to_ee_rotation", "must be a rotation matrix (orthonormal, det +1)")
    offset = _floats(data.get("flange_to_ee", (0.0, 0.0, 0.0)), 3, f"{where}.flange_to_ee")
    rad = math.radians
    return SerialRobot(
        name=str(data.get("name", "robot")), dh=dh,
        q_min=tuple(rad(r[6]) for r in table), q_max=tuple(rad(r[5]) for r in table),
        qd_max=tuple(rad(r[7]) for r in table), qdd_max=tuple(rad(v) for v in qdd),
        q_start=tuple(rad(v) for v in q_start), flange_to_ee=tuple(v / 1000.0 for v in offset),
        flange_to_ee_rotation=rotation, source=str(data.get("source", "")),
        assumptions=tuple(str(a) for a in data["assumptions"]) if "assumptions" in data
        else robot_assumptions(qdd))


KINEMATICS_KINDS: dict[str, Callable[[Mapping[str, Any], str], Kinematics]] = {
    "serial": serial_robot_from_mapping,
}
"""The kinematic plants a profile's ``robot.kind`` selects (a hexapod would add its builder here)."""


def kinematics_from_mapping(data: Mapping[str, Any], where: str = "robot") -> Kinematics:
    """The kinematic plant a profile's ``robot`` block describes (``kind`` selects it; default serial).

    A serial block names only what it changes: the other keys come from the shipped KR 500-1.
    """
    if not isinstance(data, Mapping):
        raise FieldError(where, f"expected a mapping, got {data!r}")
    kind = str(data.get("kind", "serial"))
    if kind not in KINEMATICS_KINDS:
        raise FieldError(f"{where}.kind",
                         f"unknown kinematics {kind!r}; known: {', '.join(KINEMATICS_KINDS)}")
    if kind == "serial":
        data = {**shipped_robot_block(), **data}
    return KINEMATICS_KINDS[kind](data, where)


@lru_cache(maxsize=1)
def shipped_robot_block() -> dict[str, Any]:
    """The packaged profile's ``robot`` block as parsed YAML (a user's block is read over it)."""
    from importlib import resources

    import yaml

    text = resources.files("mcas.plant").joinpath("data/robocoaster.yaml").read_text()
    return dict(yaml.safe_load(text)["robot"])


@lru_cache(maxsize=1)
def kr500_1() -> SerialRobot:
    """The shipped KUKA KR 500-1 (the packaged profile's ``robot`` block), parsed once."""
    return serial_robot_from_mapping(shipped_robot_block())


def robot_from_profile(profile: Any) -> Kinematics:
    """The kinematic plant a :class:`~mcas.plant.profile.PlantProfile` describes."""
    return profile.robot
