"""Robocoaster plant (circular trajectory converter), RSI export and the pitch limiter (SPEC §3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcas.blocks.rate_limiter import RateLimiterInputError, limit_rate_and_acceleration
from mcas.motion import CylindricalMotion, G, MCAOutput, Target
from mcas.plant import load_plant_profile, simulate_plant, write_rsi_csv
from mcas.plant.robocoaster import PlantInputError, bryant_matrix
from mcas.plant.rsi_export import POSE_HEADER, RSI_HEADER, RsiExportError, read_rsi_csv, resample_pose
from mcas.tracks.track import Track

TS = 0.0125
PROFILE = load_plant_profile()
R_HEAD = 3.028
H_HEAD = 2.292 + 0.55
OFF = PROFILE.with_overrides(compensate_centripetal=False)


def make_target(duration: float = 10.0, track_assumptions: tuple[str, ...] = ()) -> Target:
    t = np.arange(int(round(duration / TS)) + 1) * TS
    zeros = np.zeros_like(t)
    track = Track(name="test", t=t, f_y=zeros, omega_x=zeros, omega_z=zeros,
                  assumptions=track_assumptions)
    return Target(track=track, k=1.0)


def bump(t: np.ndarray, t0: float, width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smooth bump sin⁴(π(t−t0)/width) on [t0, t0+width] and its first two derivatives (all C¹)."""
    w = np.pi / width
    inside = (t >= t0) & (t <= t0 + width)
    s = np.where(inside, np.sin(w * (t - t0)), 0.0)
    c = np.where(inside, np.cos(w * (t - t0)), 0.0)
    return s**4, 4 * w * s**3 * c, 4 * w**2 * (3 * s**2 * c**2 - s**4)


def constant_speed_output(target: Target, v: float) -> MCAOutput:
    t = target.t
    return MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=np.zeros_like(t), S_y=v * t, v_y=np.full_like(t, v))


# --- circle kinematics and centripetal compensation -------------------------------------------

def test_constant_speed_without_compensation_feels_centripetal_surge_and_yaws():
    target = make_target()
    v = 1.5
    m = simulate_plant(constant_speed_output(target, v), target, OFF)
    np.testing.assert_allclose(m.f_x, -v**2 / R_HEAD, rtol=1e-12)
    np.testing.assert_allclose(m.omega_z, v / R_HEAD, rtol=1e-12)
    np.testing.assert_allclose(m.f_y, 0.0, atol=1e-12)
    np.testing.assert_allclose(m.f_z, G, rtol=1e-12)
    np.testing.assert_allclose(m.alpha, v * target.t / R_HEAD, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(m.S_y, v * target.t, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(m.psi, m.alpha, atol=1e-12)
    assert np.all(m.theta == 0.0)


def test_pitch_compensation_cancels_surge_within_its_rate_and_acceleration_limits():
    target = make_target()
    v = 1.5
    m = simulate_plant(constant_speed_output(target, v), target, PROFILE)
    rate_max = PROFILE.pitch_margin * PROFILE.pitch_rate_limit
    accel_max = PROFILE.pitch_margin * PROFILE.pitch_accel_limit
    theta_dot = np.diff(m.theta) / TS
    theta_ddot = np.diff(theta_dot) / TS
    assert np.max(np.abs(theta_dot)) <= rate_max * (1 + 1e-9)
    assert np.max(np.abs(theta_ddot)) <= accel_max * (1 + 1e-6)
    assert np.max(np.abs(m.omega_y)) <= rate_max * (1 + 1e-9)  # φ = 0: ω_y = θ̇·cosφ
    # at the start the limiter has not acted yet: the full surge −v²/R is felt
    assert m.f_x[0] == pytest.approx(-v**2 / R_HEAD, rel=1e-9)
    # steady state: θ = −asin(Rα̇²/g), residual f_x = Rα̇²(1 − cosθ) of the asin law (eq. 4.11)
    theta_ss = -math.asin(v**2 / R_HEAD / G)
    settled = target.t > 3.0
    np.testing.assert_allclose(m.theta[settled], theta_ss, atol=1e-12)
    assert np.max(np.abs(m.f_x[settled])) < 0.01 * v**2 / R_HEAD
    np.testing.assert_allclose(m.f_x[settled], v**2 / R_HEAD * (1 - math.cos(theta_ss)), rtol=1e-6)
    np.testing.assert_allclose(m.internals["plant.theta_target"], theta_ss, atol=1e-12)


def test_pure_roll_at_rest_feels_gravity_components():
    target = make_target(2.0)
    phi0 = 0.2
    t = target.t
    m = simulate_plant(MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=np.full_like(t, phi0)), target)
    np.testing.assert_allclose(m.f_y, G * math.sin(phi0), rtol=1e-12)
    np.testing.assert_allclose(m.f_z, G * math.cos(phi0), rtol=1e-12)
    np.testing.assert_allclose(m.f_x, 0.0, atol=1e-12)


def test_body_rates_equal_bryant_rates_for_pure_roll():
    target = make_target(4.0)
    t = target.t
    x, dx, _ = bump(t, 0.5, 2.0)
    m = simulate_plant(MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=0.1 * x, phi_dot=0.1 * dx), target)
    np.testing.assert_allclose(m.omega_x, 0.1 * dx, atol=1e-15)
    np.testing.assert_allclose(m.omega_y, 0.0, atol=1e-15)
    np.testing.assert_allclose(m.omega_z, 0.0, atol=1e-15)
    # rotating about the head: f_y = g·sinφ at every instant, whatever the roll acceleration
    np.testing.assert_allclose(m.f_y, G * np.sin(0.1 * x), atol=1e-12)
    # phi_dot left out: numpy.gradient of φ, second-order accurate
    m2 = simulate_plant(MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=0.1 * x), target)
    np.testing.assert_allclose(m2.omega_x, 0.1 * dx, atol=2e-4)


