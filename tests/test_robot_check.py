"""The KRSS check: axis histories of every ride, their limits, drivable = feasible (thesis 4.7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mcas.pipeline import simulate_ride
from mcas.plant import load_plant_profile
from mcas.plant.kinematics import degrees, forward_many, kr500_1, radians
from mcas.plant.profile import plant_profile_from_mapping
from mcas.plant.robot_check import check_robot
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track
from tuner.cost import TuningProblem, evaluate
from tuner.ride_set import combine
from tuner.space import Param, SearchSpace

ROBOT = kr500_1()
PLANT = load_plant_profile()


def robot_block(changes: dict) -> dict:
    """A plant profile whose robot differs from the shipped KR 500-1 by ``changes`` (axis rows in the
    table's units: a mm, alpha deg, d mm, theta deg, rot_dir, q_max deg, q_min deg, qd_max deg/s)."""
    from mcas.plant.kinematics import shipped_robot_block

    rows = [list(r) for r in shipped_robot_block()["dh"]]
    for (axis, column), value in changes.items():
        rows[axis][column] = value
    return {"robot": {"dh": rows}}


def test_hand_computed_axis_motion():
    """A1 swinging q = A·sin(wt) around eq. 3.1: peak rate A·w, peak accel A·w², range ±A."""
    t = np.arange(0, 20.0, 0.0125)
    A, w = math.radians(30.0), 0.8
    Q = np.tile(ROBOT.q_start, (t.size, 1))
    Q[:, 0] = A * np.sin(w * t)
    P, Rs = forward_many(ROBOT, Q)
    # EE pose rows from the FK: the cabin's Bryant angles are the rotation relative to the start
    from mcas.plant.kinematics import EE_START_ORIENTATION
    rel = Rs @ EE_START_ORIENTATION.T
    psi = np.arctan2(rel[:, 1, 0], rel[:, 0, 0])
    theta = -np.arcsin(rel[:, 2, 0])
    phi = np.arctan2(rel[:, 2, 1], rel[:, 2, 2])
    check = check_robot(ROBOT, t, np.column_stack((P, phi, theta, psi)))
    np.testing.assert_allclose(check.Q, Q, atol=1e-9)
    axes = check.as_dict()["axes"]
    assert axes["A1"]["max_deg"] == pytest.approx(30.0, abs=1e-3)
    assert axes["A1"]["min_deg"] == pytest.approx(-30.0, abs=1e-3)
    assert axes["A1"]["peak_rate_deg_s"] == pytest.approx(30.0 * w, rel=1e-4)
    assert axes["A1"]["peak_accel_deg_s2"] == pytest.approx(30.0 * w * w, rel=1e-3)
    assert axes["A1"]["margin_max_deg"] == pytest.approx(185.0 - 30.0, abs=1e-3)
    assert axes["A1"]["margin_rate_deg_s"] == pytest.approx(156.0 - 24.0, rel=1e-4)
    assert axes["A5"]["min_deg"] == pytest.approx(45.63, abs=1e-6)
    assert check.feasible and check.first_violation() is None
    # the same swing past A1's speed of 156 deg/s: the first violation names A1 and its speed
    Q[:, 0] = math.radians(170.0) * np.sin(1.2 * t)     # peak 204 deg/s
    P, Rs = forward_many(ROBOT, Q)
    rel = Rs @ EE_START_ORIENTATION.T
    poses = np.column_stack((P, np.arctan2(rel[:, 2, 1], rel[:, 2, 2]), -np.arcsin(rel[:, 2, 0]),
                             np.unwrap(np.arctan2(rel[:, 1, 0], rel[:, 0, 0]))))
    check = check_robot(ROBOT, t, poses)
    fv = check.first_violation()
    assert not check.feasible and fv["axis"] == "A1" and fv["limit"] == "speed"
    k = int(np.flatnonzero(np.abs(degrees(check.Qd[:, 0])) > 156.0)[0])
    assert fv["t_s"] == pytest.approx(t[k])


@pytest.mark.parametrize(("axis", "column", "value", "limit"), [
    (0, 6, -20.0, "range_min"), (0, 5, 25.0, "range_max"), (0, 7, 20.0, "speed"), (0, None, 10.0, "accel"),
    (4, 6, 46.0, "range_min"),
])
def test_first_violation_is_the_earliest_sample_past_each_kind_of_limit(axis, column, value, limit):
    """A1 swinging 30°·sin(0.8 t) (rate 24 deg/s, accel 19.2 deg/s²; A5 at 45.63°) past one tightened
    limit: the check names that axis and limit at the first sample past it, computed here by hand."""
    from mcas.plant.kinematics import EE_START_ORIENTATION, serial_robot_from_mapping, shipped_robot_block

    block = {**shipped_robot_block(), "dh": [list(r) for r in shipped_robot_block()["dh"]]}
    if column is None:
        block["qdd_max"] = [value if j == axis else v for j, v in enumerate(block["qdd_max"])]
    else:
        block["dh"][axis][column] = value
    robot = serial_robot_from_mapping(block)
    t = np.arange(0, 10.0, 0.0125)
    Q = np.tile(ROBOT.q_start, (t.size, 1))
    Q[:, 0] = math.radians(30.0) * np.sin(0.8 * t)
    P, Rs = forward_many(ROBOT, Q)
    rel = Rs @ EE_START_ORIENTATION.T
    poses = np.column_stack((P, np.arctan2(rel[:, 2, 1], rel[:, 2, 2]), -np.arcsin(rel[:, 2, 0]),
                             np.arctan2(rel[:, 1, 0], rel[:, 0, 0])))
    check = check_robot(robot, t, poses)
    series = {"range_min": -degrees(check.Q[:, axis]), "range_max": degrees(check.Q[:, axis]),
              "speed": np.abs(degrees(check.Qd[:, axis])),
              "accel": np.abs(degrees(check.Qdd[:, axis]))}[limit]
    bound = -value if limit == "range_min" else value
    k = int(np.flatnonzero(series > bound)[0])
    fv = check.first_violation()
    assert not check.feasible and fv["axis"] == f"A{axis + 1}" and fv["limit"] == limit
    assert fv["t_s"] == pytest.approx(t[k])
    assert check_robot(ROBOT, t, poses).feasible      # the shipped limits pass the same swing


@pytest.mark.parametrize("k", [0.4, 0.6])
def test_shipped_default_presets_are_drivable(k):
    """Every MCA's default preset on the s-curve at k = 0.4 and 0.6: the robot can drive it."""
    tight = {}
    for mca in mca_names():
        spec = get_mca(mca)
        robot = simulate_ride(spec, spec.preset("default"), get_track("s-curve"), k).robot
        assert robot.feasible, (mca, robot.text())
        tight[mca] = (robot.tightest(), float(robot.reach.min()))
    assert min(r for _, r in tight.values()) > 0.03     # at least 30 mm of reach left


def _clrn_problem(plant) -> TuningProblem:
    return TuningProblem(mca="CLRN", space=SearchSpace((Param("hp_zeta", 0.1, 3.0),)), plant=plant, scale=0.4)


@pytest.mark.parametrize(("changes", "limit"), [
    ({(0, 7): 20.0}, "speed"),            # A1 at most 20 deg/s (the ride needs 23)
    ({(0, 5): 60.0}, "range_max"),        # A1 range up to 60 deg (the ride turns to 89)
    ({(1, 0): 1200.0}, "reach"),          # a 100 mm shorter arm: eq. 3.2 is out of reach
])
def test_a_ride_inside_the_box_the_robot_cannot_drive_is_infeasible(changes, limit):
    plant = plant_profile_from_mapping(robot_block(changes))
    problem = _clrn_problem(plant)
    ev = evaluate(problem, {"hp_zeta": get_mca("CLRN").preset("default").hp_zeta})
    assert ev.status == "ok" and ev.G[0] == 1                 # the box passes ...
    assert ev.drivable is False and ev.feasible is False      # ... the robot cannot drive it
    spec = get_mca("CLRN")
    robot = simulate_ride(spec, spec.preset("default"), get_track("s-curve"), 0.4, plant).robot
    assert robot.first_violation()["limit"] == limit
    # the thesis comparison's switch: the robot reported, not required
    waived = plant.with_overrides(require_drivable=False)
    ev_waived = evaluate(_clrn_problem(waived), {"hp_zeta": 1.667})
    assert ev_waived.drivable is False and ev_waived.feasible is True
    # a ride set: one undrivable ride makes the candidate infeasible, in both feasibility modes
    ok = evaluate(_clrn_problem(None), {"hp_zeta": 1.667})
    assert ok.feasible and ok.drivable
    for mode in ("every-ride", "mf"):
        agg = combine({"hp_zeta": 1.667}, [("a", ok), ("b", ev)], "worst", mode)
        assert agg.feasible is False and agg.drivable is False
    assert combine({"hp_zeta": 1.667}, [("a", ok), ("b", ev_waived)], "worst", "mf").feasible


def test_the_tuner_ranks_an_undrivable_ride_behind_a_drivable_one():
    """With A1 limited to 20 deg/s a slow high-pass (hp_omega_n below about 0.23 rad/s) passes the box
    but needs more A1 speed: those candidates are infeasible and the best is drivable."""
    from tuner.tuning import tune

    plant = plant_profile_from_mapping(robot_block({(0, 7): 20.0}))
    problem = TuningProblem(mca="CLRN", space=SearchSpace((Param("hp_omega_n", 0.1, 1.5, log=True),)),
                            plant=plant, scale=0.4)
    result = tune(problem, sampler="random", budget=12, seed=1)
    evs = [t.evaluation for t in result.trials]
    assert all(e.feasible == (e.G[0] == 1 and e.drivable) for e in evs)
    assert any(e.drivable for e in evs) and any(not e.drivable and e.G[0] == 1 for e in evs)
    assert result.best.evaluation.drivable


def test_robot_block_of_a_simulated_ride():
    from service.simulation import score_ride

    ride = score_ride("CLG", 0.6)
    d = ride.as_dict()
    block = d["robot"]
    assert block["feasible"] is True and d["drivable"] is True and d["feasible"] is True
    assert block["axis_unit"] == "deg"
    assert set(block["axes"]) == {"A1", "A2", "A3", "A4", "A5", "A6"}
    a1 = block["axes"]["A1"]
    assert a1["range_deg"] == [-185.0, 185.0] and a1["speed_limit_deg_s"] == 156.0
    assert a1["margin_max_deg"] == pytest.approx(185.0 - a1["max_deg"])
    assert a1["max_deg"] == pytest.approx(float(degrees(ride.motion.robot.Q[:, 0]).max()))
    assert 0.0 < block["reach_margin_m"] < 0.08
    assert block["first_violation"] is None
    assert "wrist" in block and block["wrist"]["min_abs_A5_deg"] > 5.0
    assert any("acceleration" in a for a in block["assumptions"])
    series = ride.series()
    assert np.asarray(series["axes_deg"]).shape == (ride.motion.t.size, 6)
    assert radians(series["axes_deg"][0]) == pytest.approx(ride.motion.robot.Q[0])


@pytest.mark.parametrize("cycle", [0.012, 0.004])
def test_exported_axes_drive_the_robot_to_the_exported_pose(tmp_path, cycle):
    """``simulate --export``: A1-A6 (deg) beside the EE pose; FK of a row's axes is its pose (1e-6 m)."""
    from mcas.plant.kinematics import ee_pose_to_matrix
    from mcas.plant.rsi_export import read_rsi_axes, read_rsi_csv, write_rsi_csv

    spec = get_mca("OpRN")
    motion = simulate_ride(spec, spec.preset("default"), get_track("s-curve"), 0.6)
    path = write_rsi_csv(motion, tmp_path / "ride.csv", cycle=cycle)
    t, pose = read_rsi_csv(path)
    t_axes, axes_deg = read_rsi_axes(path)
    np.testing.assert_array_equal(t, t_axes)
    assert np.diff(t) == pytest.approx(cycle) and axes_deg.shape == (t.size, 6)
    np.testing.assert_allclose(axes_deg[0], degrees(ROBOT.q_start), atol=2.0)   # starts near eq. 3.1
    P, Rs = forward_many(ROBOT, radians(axes_deg))
    assert np.abs(P - pose[:, :3]).max() < 1e-6
    for k in range(0, t.size, 50):
        assert np.abs(Rs[k] - ee_pose_to_matrix(pose[k])[1]).max() < 1e-6
    # the exported axes follow the ride's own axis history
    np.testing.assert_allclose(axes_deg[::5, 0], np.interp(t[::5], motion.t, degrees(motion.robot.Q[:, 0])),
                               atol=0.05)


def test_mf_table_marks_a_cell_whose_best_ride_the_robot_cannot_drive():
    from service.formatting import mf_grid

    cell = {"MF": 15, "study_id": "s1", "k_S": 0.4, "k_S1": 1.0, "cost": 0.1, "status": "done",
            "n_trials": 2, "budget": 2}
    table = {"track": "lane-change", "scales": ["0.40", "0.50"], "mcas": ["CLRN"],
             "cells": {"CLRN": {"0.40": {**cell, "drivable": True}, "0.50": {**cell, "drivable": False}}}}
    text = mf_grid(table)
    row = next(line for line in text.splitlines() if line.startswith("CLRN"))
    assert row.count("!") == 1 and row.rstrip().endswith("!")
    assert "the robot cannot drive" in text
    table["cells"]["CLRN"]["0.50"]["drivable"] = None     # a study stored before the robot check
    assert "!" not in mf_grid(table)
