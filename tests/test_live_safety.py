"""The trajectory PC's safety layer: ramps within the speed limits, the guard's clamps, a ride whose
MCA asks for more than the robot may do is clamped (and says so) yet ends at its start axes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from live.converter import CircularConverter
from live.cycle import RIDE, RidePlan, TrackInput
from live.safety import (
    CLAMP_RANGE,
    CLAMP_SPEED,
    RAMP_SPEED_FRACTION,
    RANGE_MARGIN_DEG,
    AxisLimits,
    Ramp,
    guard,
)
from mcas.motion import scale
from mcas.plant.kinematics import kr500_1
from mcas.plant.robocoaster import default_plant_profile
from mcas.registry import get_mca
from mcas.tracks import get_track

LIMITS = AxisLimits.of(kr500_1())


def test_kr500_limits_in_degrees():
    np.testing.assert_allclose(LIMITS.q_max, [185, 35, 154, 350, 130, 350])
    np.testing.assert_allclose(LIMITS.qd_max, [156, 156, 156, 330, 330, 615])


@pytest.mark.parametrize("v0", [0.0, 20.0])
def test_ramp_reaches_rest_within_the_speed_limits(v0):
    q0, q1 = np.array([0, -21.37, -24.26, 0, 45.63, 0]), np.array([30, -10, -40, 5, 60, -20])
    ramp = Ramp(q0, np.full(6, v0), q1, 0.004, LIMITS)
    path = np.array([ramp.at(i, np.empty(6)).copy() for i in range(ramp.n + 1)])
    steps = np.diff(np.vstack((q0 - np.full(6, v0) * 0.004, path)), axis=0)
    assert np.abs(steps[0] - v0 * 0.004).max() < 1e-9  # starts at the speed it had
    speed = np.abs(np.diff(path, axis=0)) / 0.004
    assert np.all(speed.max(axis=0) <= np.maximum(RAMP_SPEED_FRACTION * LIMITS.qd_max, v0) * 1.01)
    last, largest = np.abs(path[-1] - path[-2]), np.abs(np.diff(path, axis=0)).max(axis=0)
    assert np.array_equal(path[-1], q1) and np.all(last <= 1e-3 * largest)  # comes to rest on q1
    assert ramp.T >= 1.0


def test_guard_clamps_range_and_speed_and_says_which():
    q_set = np.array([0.0, -21.0, -24.0, 0.0, 45.0, 0.0])
    q = q_set + [0.1, 0, 0, 0, 0, 0]
    assert guard(q, q_set, LIMITS, 0.012) == 0 and q[0] == 0.1
    q = q_set + [5.0, 0, 0, 0, 0, 0]  # 5 deg in one 12 ms cycle: 417 deg/s > 156
    assert guard(q, q_set, LIMITS, 0.012) == CLAMP_SPEED and q[0] == pytest.approx(156 * 0.012)
    q_set2 = np.array([184.9, 0, 0, 0, 0, 0.0])
    q = q_set2 + [1.0, 0, 0, 0, 0, 0]
    assert guard(q, q_set2, LIMITS, 0.012) == CLAMP_RANGE and q[0] == 185 - RANGE_MARGIN_DEG
    q = np.array([np.nan, 0, 0, 0, 0, 0.0])
    assert guard(q, q_set, LIMITS, 0.012) & CLAMP_RANGE and q[0] == q_set[0]


def test_a_ride_beyond_a_tight_speed_limit_is_clamped_recorded_and_ends_at_rest():
    spec, plant = get_mca("CLRN"), default_plant_profile()
    target = scale(get_track("s-curve"), 1.0)
    stepper = spec.stepper(spec.preset("default"), target.Ts)
    tight = dataclasses.replace(LIMITS, qd_max=np.array([3.0, 156, 156, 330, 330, 615]))  # A1: 3 deg/s
    plan = RidePlan(stepper, CircularConverter(plant, target.Ts), kr500_1(), TrackInput(target), 0.012, tight)
    plan.begin([0.0, -21.37, -24.26, 0.0, 45.63, 0.0])
    q, q_set, axes, phases = np.empty(6), plan.q_ctrl.copy(), [], []
    for _ in range(20_000):
        phase = plan.next(q_set, q)
        phases.append(phase)
        axes.append(q.copy())
        q_set[:] = q
        if phase == 4:
            break
    axes, phases = np.array(axes), np.array(phases)
    assert plan.clamped_cycles > 0 and any(e["kind"] == "clamp" for e in plan.events)
    steps = np.abs(np.diff(np.vstack((plan.q_ctrl, axes)), axis=0))
    assert steps[:, 0].max() <= 3.0 * 0.012 + 1e-12  # never faster than the limit, never a jump
    assert np.abs(axes[phases == RIDE, 0]).max() > 1.0  # it did ride
    assert np.abs(axes[-1] - plan.q_ctrl).max() <= 1e-9