@pytest.mark.parametrize("profile", [OFF, PROFILE], ids=["uncompensated", "compensated"])
def test_lateral_acceleration_passes_to_lateral_specific_force_without_roll(profile):
    target = make_target(6.0)
    t = target.t
    x, dx, ddx = bump(t, 1.0, 4.0)
    a_Sy = 0.8 * np.gradient(x, TS)  # out and back, any smooth profile
    m = simulate_plant(MCAOutput(t=t, a_Sy=a_Sy, phi=np.zeros_like(t)), target, profile)
    np.testing.assert_allclose(m.f_y, a_Sy, atol=1e-12)
    np.testing.assert_array_equal(m.a_Sy, a_Sy)


def test_rotation_centre_below_head_adds_minus_r_phi_ddot_to_lateral_force():
    """eq. 4.39: f_y ≈ a_Sy + g·φ − r_Sz·φ̈ for a centre r_Sz below the head (OpT, OpTYM)."""
    target = make_target(4.0)
    t = target.t
    x, dx, ddx = bump(t, 0.5, 1.0)
    amp, r = 0.05, 0.55
    out = MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=amp * x, phi_dot=amp * dx, rotation_centre=(0.0, r))
    m = simulate_plant(out, target, OFF)
    extra = m.f_y - G * np.sin(amp * x)
    expected = -r * amp * ddx
    assert np.max(np.abs(expected)) > 0.3  # the manoeuvre really excites the term
    np.testing.assert_allclose(extra, expected, atol=0.02 * np.max(np.abs(expected)))
    about_head = simulate_plant(MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=amp * x, phi_dot=amp * dx),
                                target, OFF)
    assert np.max(np.abs(about_head.f_y - G * np.sin(amp * x))) < 1e-12


def test_specific_force_matches_finite_differences_of_head_position():
    target = make_target(8.0)
    t = target.t
    x, dx, _ = bump(t, 0.5, 6.0)
    y, dy, _ = bump(t, 1.0, 3.0)
    a_Sy = 1.2 * np.gradient(x, TS)
    out = MCAOutput(t=t, a_Sy=a_Sy, phi=0.15 * y, phi_dot=0.15 * dy, rotation_centre=(0.2, 0.55))
    m = simulate_plant(out, target, PROFILE)
    p_H = np.column_stack((m.R * np.cos(m.alpha), m.R * np.sin(m.alpha), m.z))
    a_fd = np.gradient(np.gradient(p_H, TS, axis=0), TS, axis=0)
    R_S = bryant_matrix(m.phi, m.theta, m.psi)
    f_fd = np.einsum("nji,nj->ni", R_S, a_fd + np.array([0.0, 0.0, G]))
    inner = slice(5, -5)
    f = np.column_stack((m.f_x, m.f_y, m.f_z))
    # O(Ts²) differencing error ~1e-3 m/s²; the rotational terms ω̇×d, ω×(ω×d) reach 0.4 and 0.07
    np.testing.assert_allclose(f[inner], f_fd[inner], atol=5e-3)
    # the head moves off the centre's circle when tilting about an offset centre
    assert np.ptp(m.R) > 1e-3


