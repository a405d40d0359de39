"""Well-tuned index, scale factors, cue errors, penalties and the report on hand-built rides."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from criteria_motion_factory import make_motion, peak, sine_track
from scipy.integrate import trapezoid

from criteria import bits_table_row, evaluate, get_profile, level_of
from criteria.cue_errors import cue_errors, max_shape_error
from criteria.penalties import (
    heaviside_power,
    position_penalty,
    scale_penalty,
    threshold_penalty,
    translational_penalty,
    washout_penalty,
)
from criteria.report import TABLE_COLUMNS
from criteria.scale_factors import internal_scale_factor, mca_scale_factor, translational_ratio
from criteria.well_tuned_index import mf_from_groups
from mcas.errors import McatuneError
from mcas.motion import G
from mcas.plant.profile import WorkspaceLimits

N = 401
P = get_profile()
TILT_MAX = WorkspaceLimits().tilt_max


def nominal(**signals):
    """k = 0.5 on a 2 m/s² sine: perfect tracking by pure translation (MF 15)."""
    return make_motion(sine_track(N), k=0.5, **signals)


# --- scale factors (eq. 5.4, 5.15, C5*) -------------------------------------------------------------

def test_k_S1_of_a_proportional_ride_is_the_proportion():
    m = nominal(f_y=0.8 * 0.5 * sine_track(N))
    r = evaluate(m)
    assert r.quantities.k_S1 == pytest.approx(0.8, rel=1e-12)
    assert r.quantities.k_S == pytest.approx(0.4, rel=1e-12)  # k_S = k·k_S1


def test_k_S1_uses_trapezoid_and_k_Sm_uses_sums():
    t = np.linspace(0.0, 1.0, 11)
    target = np.ones(11)
    simulated = t ** 2
    # trapezoid with h = 0.1: 0.1·(Σt² − (0 + 1)/2) = 0.1·(3.85 − 0.5) = 0.335; ∫1 = 1
    assert mca_scale_factor(simulated, target) == pytest.approx(0.335, rel=1e-12)
    # eq. 5.4 sums: Σt² / Σ1 = 3.85 / 11 = 0.35
    assert internal_scale_factor(simulated, target) == pytest.approx(0.35, rel=1e-12)


def test_scale_factors_are_zero_for_a_zero_target():
    m = make_motion(np.zeros(N), k=0.5, f_y=np.ones(N), a_Sy=np.ones(N))
    r = evaluate(m)
    assert r.quantities.k_S1 == 0.0 and r.quantities.k_S == 0.0 and r.quantities.k_a == 0.0
    assert internal_scale_factor(np.ones(5), np.zeros(5)) == 0.0


def test_k_a_uses_absolute_values_on_a_symmetric_ride():
    f_V = 0.5 * sine_track(N)
    # a translation of opposite sign still counts: the signed ratio would be ∫a/∫a ~ 0/0
    assert abs(trapezoid(f_V)) < 1e-9
    assert translational_ratio(-0.6 * f_V, f_V) == pytest.approx(0.6, rel=1e-12)
    r = evaluate(nominal(a_Sy=0.3 * 0.5 * sine_track(N)))
    assert r.quantities.k_a == pytest.approx(0.3, rel=1e-12)


# --- cue errors (eq. 5.5) ---------------------------------------------------------------------------

def test_pure_scaling_has_no_shape_error_and_known_scale_error():
    f_V = sine_track(N)
    e = cue_errors(f_V, 0.8 * f_V)
    assert e.k_Sm[0] == pytest.approx(0.8, rel=1e-12)
    np.testing.assert_allclose(e.shape[0], 0.0, atol=1e-14)
    np.testing.assert_allclose(e.scale[0], 0.2 * f_V, rtol=1e-12, atol=1e-14)


def test_max_shape_error_hand_computed_bump():
    # scaled target 1 on 5 samples, simulated 1 except one sample 1.5:
    # k_Sy = 5.5/5 = 1.1; Δsh = 1.1 − f_S = 0.1 (four samples), −0.4 (bump) -> e* = 0.4
    f_V = np.ones(5)
    f_S = np.array([1.0, 1.0, 1.5, 1.0, 1.0])
    assert max_shape_error(f_V, f_S) == pytest.approx(0.4, rel=1e-12)
    m = make_motion(np.full(5, 2.0), k=0.5, f_y=f_S)
    assert evaluate(m).quantities.e_f_sh == pytest.approx(0.4, rel=1e-12)


def test_shape_error_does_not_depend_on_scaling_the_target():
    f_V = sine_track(N)
    f_S = 0.5 * f_V + 0.05 * np.cos(np.arange(N))
    np.testing.assert_allclose(cue_errors(f_V, f_S).shape, cue_errors(0.5 * f_V, f_S).shape, atol=1e-12)


def test_surge_shape_error_is_max_abs_surge_force():
    m = nominal(f_x=peak(N, -0.3) + peak(N, 0.1, at=10))
    assert evaluate(m).quantities.e_f_sh_surge == pytest.approx(0.3, rel=1e-12)


def test_cue_errors_reject_mismatched_shapes():
    with pytest.raises(ValueError, match="shape"):
        cue_errors(np.ones(5), np.ones(6))


# --- combined criteria bits: each flips exactly at its threshold -------------------------------------

def test_nominal_ride_satisfies_everything():
    r = evaluate(nominal())
    assert r.MF == 15 and r.level == "High" and r.G == (1, 1, 1, 1)
    assert all(all(comp.values()) for comp in r.index.bits.values())


@pytest.mark.parametrize(("field", "criterion", "bit", "threshold"), [
    ("omega_x", "C2", "omega_Sx", P.omega_th),
    ("omega_y", "C2", "omega_Sy", P.omega_th),
    ("omega_dot_x", "C2", "omega_dot_Sx", P.omega_dot_th),
    ("omega_dot_y", "C2", "omega_dot_Sy", P.omega_dot_th),
    ("phi", "C1", "phi_S", TILT_MAX),
    ("theta", "C1", "theta_S", TILT_MAX),
])
def test_rate_and_tilt_bits_flip_exactly_at_threshold(field, criterion, bit, threshold):
    at = evaluate(nominal(**{field: peak(N, -threshold)}))
    above = evaluate(nominal(**{field: peak(N, -np.nextafter(threshold, np.inf))}))
    assert at.index.bits[criterion][bit] == 1
    assert above.index.bits[criterion][bit] == 0
    assert above.index.combined[criterion] == 0


@pytest.mark.parametrize("column", range(6))
@pytest.mark.parametrize("side", [0, 1])
def test_each_pose_coordinate_bit_flips_at_its_box_limit(column, side):
    name = ("x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E")[column]
    limit = WorkspaceLimits().box()[name][side]
    outside = np.nextafter(limit, np.inf if side else -np.inf)
    for value, expected in ((limit, 1), (outside, 0)):
        pose = np.tile((2.678, 0.0, 2.292, 0.0, 0.0, 0.0), (N, 1))
        pose[N // 2, column] = value
        r = evaluate(nominal(ee_pose=pose))
        assert r.index.bits["C1"][name] == expected, (name, value)
    assert r.MF < 8 and r.level == "Not satisfied"


def test_alpha_bit_flips_at_pi():
    assert evaluate(nominal(alpha=peak(N, math.pi))).index.bits["C1"]["alpha"] == 1
    r = evaluate(nominal(alpha=peak(N, np.nextafter(math.pi, 4.0))))
    assert r.index.bits["C1"]["alpha"] == 0 and r.MF == 7


def test_extra_specific_force_bit_uses_h_times_roll_acceleration():
    # h·ω̇ = 0.5·0.2 = 0.1 = k_fT: holds; a stricter k_fT fails only the f_T bit
    m = nominal(omega_dot_x=peak(N, 0.2))
    assert evaluate(m).index.bits["C2"]["f_T"] == 1
    r = evaluate(m, P.with_overrides(k_fT=0.09))
    assert r.index.bits["C2"]["f_T"] == 0 and r.index.bits["C2"]["omega_dot_Sx"] == 1
    assert r.quantities.f_T == pytest.approx(0.1, rel=1e-12)
    assert r.MF == 11


def test_shape_error_bit_flips_around_delta_O():
    # bump d on 5 samples of a unit target: e* = 0.8·d (see the hand case above)
    def ride(e_star):
        d = e_star / 0.8
        return make_motion(np.full(5, 2.0), k=0.5, f_y=np.array([1.0, 1.0, 1.0 + d, 1.0, 1.0]))
    assert evaluate(ride(0.17 * (1 - 1e-9))).index.bits["C3"]["e_sh"] == 1
    r = evaluate(ride(0.17 * (1 + 1e-9)))
    assert r.index.bits["C3"]["e_sh"] == 0 and r.G[1] == 0


def test_surge_shape_error_bit_and_switch():
    m = nominal(f_x=peak(N, 0.2))
    r = evaluate(m)
    assert r.index.bits["C3"] == {"e_sh": 1, "e_sh_surge": 0} and r.MF == 11
    r_off = evaluate(m, P.with_overrides(surge_in_C3=False))
    assert r_off.index.bits["C3"]["e_sh_surge"] == 0 and r_off.MF == 15


def test_pitch_switch_decides_whether_pitch_enters_C2():
    m = nominal(omega_y=peak(N, 0.2))
    assert evaluate(m).MF == 11
    r = evaluate(m, P.with_overrides(pitch_in_C2=False))
    assert r.index.bits["C2"]["omega_Sy"] == 0 and r.index.combined["C2"] == 1 and r.MF == 15


def test_k_S_bit_flips_at_the_range_ends():
    # perfect tracking: k_S = k exactly
    for k, expected in ((0.36, 1), (np.nextafter(0.36, 0.0), 0), (1.0, 1), (np.nextafter(1.0, 2.0), 0)):
        r = evaluate(make_motion(sine_track(N), k=k))
        assert r.index.bits["C4"]["k_S"] == expected, k


def test_k_a_bit_flips_at_k_a_min():
    f_V = 0.5 * sine_track(N)
    assert evaluate(nominal(a_Sy=0.5 * f_V)).index.bits["C5"]["k_a"] == 1
    r = evaluate(nominal(a_Sy=0.49 * f_V))
    assert r.index.bits["C5"]["k_a"] == 0


# --- MF and levels (eq. 5.16-5.17, Tab. 5.10) ---------------------------------------------------------

def test_only_C5_failing_gives_14_high():
    r = evaluate(nominal(a_Sy=0.2 * 0.5 * sine_track(N)))
    assert r.G == (1, 1, 1, 0) and r.MF == 14 and r.level == "High"


def test_only_C4_failing_gives_13_medium():
    r = evaluate(make_motion(sine_track(N), k=0.3))
    assert r.G == (1, 1, 0, 1) and r.MF == 13 and r.level == "Medium"


def test_false_cue_gives_low():
    r = evaluate(nominal(omega_x=peak(N, 0.2)))
    assert r.G == (1, 0, 1, 1) and r.MF == 11 and r.level == "Low"


def test_workspace_violation_dominates():
    pose = np.tile((2.678, 0.0, 2.292, 0.0, 0.0, 0.0), (N, 1))
    pose[:, 2] = 3.0  # z_E above 2.8 m
    r = evaluate(nominal(ee_pose=pose))
    assert r.G[0] == 0 and r.MF == 7 and r.level == "Not satisfied"


@pytest.mark.parametrize(("MF", "level"), [(15, "High"), (14, "High"), (13, "Medium"), (12, "Medium"),
                                           (11, "Low"), (8, "Low"), (7, "Not satisfied"),
                                           (0, "Not satisfied")])
def test_level_of_tab_5_10(MF, level):
    assert level_of(MF) == level


@pytest.mark.parametrize("bad", [16, -1, 3.5, True])
def test_level_of_rejects_non_index_values(bad):
    with pytest.raises(ValueError, match="MF"):
        level_of(bad)


def test_mf_is_the_binary_number_of_the_groups():
    assert mf_from_groups(1, 0, 1, 1) == 11
    assert mf_from_groups(0, 1, 1, 1) == 7


# --- penalties (Tab. 5.12) --------------------------------------------------------------------------

def test_heaviside_power():
    assert heaviside_power(-1.0, 2) == 0.0 and heaviside_power(-1.0, 0) == 0.0
    assert heaviside_power(0.0, 0) == 1.0 and heaviside_power(2.0, 2) == 4.0


def test_penalties_zero_inside_limits_except_in_range_scale_term():
    r = evaluate(nominal())
    pen = r.penalties.as_dict()
    assert {k: v for k, v in pen.items() if k != "J_sc"} == dict.fromkeys(
        ("J_P", "J_fsh", "J_omega", "J_omega_dot", "J_tr", "J_Wo"), 0.0)
    # k_S = 0.5 inside [0.36, 1]: k_Jsc·(e^{(1 − 0.5)²} − 1)
    assert pen["J_sc"] == pytest.approx(0.1 * (math.exp(0.25) - 1), rel=1e-12)


def test_position_penalty_hand_computed():
    pose = np.tile((2.678, 0.0, 2.292, 0.0, 0.0, 0.0), (N, 1))
    pose[5, 0] = 3.7      # x_E 0.5 m above 3.2
    pose[6, 2] = 1.5      # z_E 0.3 m below 1.8
    r = evaluate(nominal(ee_pose=pose, alpha=peak(N, -math.pi - 0.2)))
    expected = (math.exp(0.25) - 1) + (math.exp(0.09) - 1) + (math.exp(0.04) - 1)
    assert r.penalties.J_P == pytest.approx(expected, rel=1e-9)
    assert position_penalty(np.array([0.0]), np.array([1.0]), np.array([0.0]), np.array([1.0])) == 0.0


def test_position_penalty_overflow_is_infinite_not_clipped():
    assert position_penalty(np.array([0.0]), np.array([100.0]), np.array([0.0]), np.array([1.0])) == math.inf


def test_shape_omega_and_acceleration_penalties_hand_computed():
    r = evaluate(nominal(omega_x=peak(N, P.delta_S + 0.2), omega_dot_y=peak(N, -(0.2 + 0.3)),
                         f_x=peak(N, 0.17 + 0.3)))
    assert r.penalties.J_omega == pytest.approx(math.exp(0.04) - 1, rel=1e-9)
    assert r.penalties.J_omega_dot == pytest.approx(math.exp(0.09) - 1, rel=1e-9)  # pitch counts
    assert r.penalties.J_fsh == pytest.approx(math.exp(0.09) - 1, rel=1e-9)        # surge counts
    assert threshold_penalty(0.2, 0.5 * 0.17) == pytest.approx(math.exp(0.115 ** 2) - 1, rel=1e-12)


def test_omega_penalty_uses_delta_S_of_the_autotuning_presets():
    m = nominal(omega_x=peak(N, 0.102))  # under omega_th = 0.1047, over delta_S = 0.1
    r = evaluate(m, get_profile("zyro-AT1"))
    assert r.index.bits["C2"]["omega_Sx"] == 1
    assert r.penalties.J_omega == pytest.approx(math.exp(0.002 ** 2) - 1, rel=1e-6)


def test_translational_and_washout_penalties_hand_computed():
    r = evaluate(nominal(a_Sy=0.2 * 0.5 * sine_track(N), phi=np.linspace(0.0, 0.01, N)))
    assert r.penalties.J_tr == pytest.approx(math.exp(0.09) - 1, rel=1e-9)
    assert r.penalties.J_Wo == pytest.approx(math.exp((G * 0.01) ** 2) - 1, rel=1e-12)
    assert translational_penalty(0.6, 0.5) == 0.0
    assert washout_penalty(0.0) == 0.0


def test_scale_penalty_reconstruction_shape():
    k_min, k_max, k_Jsc = 0.36, 1.0, 0.1
    assert scale_penalty(0.2, k_min, k_max, k_Jsc) == pytest.approx(math.exp(0.16 ** 2) - 1, rel=1e-12)
    assert scale_penalty(1.3, k_min, k_max, k_Jsc) == pytest.approx(math.exp(0.09) - 1, rel=1e-12)
    assert scale_penalty(0.5, k_min, k_max, k_Jsc) == pytest.approx(0.1 * (math.exp(0.25) - 1), rel=1e-12)
    # continuous at k_max (0 on both sides)
    assert scale_penalty(k_max, k_min, k_max, k_Jsc) == 0.0
    assert scale_penalty(k_max + 1e-6, k_min, k_max, k_Jsc) == pytest.approx(0.0, abs=1e-11)
    # inside: strictly decreasing, so a larger scale is preferred
    inside = [scale_penalty(k, k_min, k_max, k_Jsc) for k in np.linspace(k_min, k_max, 50)]
    assert np.all(np.diff(inside) < 0)
    # at k_min the reconstruction jumps from k_Jsc·(e^{0.64²} − 1) inside to ~0 just outside
    assert scale_penalty(k_min, k_min, k_max, k_Jsc) == pytest.approx(0.1 * (math.exp(0.64 ** 2) - 1))
    assert scale_penalty(k_min - 1e-6, k_min, k_max, k_Jsc) == pytest.approx(0.0, abs=1e-11)
    # outside grows with the distance
    assert scale_penalty(0.1, k_min, k_max, k_Jsc) > scale_penalty(0.2, k_min, k_max, k_Jsc)


# --- report -----------------------------------------------------------------------------------------

EXPECTED_KEYS = {"MF", "level", "G", "bits", "k_S", "k_S1", "k_a", "e_f_sh", "e_f_sh_surge", "max_omega",
                 "max_omega_dot", "performance_indicator", "good_criterion", "normalized_good_criterion",
                 "penalties", "profile", "assumptions", "table_row", "margins", "violation"}


def test_as_dict_keys_and_json():
    r = evaluate(nominal(omega_x=peak(N, 0.05), omega_y=peak(N, -0.07)), get_profile("clg-AT"))
    d = r.as_dict()
    assert set(d) == EXPECTED_KEYS
    assert json.loads(json.dumps(d)) == d
    assert d["profile"] == "clg-AT" and d["G"] == [1, 1, 1, 1]
    assert set(d["bits"]) == {"C1", "C2", "C3", "C4", "C5", "combined"}
    assert d["table_row"] == bits_table_row(r)
    assert set(d["bits"]["C1"]) == {"x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E", "alpha", "phi_S",
                                    "theta_S"}
    assert set(d["bits"]["C2"]) == {"omega_Sx", "omega_dot_Sx", "omega_Sy", "omega_dot_Sy", "f_T"}
    assert d["bits"]["combined"] == {"C1": 1, "C2": 1, "C3": 1, "C4": 1, "C5": 1}
    assert d["max_omega"] == {"roll": 0.05, "pitch": 0.07, "governing": 0.07}
    assert set(d["penalties"]) == {"J_P", "J_fsh", "J_omega", "J_omega_dot", "J_sc", "J_tr", "J_Wo"}
    assert set(d["good_criterion"]["partial"]) == {f"lambda{q}{p}_{c}" for q in (1, 2) for p in "fw"
                                                   for c in ("sc", "sh")}
    assert all(isinstance(a, str) and a for a in d["assumptions"])


def test_bits_table_row_columns_and_MF():
    r = evaluate(nominal(omega_y=peak(N, 0.2), a_Sy=0.1 * sine_track(N)))
    row = bits_table_row(r)
    assert tuple(row) == TABLE_COLUMNS
    assert row["omega_Sx"] == 0  # pitch rate folded into the angular-velocity column
    assert row["k_a"] == 0 and row["MF"] == r.MF == 10


@pytest.mark.parametrize(("field", "row"), [("f_y", 7), ("omega_dot_y", 0), ("alpha", N - 1)])
def test_non_finite_input_names_field_and_row(field, row):
    x = np.zeros(N)
    x[row] = np.nan
    with pytest.raises(McatuneError, match=rf"{field}.*row {row}"):
        evaluate(nominal(**{field: x, "a_Sy": np.zeros(N)}))


def test_bad_ee_pose_names_row_and_column():
    pose = np.tile((2.678, 0.0, 2.292, 0.0, 0.0, 0.0), (N, 1))
    pose[3, 2] = np.inf
    with pytest.raises(McatuneError, match=r"ee_pose.*row 3.*z_E"):
        evaluate(nominal(ee_pose=pose))
    with pytest.raises(McatuneError, match="ee_pose"):
        evaluate(nominal(ee_pose=pose[:, :5]))


def test_wrong_length_and_time_are_named():
    with pytest.raises(McatuneError, match="omega_x"):
        evaluate(nominal(omega_x=np.zeros(N - 1)))
    t = 0.01 * np.arange(N)
    t[10] = t[9]
    with pytest.raises(McatuneError, match=r"t: not strictly increasing at row 10"):
        evaluate(nominal(t=t))


def test_profile_type_checked():
    with pytest.raises(TypeError, match="CriteriaProfile"):
        evaluate(nominal(), "default")


def test_scale_penalty_continuous_form_has_no_trap_below_k_min():
    k_min, k_max, k_Jsc = 0.4, 1.0, 0.1
    at_min = scale_penalty(k_min, k_min, k_max, k_Jsc, continuous=True)
    assert at_min == pytest.approx(0.1 * (math.exp(0.36) - 1))
    # continuous at k_min and monotone below it: k_S just under k_min is never cheaper
    assert scale_penalty(k_min - 1e-9, k_min, k_max, k_Jsc, continuous=True) == pytest.approx(at_min)
    assert scale_penalty(0.3, k_min, k_max, k_Jsc, continuous=True) == pytest.approx(
        at_min + math.exp(0.01) - 1)
    assert scale_penalty(0.3, k_min, k_max, k_Jsc, continuous=True) > at_min
    # inside and above the range it is the SPEC reconstruction unchanged
    for k in (0.5, 0.9, 1.0, 1.2):
        assert scale_penalty(k, k_min, k_max, k_Jsc, continuous=True) == scale_penalty(k, k_min, k_max, k_Jsc)
    assert get_profile("default").J_sc_continuous  # the profiles' default
