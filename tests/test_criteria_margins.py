"""Graded criterion margins (criteria.margins): hand-computed excesses and agreement with the 0/1 bits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from criteria_motion_factory import make_motion, peak, sine_track

from criteria import evaluate, get_profile
from criteria.margins import excess_above, excess_below, total_violation
from mcas.plant.profile import WorkspaceLimits
from tuner.cost import CostWeights, weighted_cost

N = 401
P = get_profile()


def nominal(**signals):
    return make_motion(sine_track(N), k=0.5, **signals)


def test_excess_helpers_hand_cases():
    assert excess_above(0.11, 0.10) == pytest.approx(0.1)  # 10 % over the limit
    assert excess_above(0.10, 0.10) == 0.0 and excess_above(0.05, 0.10) == 0.0
    assert excess_below(0.3, 0.4) == pytest.approx(0.25)  # 25 % under a lower limit
    assert excess_below(0.5, 0.4) == 0.0
    assert excess_above(0.2, 0.0) == pytest.approx(0.2)  # limit 0: absolute excess


def test_nominal_ride_has_no_violation():
    r = evaluate(nominal())
    assert r.MF == 15 and r.violation == 0.0
    assert all(v == 0.0 for comp in r.margins.values() for v in comp.values())


def test_roll_rate_margin_is_the_relative_excess():
    r = evaluate(nominal(omega_x=peak(N, -1.1 * P.omega_th)))
    assert r.index.bits["C2"]["omega_Sx"] == 0
    assert r.margins["C2"]["omega_Sx"] == pytest.approx(0.1, rel=1e-9)
    assert r.violation == pytest.approx(0.1, rel=1e-9)
    assert r.as_dict()["violation"] == pytest.approx(0.1, rel=1e-9)


def test_box_margin_is_in_units_of_the_span():
    lower, upper = WorkspaceLimits().box()["z_E"]
    pose = np.tile((2.678, 0.0, 2.292, 0.0, 0.0, 0.0), (N, 1))
    pose[N // 2, 2] = upper + 0.05 * (upper - lower)
    r = evaluate(nominal(ee_pose=pose))
    assert r.margins["C1"]["z_E"] == pytest.approx(0.05, rel=1e-9) and r.index.bits["C1"]["z_E"] == 0


@pytest.mark.parametrize(("signals", "profile"), [
    ({"omega_y": peak(N, 0.2)}, P),
    ({"omega_y": peak(N, 0.2)}, P.with_overrides(pitch_in_C2=False)),
    ({"f_x": peak(N, 0.2)}, P),
    ({"f_x": peak(N, 0.2)}, P.with_overrides(surge_in_C3=False)),
    ({"omega_dot_x": peak(N, 0.25), "alpha": peak(N, 3.5)}, P),
])
def test_margins_agree_with_bits_and_the_profile_switches(signals, profile):
    r = evaluate(nominal(**signals), profile)
    for name, comp in r.index.bits.items():
        for key, bit in comp.items():
            assert (r.margins[name][key] == 0.0) == bool(bit), (name, key)
    assert (r.violation == 0.0) == (r.MF == 15)
    assert r.violation == pytest.approx(total_violation(r.margins, profile))


def test_cost_violation_term_is_optional_and_weighted():
    pen = {f"J_{k}": 0.0 for k in ("P", "fsh", "omega", "omega_dot", "sc", "tr", "Wo")}
    assert weighted_cost(CostWeights(), pen, MF=11, violation=0.3) == 0.0  # weight 0: the thesis cost
    assert weighted_cost(CostWeights(violation=100), pen, MF=11, violation=0.3) == pytest.approx(30.0)
    assert math.isclose(weighted_cost(CostWeights(violation=100), pen, MF=15, violation=0.0), 0.0)