# --- EE pose ----------------------------------------------------------------------------------

def test_rest_pose_is_the_thesis_initial_ee_position():
    target = make_target(1.0)
    t = target.t
    m = simulate_plant(MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=np.zeros_like(t)), target)
    np.testing.assert_allclose(m.ee_pose, np.tile([2.678, 0.0, 2.292, 0.0, 0.0, 0.0], (t.size, 1)),
                               atol=1e-12)
    np.testing.assert_allclose(m.R, R_HEAD, atol=1e-12)
    np.testing.assert_allclose(m.z, H_HEAD, atol=1e-12)
    np.testing.assert_allclose(m.f_z, G, atol=1e-12)
    assert m.ee_pose.shape == (t.size, len(m.EE_POSE_COLUMNS))


def test_ee_stays_at_the_head_offset_distance():
    target = make_target(8.0)
    t = target.t
    x, dx, _ = bump(t, 0.5, 6.0)
    out = MCAOutput(t=t, a_Sy=1.5 * np.gradient(x, TS), phi=0.3 * x, rotation_centre=(0.1, 0.55))
    m = simulate_plant(out, target, PROFILE)
    p_H = np.column_stack((m.R * np.cos(m.alpha), m.R * np.sin(m.alpha), m.z))
    dist = np.linalg.norm(p_H - m.ee_pose[:, :3], axis=1)
    np.testing.assert_allclose(dist, math.hypot(PROFILE.a_E, PROFILE.b_E), rtol=1e-12)
    np.testing.assert_array_equal(m.ee_pose[:, 3:], np.column_stack((m.phi, m.theta, m.psi)))
    assert np.max(np.abs(m.theta)) > 1e-3  # compensation active: the offset is rotated in pitch too


# --- cylindrical input ------------------------------------------------------------------------

def _cartesian_and_cylindrical(profile, with_derivatives: bool):
    target = make_target(8.0)
    t = target.t
    x, dx, ddx = bump(t, 0.5, 6.0)
    phi, phi_dot, _ = bump(t, 2.0, 3.0)
    v_y = 1.5 * x
    out = MCAOutput(t=t, a_Sy=1.5 * dx, phi=0.1 * phi, phi_dot=0.1 * phi_dot, v_y=v_y)
    cart = simulate_plant(out, target, profile)
    n = t.size
    derivs = dict(alpha_dot=v_y / R_HEAD, alpha_ddot=1.5 * dx / R_HEAD, R_dot=np.zeros(n),
                  R_ddot=np.zeros(n), z_dot=np.zeros(n), z_ddot=np.zeros(n)) if with_derivatives else {}
    cyl = CylindricalMotion(R=np.full(n, R_HEAD), alpha=cart.psi, z=np.full(n, H_HEAD), theta=cart.theta,
                            **derivs)
    out_cyl = MCAOutput(t=t, a_Sy=out.a_Sy, phi=out.phi, phi_dot=out.phi_dot, cylindrical=cyl)
    return cart, simulate_plant(out_cyl, target, profile)


def test_cylindrical_input_agrees_with_cartesian_for_the_same_alpha_history():
    cart, cyl = _cartesian_and_cylindrical(OFF, with_derivatives=True)
    for name in ("f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z", "S_y", "alpha", "R", "z"):
        np.testing.assert_allclose(getattr(cyl, name), getattr(cart, name), atol=1e-10, err_msg=name)
    np.testing.assert_allclose(cyl.ee_pose, cart.ee_pose, atol=1e-12)


def test_cylindrical_input_uses_its_theta_and_differentiates_missing_derivatives():
    cart, cyl = _cartesian_and_cylindrical(PROFILE, with_derivatives=False)
    np.testing.assert_array_equal(cyl.theta, cart.theta)  # used as given, no extra compensation
    assert "plant.theta_target" not in cyl.internals
    for name in ("f_x", "f_y", "f_z"):
        np.testing.assert_allclose(getattr(cyl, name), getattr(cart, name), atol=5e-3, err_msg=name)
    # θ̇: central difference (cylindrical) vs the limiter's backward difference (Cartesian)
    rate_step = PROFILE.pitch_margin * PROFILE.pitch_accel_limit * TS
    np.testing.assert_allclose(cyl.omega_y, cart.omega_y, atol=rate_step)
    np.testing.assert_allclose(cyl.ee_pose, cart.ee_pose, atol=1e-12)


