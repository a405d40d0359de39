"""The KUKA Robocoaster plant: the "circular trajectory converter" (thesis 4.7, Fig. 4.15; SPEC §3).

An MCA output (lateral acceleration a_Sy along the circle, roll tilt φ_S, or native cylindrical
R, α, z, θ) becomes the motion of the cabin on its circle about Z_0 and what the passenger's
head feels:

1. centre of rotation C on the circle: R_c = R_head − d_fwd, α = S_y/R_c, α̇ = v_y/R_c,
   α̈ = a_Sy/R_c, constant height (Cartesian MCAs), or the given cylindrical history (CLG, ADSK);
2. cabin orientation, Bryant angles β_S = [φ, θ, ψ] with R_S = Rot(Z,ψ)·Rot(Y,θ)·Rot(X,φ)
   (eq. 3.3), ψ = α (the cabin faces radially outward, Y_S = e_α), θ the centripetal
   compensation (eq. 4.8, 4.11) through a rate/acceleration limiter;
3. body rates of K_S from the Bryant rates (inverse of eq. 3.4-3.5);
4. head acceleration a_H = a_C + R_S·(ω̇×d + ω×(ω×d)) with a_C the cylindrical acceleration of
   eq. 4.7 and d the head offset from C in K_S, and the specific force at the head
   f = R_Sᵀ(a_H − g) (eq. 3.7-3.8, full nonlinear form);
5. EE pose: EE = p_H − R_S·(b_E, 0, a_E) (eq. 3.2, 3.2.5);
6. the robot's axes of that pose history and the KRSS check of their limits (4.7,
   ``mcas.plant.robot_check``).

The per-sample kinematics (body rates, eq. 3.3 rotation, head acceleration and specific force)
and the sequential pitch limiter are compiled loops (numba); the rest is vectorised numpy.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mcas.blocks.rate_limiter import limit_rate_and_acceleration
from mcas.errors import McatuneError
from mcas.kernels import compiled
from mcas.kernels.arrays import (
    cumulative_trapezoid,
    first_nonfinite,
    gradient,
    gradient_columns,
    unwrap,
)
from mcas.motion import CylindricalMotion, G, MCAOutput, SimulatedMotion, Target
from mcas.plant.kinematics import bryant_trig as _trig
from mcas.plant.profile import PlantProfile, load_plant_profile
from mcas.plant.robot_check import check_robot

KINEMATICS_ASSUMPTIONS: tuple[str, ...] = (
    "plant: the cabin faces radially outward (psi_S = alpha, Y_S = e_alpha); lateral motion is motion "
    "of the rotation centre on a circle about Z_0",
    "plant: angular accelerations are numpy.gradient (2nd-order central differences) of the body rates",
    "plant: EE orientation (phi_E, theta_E, psi_E) reported as the cabin's Bryant angles, i.e. the "
    "rotation of K_E relative to its initial pose expressed about the K_S axes; EE position absolute "
    "in K_0",
    "plant: cylindrical MCA output (R, alpha, z) is taken as the rotation centre's absolute "
    "coordinates in K_0 (the head for CLG/ADSK, rotation_centre = (0, 0)); its theta is used as given",
    "plant: S_y is the head's tangential arc length R_H(0)*alpha_H(0) + integral R_H d(alpha_H); "
    "R, alpha, z are the head's cylindrical coordinates (eq. 4.4, alpha unwrapped)",
)
"""Readings of the kinematics where the thesis is silent (reported in every SimulatedMotion)."""


class PlantInputError(McatuneError):
    """MCA output the plant cannot simulate; the message names the offending field."""


@lru_cache(maxsize=1)
def default_plant_profile() -> PlantProfile:
    """The packaged plant profile, parsed once per process (``PlantProfile`` is frozen)."""
    return load_plant_profile()


def _series(name: str, value: object, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise PlantInputError(f"{name} must have shape ({n},) like the target time grid, "
                              f"got {arr.shape}", field="plant")
    bad = first_nonfinite(np.ascontiguousarray(arr))
    if bad >= 0:
        raise PlantInputError(f"{name} is not finite at sample {bad}", field="plant")
    return arr


def _derivative(x: np.ndarray, Ts: float) -> np.ndarray:
    """Time derivative of a series: ``numpy.gradient(x, Ts, edge_order=2)`` (2nd-order central
    differences, 2nd-order one-sided at the edges), compiled."""
    return gradient(np.ascontiguousarray(x, dtype=float), float(Ts))


def _cumulative_trapezoid(y: np.ndarray, d: float) -> np.ndarray:
    """∫y by the trapezoidal rule from 0 with step ``d``: the arithmetic of
    ``scipy.integrate.cumulative_trapezoid(y, dx=d, initial=0)`` without its ~0.2 ms of checks."""
    return cumulative_trapezoid(np.ascontiguousarray(y, dtype=float), float(d))


def _dedup(*groups: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(a for g in groups for a in g))


def _check_time(out: MCAOutput, target: Target) -> tuple[np.ndarray, float]:
    t = np.asarray(target.t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise PlantInputError(f"target.t must be a 1-D grid of at least 3 samples, "
                              f"got shape {t.shape}", field="plant")
    out_t = np.asarray(out.t, dtype=float)
    if out_t.shape != t.shape or not np.abs(out_t - t).max() <= 1e-9:  # allclose(atol=1e-9), NaN fails
        raise PlantInputError("MCAOutput.t must equal the target time grid target.t", field="plant")
    Ts = float(t[1] - t[0])
    if not Ts > 0.0 or not np.abs(np.diff(t) - Ts).max() <= 1e-12 + 1e-6 * Ts:
        raise PlantInputError("target.t must be uniform and increasing", field="plant")
    return t, Ts


def _pitch_compensation(head_radius: float, alpha_dot: np.ndarray, Ts: float,
                        profile: PlantProfile) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Centripetal compensation by pitch (eq. 4.8, 4.11 with a_Tx = R·α̇²) and its limiter.

    θ* = −asin(clip(R·α̇²/g, −1, 1)), followed by |θ̇| ≤ margin·pitch_rate_limit and
    |θ̈| ≤ margin·pitch_accel_limit.  Returns (θ*, θ, θ̇, θ̈).
    """
    theta_star = -np.arcsin(np.clip(head_radius * alpha_dot**2 / G, -1.0, 1.0))
    theta, theta_dot, theta_ddot = limit_rate_and_acceleration(
        theta_star, Ts,
        rate_max=profile.pitch_margin * profile.pitch_rate_limit,
        accel_max=profile.pitch_margin * profile.pitch_accel_limit,
    )
    return theta_star, theta, theta_dot, theta_ddot


