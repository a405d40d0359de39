"""Every shipped preset file: no plant geometry, named readings of printed values where taken."""

from __future__ import annotations

from importlib import resources

import pytest
import yaml

from mcas.algorithms import base
from mcas.algorithms.opt import R_SZ
from mcas.errors import FieldError
from mcas.plant.profile import load_plant_profile
from mcas.registry import get_mca, mca_names


def _preset_files() -> dict[str, dict]:
    """Every YAML preset file of the package: data/presets/*.yaml and the ride-set defaults."""
    data = resources.files("mcas.algorithms").joinpath("data")
    files = {f"presets/{p.name}": p for p in data.joinpath("presets").iterdir() if p.name.endswith(".yaml")}
    files[base.RIDE_SET_PRESETS] = resources.files("mcas.algorithms").joinpath(base.RIDE_SET_PRESETS)
    return {name: yaml.safe_load(p.read_text()) or {} for name, p in files.items()}


def test_every_mca_has_a_preset_file_and_the_list_is_complete():
    files = _preset_files()
    assert {f"presets/{m.lower()}.yaml" for m in mca_names()} <= set(files)
    assert base.RIDE_SET_PRESETS in files


def test_no_preset_file_carries_a_plant_geometry_value():
    assert base.PLANT_GEOMETRY_PARAMS == {"r_Sz"}
    for name, entries in _preset_files().items():
        for preset, entry in entries.items():
            params = set((entry or {}).get("params") or {})
            assert not params & base.PLANT_GEOMETRY_PARAMS, (name, preset)


@pytest.mark.parametrize("mca", ["OpT", "OpTYM"])
def test_every_opt_preset_takes_r_Sz_from_the_plant(mca):
    a_E = load_plant_profile().a_E
    assert R_SZ == a_E
    for name, params in get_mca(mca).presets().items():
        assert params.r_Sz == a_E, name


def test_a_preset_naming_plant_geometry_is_refused_with_its_field(monkeypatch, tmp_path):
    path = tmp_path / "ride_set_presets.yaml"
    path.write_text("opt:\n  params: {q1: 1.0, r_Sz: 0.5459}\n")
    monkeypatch.setattr(base, "RIDE_SET_PRESETS", str(path))
    with pytest.raises(FieldError, match=r"ride-set preset OpT/default\.r_Sz: plant geometry"):
        get_mca("OpT").presets()


def test_ops_rc_swap_is_a_named_preset_not_the_default():
    spec = get_mca("OpS")
    thesis, swap = spec.preset("thesis"), spec.preset("rc-swap")
    assert (swap.rc2, swap.rc3) == (thesis.rc3, thesis.rc2) == (0.0477, 0.00177)
    assert spec.preset("default") != swap
    assert any("rc-swap" in r and "v_Sy" in r for r in spec.preset_readings("rc-swap"))
    assert not spec.preset_readings("thesis")


def test_adrn_reading_says_zeta_2_is_outside_tab_b4():
    p = get_mca("ADRN").preset("thesis")
    omega_n = p.k_y2 ** 0.5
    assert p.k_y1 / (2 * omega_n) == pytest.approx(2.0)  # k_y1 = 2 zeta omega_n, k_y2 = omega_n^2
    (reading,) = get_mca("ADRN").preset_readings("thesis")
    assert "outside Tab. B.4" in reading and "negligible" in reading


@pytest.mark.parametrize("mca", mca_names())
def test_every_shipped_default_preset_is_drivable_at_k_0_4_and_0_6(mca):
    from mcas.pipeline import simulate_ride
    from mcas.tracks import get_track

    spec = get_mca(mca)
    for k in (0.4, 0.6):
        check = simulate_ride(spec, spec.preset("default"), get_track("s-curve"), k).robot
        assert check.feasible, (mca, k, check.first_violation())
        assert check.tightest()["fraction"] > 0 and check.reach.min() > 0


def test_no_tuning_preset_file_searches_or_fixes_plant_geometry():
    from tuner.cost import TuningProblem, TuningProblemError
    from tuner.space import Param, SearchSpace

    data = resources.files("tuner").joinpath("data/presets")
    files = [p for p in data.iterdir() if p.name.endswith(".yaml")]
    assert files
    for path in files:
        for name, entry in (yaml.safe_load(path.read_text()) or {}).items():
            named = set((entry or {}).get("space") or {}) | set((entry or {}).get("fixed") or {})
            assert not named & base.PLANT_GEOMETRY_PARAMS, (path.name, name)
    with pytest.raises(TuningProblemError, match=r"fixed\.r_Sz: plant geometry"):
        space = SearchSpace((Param("q1", 0.1, 1.0),))
        TuningProblem(mca="OpT", space=space, fixed={"r_Sz": 0.5459}, scale=0.4)