# --- outputs bookkeeping and bad input --------------------------------------------------------

def test_assumptions_and_internals_are_passed_through_once():
    target = make_target(1.0, track_assumptions=("track: made up", "shared"))
    t = target.t
    out = MCAOutput(t=t, a_Sy=np.zeros_like(t), phi=np.zeros_like(t), assumptions=("mca: x", "shared"),
                    internals={"mca.state": np.ones_like(t)})
    m = simulate_plant(out, target, mca_name="NAIVE")
    assert m.mca_name == "NAIVE"
    assert set(PROFILE.assumptions) <= set(m.assumptions)
    assert {"track: made up", "mca: x", "shared"} <= set(m.assumptions)
    assert len(m.assumptions) == len(set(m.assumptions))
    np.testing.assert_array_equal(m.internals["mca.state"], 1.0)
    assert m.plant == PROFILE


def test_bad_mca_output_is_rejected_naming_the_field():
    target = make_target(1.0)
    t = target.t
    z = np.zeros_like(t)
    with pytest.raises(PlantInputError, match="MCAOutput.phi must have shape"):
        simulate_plant(MCAOutput(t=t, a_Sy=z, phi=z[:-1]), target)
    bad = z.copy()
    bad[7] = np.nan
    with pytest.raises(PlantInputError, match="MCAOutput.a_Sy is not finite at sample 7"):
        simulate_plant(MCAOutput(t=t, a_Sy=bad, phi=z), target)
    with pytest.raises(PlantInputError, match="MCAOutput.t"):
        simulate_plant(MCAOutput(t=t + 0.5, a_Sy=z, phi=z), target)
    with pytest.raises(PlantInputError, match="rotation_centre"):
        simulate_plant(MCAOutput(t=t, a_Sy=z, phi=z, rotation_centre=(4.0, 0.0)), target)
    cyl = CylindricalMotion(R=z, alpha=z, z=z + 2.0, theta=z)
    with pytest.raises(PlantInputError, match="cylindrical.R must be > 0"):
        simulate_plant(MCAOutput(t=t, a_Sy=z, phi=z, cylindrical=cyl), target)
    cyl = CylindricalMotion(R=z + 3.0, alpha=z, z=z + 2.0, theta=z[:3])
    with pytest.raises(PlantInputError, match="cylindrical.theta"):
        simulate_plant(MCAOutput(t=t, a_Sy=z, phi=z, cylindrical=cyl), target)


# --- RSI export -------------------------------------------------------------------------------

@pytest.fixture
def moving():
    target = make_target(2.0)
    v = 1.0
    return simulate_plant(constant_speed_output(target, v), target, OFF), v


@pytest.mark.parametrize("cycle, rows", [(0.012, 167), (0.004, 501)])
def test_rsi_resampling_rows_and_interpolated_values(moving, cycle, rows):
    m, v = moving
    t, pose = resample_pose(m, cycle)
    assert t.size == rows == math.floor(2.0 / cycle + 1e-9) + 1
    np.testing.assert_allclose(np.diff(t), cycle, rtol=1e-9)
    # ψ_E = v·t/R is linear in time: interpolation is exact
    np.testing.assert_allclose(pose[:, 5], v * t / R_HEAD, atol=1e-12)
    # x_E is not: the interpolated value lies on the chord between the neighbouring samples
    j = int(np.searchsorted(m.t, t[7], side="right")) - 1
    w = (t[7] - m.t[j]) / TS
    assert 0.0 < w < 1.0
    assert pose[7, 0] == pytest.approx((1 - w) * m.ee_pose[j, 0] + w * m.ee_pose[j + 1, 0], abs=1e-12)


def test_rsi_csv_round_trip(moving, tmp_path):
    m, _ = moving
    path = write_rsi_csv(m, tmp_path / "ride.csv", cycle=0.004)
    assert path.read_text().splitlines()[0] == ("t[s],x_E[m],y_E[m],z_E[m],phi_E[rad],theta_E[rad],"
                                                "psi_E[rad],A1[deg],A2[deg],A3[deg],A4[deg],A5[deg],A6[deg]")
    t, pose = read_rsi_csv(path)
    t_ref, pose_ref = resample_pose(m, 0.004)
    np.testing.assert_allclose(t, t_ref, atol=1e-9)
    np.testing.assert_allclose(pose, pose_ref, atol=1e-9)
    assert pose.shape == (t.size, len(POSE_HEADER) - 1)