def _cartesian_centre(out: MCAOutput, n: int, Ts: float, profile: PlantProfile,
                      d_fwd: float, d_up: float) -> dict[str, np.ndarray]:
    """Rotation centre on its circle from a_Sy (and S_y, v_y when the MCA integrated them)."""
    a_Sy = _series("MCAOutput.a_Sy", out.a_Sy, n)
    R_c = profile.head_radius - d_fwd
    if not R_c > 0.0:
        raise PlantInputError(f"rotation_centre forward offset {d_fwd} m puts the centre of "
                              f"rotation at radius {R_c} m (must be > 0)", field="plant")
    if out.v_y is not None:
        v_y = _series("MCAOutput.v_y", out.v_y, n)
    elif out.S_y is not None:
        v_y = _derivative(_series("MCAOutput.S_y", out.S_y, n), Ts)
    else:
        v_y = _cumulative_trapezoid(a_Sy, Ts)
    if out.S_y is not None:
        S_y = _series("MCAOutput.S_y", out.S_y, n)
    else:
        S_y = _cumulative_trapezoid(v_y, Ts)
    zeros = np.zeros(n)
    return {
        "R": np.full(n, R_c), "R_dot": zeros, "R_ddot": zeros,
        "alpha": S_y / R_c, "alpha_dot": v_y / R_c, "alpha_ddot": a_Sy / R_c,
        "z": np.full(n, profile.head_height - d_up), "z_dot": zeros, "z_ddot": zeros,
    }


def _cylindrical_centre(cyl: CylindricalMotion, n: int, Ts: float) -> dict[str, np.ndarray]:
    """Rotation centre from a native cylindrical MCA output (eq. 4.4); missing derivatives by gradient."""
    coords: dict[str, np.ndarray] = {}
    for name in ("R", "alpha", "z"):
        x = _series(f"MCAOutput.cylindrical.{name}", getattr(cyl, name), n)
        dot = getattr(cyl, f"{name}_dot")
        ddot = getattr(cyl, f"{name}_ddot")
        x_dot = (_derivative(x, Ts) if dot is None
                 else _series(f"MCAOutput.cylindrical.{name}_dot", dot, n))
        x_ddot = (_derivative(x_dot, Ts) if ddot is None
                  else _series(f"MCAOutput.cylindrical.{name}_ddot", ddot, n))
        coords.update({name: x, f"{name}_dot": x_dot, f"{name}_ddot": x_ddot})
    if np.any(coords["R"] <= 0.0):
        bad = int(np.flatnonzero(coords["R"] <= 0.0)[0])
        raise PlantInputError(f"MCAOutput.cylindrical.R must be > 0, got {coords['R'][bad]} "
                              f"at sample {bad}", field="plant")
    return coords


