"""Criteria profiles: packaged data (Tab. 5.9, 5.13, C.1, C.2), overrides and bad values."""

from __future__ import annotations

import math

import pytest

from criteria import CriteriaProfile, get_profile, profile_names
from mcas.errors import McatuneError


def test_profile_names_are_the_thesis_presets():
    assert set(profile_names()) == {"default", "zyro-AT1", "zyro-AT2", "zyro-AT3", "clrn-AT", "clg-AT"}


def test_default_profile_is_tab_5_9():
    p = get_profile("default")
    assert p.delta_O == 0.17
    assert p.omega_th == pytest.approx(math.radians(6.0), rel=1e-15)
    assert p.omega_dot_th == 0.2
    assert (p.k_S_min, p.k_S_max, p.k_a_min) == (0.36, 1.0, 0.5)
    assert (p.k_fT, p.k_e, p.h) == (0.1, 1.0, 0.5)
    assert p.delta_S == p.omega_th
    assert p.pitch_in_C2 and p.surge_in_C3


def test_packaged_default_equals_dataclass_defaults():
    assert get_profile() == CriteriaProfile()


@pytest.mark.parametrize(
    ("name", "k_S_min", "k_S_max", "k_a_min"),
    [("zyro-AT1", 0.4, 1.0, 0.4), ("zyro-AT2", 0.4, 0.4, 0.4), ("zyro-AT3", 0.4, 0.4, 0.5),
     ("clrn-AT", 0.4, 1.0, 0.6), ("clg-AT", 0.4, 1.0, 0.6)],
)
def test_autotuning_presets_limit_values(name, k_S_min, k_S_max, k_a_min):
    p = get_profile(name)
    assert p.name == name
    assert (p.k_S_min, p.k_S_max, p.k_a_min) == (k_S_min, k_S_max, k_a_min)
    assert (p.k_O, p.delta_O, p.delta_S, p.omega_dot_th) == (1.0, 0.17, 0.1, 0.2)
    # not overridden by the presets: the Tab. 5.9 angular-rate threshold of C2*
    assert p.omega_th == get_profile().omega_th


def test_unknown_profile_name_is_named():
    with pytest.raises(McatuneError, match="no-such-profile"):
        get_profile("no-such-profile")


def test_with_overrides_changes_only_named_fields_and_records_them():
    base = get_profile()
    p = base.with_overrides(k_e=2, pitch_in_C2=False)
    assert p.k_e == 2.0 and isinstance(p.k_e, float)
    assert p.pitch_in_C2 is False
    assert p.delta_O == base.delta_O
    assert base.k_e == 1.0  # frozen original untouched
    assert any("k_e=2.0" in a and "pitch_in_C2=False" in a for a in p.assumptions)
    assert not any("overridden" in a for a in base.assumptions)


def test_unknown_override_field_is_named():
    with pytest.raises(McatuneError, match="omega_thresh"):
        get_profile().with_overrides(omega_thresh=0.1)


@pytest.mark.parametrize("field", ["delta_O", "omega_th", "omega_dot_th", "k_S_min", "k_a_min", "k_fT", "k_e",
                                   "h", "delta_S", "k_Jsc", "a_max", "omega_max"])
@pytest.mark.parametrize("value", [-0.1, math.nan, math.inf])
def test_negative_or_non_finite_threshold_is_named(field, value):
    with pytest.raises(McatuneError, match=field):
        get_profile().with_overrides(**{field: value})


@pytest.mark.parametrize("field", ["delta_O", "delta_S", "a_max", "omega_max"])
def test_zero_divisor_fields_rejected(field):
    with pytest.raises(McatuneError, match=field):
        get_profile().with_overrides(**{field: 0.0})


def test_inverted_scale_range_rejected():
    with pytest.raises(McatuneError, match="k_S_min"):
        get_profile().with_overrides(k_S_min=0.8, k_S_max=0.5)


def test_k_O_above_one_rejected():
    with pytest.raises(McatuneError, match="k_O"):
        get_profile().with_overrides(k_O=1.5)


@pytest.mark.parametrize(("field", "value"), [("derivative_scheme", "spline"), ("pi_error_measure", "mae"),
                                               ("pitch_in_C2", "yes"), ("delta_O", "0.17")])
def test_bad_choice_or_type_is_named(field, value):
    with pytest.raises(McatuneError, match=field):
        get_profile().with_overrides(**{field: value})


def test_assumptions_name_the_non_thesis_values_in_force():
    text = " | ".join(get_profile("zyro-AT2").assumptions)
    assert "11 (deg/s)" in text and "0.2 rad/s^2" in text          # Tab. 5.9 misprint
    assert "delta_S = 0.1 rad/s" in text
    assert "J_sc" in text and "k_Jsc = 0.1" in text
    assert "a_max = 14" in text and "omega_max = 1" in text
    assert "k_S_min = k_S_max = 0.4" in text                       # knife-edge C4* note
    assert "k_S_min = k_S_max" not in " | ".join(get_profile("default").assumptions)