@pytest.mark.parametrize("cycle", [0.0, -0.004, float("nan"), "fast"])
def test_rsi_bad_cycle_is_rejected(moving, tmp_path, cycle):
    m, _ = moving
    with pytest.raises(RsiExportError, match="cycle"):
        resample_pose(m, cycle)
    with pytest.raises(RsiExportError, match="cycle"):
        write_rsi_csv(m, tmp_path / "x.csv", cycle=cycle)


def test_rsi_reader_names_bad_row_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(",".join(POSE_HEADER) + "\n0,1,2,3,4,5,6\n0.012,1,2,oops,4,5,6\n")  # pose-only format
    with pytest.raises(RsiExportError, match=r"row 3, column z_E\[m\]"):
        read_rsi_csv(path)
    path.write_text(",".join(RSI_HEADER) + "\n0,1,2,3,4,5,6\n")
    with pytest.raises(RsiExportError, match=r"row 2 has 7 columns, expected 13"):
        read_rsi_csv(path)


# --- second-order rate/acceleration limiter ---------------------------------------------------

RATE, ACCEL = 0.0942, 0.18


def _check_limits(x, v, a):
    np.testing.assert_allclose(np.diff(x) / TS, v[1:], rtol=1e-9, atol=1e-15)
    assert np.max(np.abs(v)) <= RATE * (1 + 1e-12)
    assert np.max(np.abs(a)) <= ACCEL * (1 + 1e-9)


@pytest.mark.parametrize("height", [0.3, -0.3, 0.001])
def test_limiter_step_is_reached_without_overshoot(height):
    t = np.arange(800) * TS
    target = np.where(t >= 1.0, height, 0.0)
    x, v, a = limit_rate_and_acceleration(target, TS, RATE, ACCEL)
    _check_limits(x, v, a)
    assert np.max(x * np.sign(height)) <= abs(height) * (1 + 1e-12)  # no overshoot
    assert np.min(x * np.sign(height)) >= 0.0
    np.testing.assert_allclose(x[t > 6.0], height, atol=1e-15)  # reaches and holds the target
    np.testing.assert_allclose(v[t > 6.0], 0.0, atol=1e-15)
    # time-optimal: rest-to-rest within 2 samples of the continuous bang-coast-bang time
    reach = t[np.argmax(np.abs(x - height) < 1e-12)] - 1.0
    h = abs(height)
    t_opt = h / RATE + RATE / ACCEL if h > RATE**2 / ACCEL else 2 * math.sqrt(h / ACCEL)
    assert abs(reach - t_opt) <= 2 * TS


def test_limiter_tracks_a_feasible_smooth_target_exactly_and_never_exceeds_limits():
    t = np.arange(2000) * TS
    gentle = 0.05 * np.sin(0.5 * t)  # rate 0.025, acceleration 0.0125: feasible
    x, v, a = limit_rate_and_acceleration(gentle, TS, RATE, ACCEL)
    _check_limits(x, v, a)
    np.testing.assert_allclose(x[t > 1.0], gentle[t > 1.0], atol=1e-12)
    rng = np.random.default_rng(1)
    wild = np.repeat(rng.uniform(-0.4, 0.4, 40), 50)
    x, v, a = limit_rate_and_acceleration(wild, TS, RATE, ACCEL, x0=0.1)
    assert x[0] == 0.1
    _check_limits(x, v, a)


def test_limiter_rejects_bad_arguments_naming_them():
    with pytest.raises(RateLimiterInputError, match="Ts"):
        limit_rate_and_acceleration(np.zeros(5), 0.0, RATE, ACCEL)
    with pytest.raises(RateLimiterInputError, match="rate_max"):
        limit_rate_and_acceleration(np.zeros(5), TS, -1.0, ACCEL)
    with pytest.raises(RateLimiterInputError, match="accel_max"):
        limit_rate_and_acceleration(np.zeros(5), TS, RATE, float("inf"))
    with pytest.raises(RateLimiterInputError, match="sample 2"):
        limit_rate_and_acceleration(np.array([0.0, 0.0, np.nan]), TS, RATE, ACCEL)
