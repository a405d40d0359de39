"""KR 500-1 kinematics: DH chain, forward and closed-form inverse kinematics (thesis 3.1, eq. 3.1-3.2)."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from mcas.errors import FieldError
from mcas.pipeline import simulate_ride
from mcas.plant import load_plant_profile
from mcas.plant.kinematics import (
    EE_START_ORIENTATION,
    OUT_OF_REACH,
    REACHABLE,
    WRIST_SINGULAR,
    axes_from_poses,
    degrees,
    ee_pose_to_matrix,
    forward,
    forward_many,
    inverse,
    inverse_pose_into,
    kr500_1,
    radians,
)
from mcas.plant.profile import plant_profile_from_mapping
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track, track_names

ROBOT = kr500_1()
EQ_3_1 = radians([0.0, -21.37, -24.26, 0.0, 45.63, 0.0])
EQ_3_2 = np.array([2.678, 0.0, 2.292])


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """Angle of the rotation Raᵀ·Rb (rad), accurate for small angles."""
    d = Ra.T @ Rb
    skew = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]) / 2.0
    return float(math.atan2(np.linalg.norm(skew), (np.trace(d) - 1.0) / 2.0))


def test_forward_of_eq_3_1_is_eq_3_2_with_k_e_orientation():
    p, R = forward(ROBOT, EQ_3_1)
    assert np.linalg.norm(p - EQ_3_2) < 0.015
    assert rotation_angle(R, EE_START_ORIENTATION) < 1e-6
    # K_E: X_E down, Z_E forward (radially out), Y_E left
    np.testing.assert_allclose(R[:, 0], [0, 0, -1], atol=1e-6)
    np.testing.assert_allclose(R[:, 2], [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(R[:, 1], [0, 1, 0], atol=1e-6)


def test_shipped_table_is_the_freecad_kr500_1():
    assert ROBOT.q_start == pytest.approx(tuple(EQ_3_1))
    assert degrees(ROBOT.q_max) == pytest.approx([185, 35, 154, 350, 130, 350])
    assert degrees(ROBOT.q_min) == pytest.approx([-185, -155, -130, -350, -130, -350])
    assert degrees(ROBOT.qd_max) == pytest.approx([156, 156, 156, 330, 330, 615])
    assert "kr500_1.csv" in ROBOT.source


def test_hand_computed_forward_of_zero_axes():
    # q = 0: θ = (0, 0, -90°, 0, 0, 180°); the wrist centre is a1 + a2 + d4·... by hand:
    # frame 3 after A3 at -90° points its z along +X_0, d4 = -1025 mm puts the wrist at
    # x = 0.5 + 1.3 + 1.025, z = 1.045 + 0.055; the flange is d6 = -0.3 along z5 beyond it.
    p, R = forward(ROBOT, np.zeros(6))
    np.testing.assert_allclose(p, [0.5 + 1.3 + 1.025 + 0.3, 0.0, 1.045 + 0.055], atol=1e-12)


def test_ee_pose_matrix_is_the_cabin_rotation_times_the_start_orientation():
    """K_E is fixed in the cabin: the head is at EE + R_E·(−a_E, 0, b_E) in every sample (eq. 3.2)."""
    spec = get_mca("CLRN")
    motion = simulate_ride(spec, spec.preset("default"), get_track("s-curve"), 0.6)
    plant = motion.plant
    head = np.column_stack((motion.R * np.cos(motion.alpha), motion.R * np.sin(motion.alpha), motion.z))
    for k in range(0, motion.t.size, 97):
        p, R = ee_pose_to_matrix(motion.ee_pose[k])
        np.testing.assert_allclose(p + R @ np.array([-plant.a_E, 0.0, plant.b_E]), head[k], atol=1e-9)
    # the start pose: identity cabin rotation -> K_E's start orientation
    _, R0 = ee_pose_to_matrix([2.678, 0, 2.292, 0, 0, 0])
    np.testing.assert_array_equal(R0, EE_START_ORIENTATION)
    # a pure yaw ψ turns X_E nowhere (still down) and Z_E to the radial direction e_r(ψ)
    _, R = ee_pose_to_matrix([0, 0, 0, 0, 0, 0.3])
    np.testing.assert_allclose(R[:, 2], [math.cos(0.3), math.sin(0.3), 0], atol=1e-15)
    np.testing.assert_allclose(R[:, 0], [0, 0, -1], atol=1e-15)


def test_inverse_of_eq_3_2_stays_on_eq_3_1_branch():
    p, R = forward(ROBOT, EQ_3_1)
    q, status = inverse(ROBOT, p, R, EQ_3_1)
    assert status == REACHABLE
    np.testing.assert_allclose(q, EQ_3_1, atol=1e-12)
    q, status = inverse(ROBOT, *ee_pose_to_matrix([*EQ_3_2, 0, 0, 0]), EQ_3_1)
    assert status == REACHABLE and np.abs(q - EQ_3_1).max() < math.radians(2.0)


def test_inverse_picks_the_branch_nearest_the_previous_axes():
    rng = np.random.default_rng(3)
    for _ in range(200):
        q_true = EQ_3_1 + rng.uniform(-0.6, 0.6, 6) * np.array([3, 1, 1, 3, 1, 3])
        elbow = q_true[2] - math.pi / 2 - math.atan2(-1.025, 0.055)   # γ = θ3 − β: 0 at full stretch
        if abs(math.sin(q_true[4])) < 0.1 or abs(elbow) < 0.1:
            continue    # within the noise of a branch switch (wrist flip / stretched arm)
        p, R = forward(ROBOT, q_true)
        q, status = inverse(ROBOT, p, R, q_true + rng.uniform(-0.05, 0.05, 6))
        assert status == REACHABLE
        np.testing.assert_allclose(q, q_true, atol=1e-9)


def test_wrist_singularity_stays_continuous():
    """A path through A5 = 0: the axes stay continuous and FK(IK) is exact; A4 is held at A5 = 0."""
    s = np.linspace(0.0, 1.0, 401)
    Q = np.tile(EQ_3_1, (s.size, 1))
    Q[:, 4] = math.radians(20.0) - math.radians(40.0) * s    # A5 from 20° through 0 to -20°
    Q[:, 3] = math.radians(10.0) * s
    Q[:, 5] = math.radians(-15.0) * s
    Q[200, 4] = 0.0
    P, Rs = forward_many(ROBOT, Q)
    q_prev = Q[0].copy()
    out, statuses = [], []
    for k in range(s.size):
        q, status = inverse(ROBOT, P[k], Rs[k], q_prev)
        out.append(q)
        statuses.append(status)
        q_prev = q
    out = np.array(out)
    assert statuses[200] & WRIST_SINGULAR
    assert np.abs(np.diff(out, axis=0)).max() < math.radians(1.0)   # continuous
    P2, R2 = forward_many(ROBOT, out)
    np.testing.assert_allclose(P2, P, atol=1e-9)
    assert max(rotation_angle(a, b) for a, b in zip(R2, Rs, strict=True)) < 1e-9


def test_out_of_reach_is_flagged_and_the_arm_stretched():
    p = np.array([4.5, 0.0, 2.3])
    q, status = inverse(ROBOT, p, EE_START_ORIENTATION, EQ_3_1)
    assert status & OUT_OF_REACH
    assert np.all(np.isfinite(q))
    _, status_ok, reach = ROBOT.solve(np.array([[*EQ_3_2, 0, 0, 0]]))
    # eq. 3.2: the wrist centre about 75 mm short of full stretch (65 mm at eq. 3.1's flange)
    assert status_ok[0] == REACHABLE and 0.06 < reach[0] < 0.08


@cache
def _ride_poses(track: str, mca: str, k: float) -> np.ndarray:
    spec = get_mca(mca)
    return simulate_ride(spec, spec.preset("default"), get_track(track), k).ee_pose


@pytest.mark.parametrize("k", [0.4, 1.0])
def test_forward_of_inverse_at_every_sample_of_every_builtin_ride(k):
    """FK(IK(pose)) = pose within 1e-9 m / 1e-9 rad at every reachable sample (12 MCAs x tracks)."""
    worst_p = worst_r = 0.0
    reachable = 0
    for track in track_names():
        for mca in mca_names():
            poses = _ride_poses(track, mca, k)
            Q, status = axes_from_poses(ROBOT, poses)
            ok = status == REACHABLE
            P, Rs = forward_many(ROBOT, Q[ok])
            worst_p = max(worst_p, float(np.abs(P - poses[ok, :3]).max(initial=0.0)))
            for Rk, pose in zip(Rs[::7], poses[ok][::7], strict=True):
                worst_r = max(worst_r, rotation_angle(Rk, ee_pose_to_matrix(pose)[1]))
            reachable += int(ok.sum())
    assert reachable > 100_000
    assert worst_p < 1e-9 and worst_r < 1e-9


def _bryant_pose(P: np.ndarray, Rs: np.ndarray) -> np.ndarray:
    """Plant EE pose rows [x, y, z, φ, θ, ψ] of positions and K_E rotations: R = Rz(ψ)Ry(θ)Rx(φ)·R_E(0)."""
    M = Rs @ EE_START_ORIENTATION.T
    return np.column_stack((P, np.arctan2(M[:, 2, 1], M[:, 2, 2]), -np.arcsin(M[:, 2, 0]),
                            np.arctan2(M[:, 1, 0], M[:, 0, 0])))


def test_a_tool_offset_and_rotation_round_trip_through_the_whole_ride_and_the_per_sample_inverse():
    """With a flange→EE transform (a tool 250 mm out, turned 90° about the flange's z), a smooth axis
    path from eq. 3.1 comes back from its own EE poses, by the whole-ride solve and sample by sample."""
    block = {"flange_to_ee": [120.0, -40.0, 250.0],
             "flange_to_ee_rotation": [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}
    tool = plant_profile_from_mapping({"robot": block}).robot
    s = np.linspace(0.0, 1.0, 600)[:, None]
    Q = EQ_3_1 + np.sin(2 * math.pi * s) * radians([30.0, 8.0, 10.0, 40.0, 20.0, 60.0])
    P, Rs = forward_many(tool, Q)
    assert np.abs(P - forward_many(ROBOT, Q)[0]).max() > 0.2      # the tool moves the EE
    Q_ride, status, _ = tool.solve(_bryant_pose(P, Rs))
    assert np.all(status == REACHABLE)
    np.testing.assert_allclose(Q_ride, Q, atol=1e-9)
    q_prev = EQ_3_1
    for k in range(0, s.size, 5):
        q_prev, st = inverse(tool, P[k], Rs[k], q_prev if k == 0 else Q_ride[k - 5])
        assert st == REACHABLE
        np.testing.assert_allclose(q_prev, Q_ride[k], atol=1e-9)


def test_inverse_of_a_pose_row_in_place_follows_the_ride_like_the_whole_ride_solve():
    """The live ride's IK (a pose row into the previous axes' own buffer) is the ride's, sample by sample."""
    poses = _ride_poses("s-curve", "CLRN", 1.0)
    Q, status = axes_from_poses(ROBOT, poses)
    q = np.array(ROBOT.q_start)
    for k in range(poses.shape[0]):
        prev, buffer = q.copy(), q
        st = inverse_pose_into(ROBOT, poses[k], q, q)
        assert q is buffer and st == status[k]
        np.testing.assert_allclose(q, Q[k], atol=1e-9)
        q_ref, st_ref = inverse(ROBOT, *ee_pose_to_matrix(poses[k]), prev)
        assert st_ref == st
        np.testing.assert_allclose(q, q_ref, atol=1e-12)