def body_rates(phi: np.ndarray, theta: np.ndarray, phi_dot: np.ndarray, theta_dot: np.ndarray,
               psi_dot: np.ndarray) -> np.ndarray:
    """Body angular velocity of K_S from Bryant angles and rates (inverse of eq. 3.4-3.5).

    ω_x = φ̇ − ψ̇·sinθ, ω_y = θ̇·cosφ + ψ̇·cosθ·sinφ, ω_z = −θ̇·sinφ + ψ̇·cosθ·cosφ.
    Returns an array of shape (n, 3).
    """
    phi, theta = _contiguous(phi), _contiguous(theta)
    return _body_rates(_trig(phi, theta, np.zeros(phi.size)), *(_contiguous(a) for a in (phi_dot, theta_dot,
                                                                                         psi_dot)))


def _contiguous(a: object) -> np.ndarray:
    return np.ascontiguousarray(np.atleast_1d(a), dtype=float)


@compiled
def _body_rates(sc, phi_dot, theta_dot, psi_dot):
    n = phi_dot.size
    w = np.empty((n, 3))
    for k in range(n):
        s_phi, c_phi, s_th, c_th = sc[0, k], sc[1, k], sc[2, k], sc[3, k]
        w[k, 0] = phi_dot[k] - psi_dot[k] * s_th
        w[k, 1] = theta_dot[k] * c_phi + psi_dot[k] * c_th * s_phi
        w[k, 2] = -theta_dot[k] * s_phi + psi_dot[k] * c_th * c_phi
    return w


def bryant_matrix(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """⁰R_S = Rot(Z,ψ)·Rot(Y,θ)·Rot(X,φ) (eq. 3.3), shape (n, 3, 3).

    Written out (compiled) rather than ``scipy.spatial.transform.Rotation.from_euler("ZYX", …)``
    (same matrix, tested) because the latter costs ~3.5 ms on 3571 samples, the whole plant budget.
    """
    sc = _trig(_contiguous(phi), _contiguous(theta), _contiguous(psi))
    m = np.empty((sc.shape[1], 3, 3))
    for k in range(sc.shape[1]):
        _rotation(sc, k, m[k])
    return m


@compiled
def _rotation(sc, k, m):
    """Eq. 3.3 of sample k from the sines and cosines ``sc`` (``_trig``) into the 3×3 ``m``."""
    s_phi, c_phi, s_th, c_th, s_psi, c_psi = sc[0, k], sc[1, k], sc[2, k], sc[3, k], sc[4, k], sc[5, k]
    m[0, 0] = c_psi * c_th
    m[0, 1] = c_psi * s_th * s_phi - s_psi * c_phi
    m[0, 2] = c_psi * s_th * c_phi + s_psi * s_phi
    m[1, 0] = s_psi * c_th
    m[1, 1] = s_psi * s_th * s_phi + c_psi * c_phi
    m[1, 2] = s_psi * s_th * c_phi - c_psi * s_phi
    m[2, 0] = -s_th
    m[2, 1] = c_th * s_phi
    m[2, 2] = c_th * c_phi


@compiled
def _head_motion(R, alpha, z, R_dot, R_ddot, alpha_dot, alpha_ddot, z_ddot, sc, omega, omega_dot,
                 d, ee_offset, phi, theta, psi):
    """Head position p_H, specific force f in K_Ps and EE pose of every sample (compiled).

    Per sample: R_S (eq. 3.3, ``_rotation``), the centre's cylindrical acceleration (eq. 4.7) in
    K_0, a_H = a_C + R_S·(ω̇×d + ω×(ω×d)), f = R_Sᵀ(a_H − g_vec) (eq. 3.7-3.8),
    EE = p_H − R_S·(b_E, 0, a_E) (eq. 3.2); the pose's angles are the cabin's (φ, θ, ψ).
    """
    n = R.size
    p_H = np.empty((n, 3))
    f = np.empty((n, 3))
    ee = np.empty((n, 6))
    d0, d1, d2 = d[0], d[1], d[2]
    rel = np.empty(3)
    m = np.empty((3, 3))
    for k in range(n):
        _rotation(sc, k, m)
        a_r = R_ddot[k] - R[k] * alpha_dot[k] ** 2
        a_alpha = R[k] * alpha_ddot[k] + 2.0 * R_dot[k] * alpha_dot[k]
        c, s = math.cos(alpha[k]), math.sin(alpha[k])
        w0, w1, w2 = omega[k, 0], omega[k, 1], omega[k, 2]
        q0, q1, q2 = omega_dot[k, 0], omega_dot[k, 1], omega_dot[k, 2]
        u0, u1, u2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0  # ω×d
        rel[0] = (q1 * d2 - q2 * d1) + (w1 * u2 - w2 * u1)
        rel[1] = (q2 * d0 - q0 * d2) + (w2 * u0 - w0 * u2)
        rel[2] = (q0 * d1 - q1 * d0) + (w0 * u1 - w1 * u0)
        a_H0 = (a_r * c - a_alpha * s) + (m[0, 0] * rel[0] + m[0, 1] * rel[1] + m[0, 2] * rel[2])
        a_H1 = (a_r * s + a_alpha * c) + (m[1, 0] * rel[0] + m[1, 1] * rel[1] + m[1, 2] * rel[2])
        a_H2 = z_ddot[k] + (m[2, 0] * rel[0] + m[2, 1] * rel[1] + m[2, 2] * rel[2]) + G
        for i in range(3):
            f[k, i] = m[0, i] * a_H0 + m[1, i] * a_H1 + m[2, i] * a_H2
        _place(m, R[k], c, s, z[k], d, ee_offset, p_H[k], ee[k])
        ee[k, 3], ee[k, 4], ee[k, 5] = phi[k], theta[k], psi[k]
    return p_H, f, ee


@compiled
def _place(m, R, c, s, z, d, ee_offset, p_H, ee):
    """Head p_H = p_C + R_S·d with p_C = (R cos α, R sin α, z), and the EE position
    p_H − R_S·(b_E, 0, a_E) (eq. 3.2) of one sample, into the rows ``p_H`` (3,) and ``ee`` (≥3,)."""
    d0, d1, d2 = d[0], d[1], d[2]
    p_H[0] = R * c + (m[0, 0] * d0 + m[0, 1] * d1 + m[0, 2] * d2)
    p_H[1] = R * s + (m[1, 0] * d0 + m[1, 1] * d1 + m[1, 2] * d2)
    p_H[2] = z + (m[2, 0] * d0 + m[2, 1] * d1 + m[2, 2] * d2)
    for i in range(3):
        ee[i] = p_H[i] - (m[i, 0] * ee_offset[0] + m[i, 1] * ee_offset[1] + m[i, 2] * ee_offset[2])


@compiled
def _head_cylindrical(p_H, psi0):
    """The head's R_H = hypot(x, y), α_H = unwrap(atan2(y, x)) on the centre's turn (ψ(0)) and its
    tangential arc length S_y = R_H(0)·α_H(0) + ∫R_H dα_H (trapezoid rule)."""
    n = p_H.shape[0]
    R_H = np.empty(n)
    raw = np.empty(n)
    for k in range(n):
        R_H[k] = math.hypot(p_H[k, 0], p_H[k, 1])
        raw[k] = math.atan2(p_H[k, 1], p_H[k, 0])
    alpha_H = unwrap(raw)
    turn = 2.0 * math.pi * np.rint((psi0 - alpha_H[0]) / (2.0 * math.pi))
    for k in range(n):
        alpha_H[k] += turn
    S_y = np.empty(n)
    S_y[0] = 0.0
    acc = 0.0
    for k in range(1, n):
        acc += (alpha_H[k] - alpha_H[k - 1]) * (R_H[k] + R_H[k - 1]) / 2.0
        S_y[k] = acc
    start = R_H[0] * alpha_H[0]
    for k in range(n):
        S_y[k] = start + S_y[k]
    return R_H, alpha_H, S_y


def simulate_plant(out: MCAOutput, target: Target, profile: PlantProfile | None = None,
                   mca_name: str = "") -> SimulatedMotion:
    """Simulate the Robocoaster with circular trajectory converter for one MCA output (SPEC §3).

    Cartesian output (``out.cylindrical is None``): the rotation centre C moves on a circle of
    radius R_c = R_head − d_fwd at constant height, α = S_y/R_c, α̇ = v_y/R_c, α̈ = a_Sy/R_c
    (S_y, v_y integrated from a_Sy with the trapezoidal rule from rest when not given); the
    pitch θ is the limited centripetal compensation (eq. 4.11 with a_Tx = R_head·α̇²) or 0 when
    ``profile.compensate_centripetal`` is False.  Cylindrical output: R, α, z, θ as given.

    The head is at p_H = p_C + R_S·d with d = (d_fwd, 0, d_up) = ``out.rotation_centre``; its
    acceleration is a_H = a_C + R_S·(ω̇×d + ω×(ω×d)) with a_C from eq. 4.7, and the specific
    force in K_Ps is f = R_Sᵀ(a_H − g_vec), g_vec = (0, 0, −g) (eq. 3.7-3.8).
    """
    profile = default_plant_profile() if profile is None else profile
    t, Ts = _check_time(out, target)
    n = t.size
    try:
        d_fwd, d_up = (float(v) for v in out.rotation_centre)
    except (TypeError, ValueError) as exc:
        raise PlantInputError(f"MCAOutput.rotation_centre must be (forward, up) in m, "
                              f"got {out.rotation_centre!r}", field="plant") from exc
    if not (np.isfinite(d_fwd) and np.isfinite(d_up)):
        raise PlantInputError(f"MCAOutput.rotation_centre must be finite, got {out.rotation_centre!r}",
                              field="plant")
    phi = _series("MCAOutput.phi", out.phi, n)
    phi_dot = (_derivative(phi, Ts) if out.phi_dot is None
               else _series("MCAOutput.phi_dot", out.phi_dot, n))
    a_Sy = _series("MCAOutput.a_Sy", out.a_Sy, n)

    internals: dict[str, np.ndarray] = dict(out.internals)
    if out.cylindrical is None:
        c = _cartesian_centre(out, n, Ts, profile, d_fwd, d_up)
        if profile.compensate_centripetal:
            theta_star, theta, theta_dot, _ = _pitch_compensation(
                profile.head_radius, c["alpha_dot"], Ts, profile)
            internals["plant.theta_target"] = theta_star
        else:
            theta = theta_dot = np.zeros(n)
    else:
        c = _cylindrical_centre(out.cylindrical, n, Ts)
        theta = _series("MCAOutput.cylindrical.theta", out.cylindrical.theta, n)
        theta_dot = _derivative(theta, Ts)

    psi, psi_dot = c["alpha"], c["alpha_dot"]
    phi, theta, psi = _contiguous(phi), _contiguous(theta), _contiguous(psi)
    sc = _trig(phi, theta, psi)
    omega = _body_rates(sc, *(_contiguous(a) for a in (phi_dot, theta_dot, psi_dot)))
    omega_dot = gradient_columns(omega, Ts)
    cyl = (_contiguous(c[name]) for name in ("R", "alpha", "z", "R_dot", "R_ddot", "alpha_dot", "alpha_ddot",
                                             "z_ddot"))
    p_H, f, ee_pose = _head_motion(*cyl, sc, omega, omega_dot, np.array([d_fwd, 0.0, d_up]),
                                   np.array([profile.b_E, 0.0, profile.a_E]), phi, theta, psi)
    R_H, alpha_H, S_y = _head_cylindrical(p_H, float(psi[0]))
    robot = check_robot(profile.robot, t, ee_pose, profile.require_drivable, trig=sc)

    return SimulatedMotion(
        target=target, t=t, a_Sy=a_Sy,
        f_x=f[:, 0], f_y=f[:, 1], f_z=f[:, 2],
        omega_x=omega[:, 0], omega_y=omega[:, 1], omega_z=omega[:, 2],
        omega_dot_x=omega_dot[:, 0], omega_dot_y=omega_dot[:, 1], omega_dot_z=omega_dot[:, 2],
        S_y=S_y, alpha=alpha_H, R=R_H, z=p_H[:, 2],
        phi=phi, theta=theta, psi=psi,
        ee_pose=ee_pose, plant=profile, mca_name=mca_name,
        internals=internals,
        assumptions=_dedup(profile.assumptions, KINEMATICS_ASSUMPTIONS, tuple(out.assumptions),
                           tuple(target.track.assumptions), profile.robot.assumptions, robot.assumptions),
        robot=robot,
    )