def test_profile_robot_block_overrides_and_errors():
    prof = plant_profile_from_mapping({"robot": {"qdd_max": [100, 100, 100, 200, 200, 300]}})
    assert degrees(prof.robot.qdd_max) == pytest.approx([100, 100, 100, 200, 200, 300])
    assert prof.robot.dh == ROBOT.dh
    assert load_plant_profile().robot == ROBOT
    with pytest.raises(FieldError) as err:
        plant_profile_from_mapping({"robot": {"kind": "hexapod"}})
    assert err.value.field == "plant.robot.kind"
    with pytest.raises(FieldError) as err:
        plant_profile_from_mapping({"robot": {"q_start": [0, 1]}})
    assert err.value.field == "plant.robot.q_start"
    bad = [list(row) for row in load_plant_profile_block()]
    bad[3][0] = 50.0
    with pytest.raises(FieldError) as err:
        plant_profile_from_mapping({"robot": {"dh": bad}})
    assert err.value.field == "plant.robot.dh.3.a"
    with pytest.raises(FieldError) as err:
        plant_profile_from_mapping({"robot": {"wheels": 4}})
    assert err.value.field == "plant.robot.wheels"


def load_plant_profile_block() -> list:
    from mcas.plant.kinematics import shipped_robot_block
    return shipped_robot_block()["dh"]
