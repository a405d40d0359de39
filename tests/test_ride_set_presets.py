"""The shipped `default` presets re-tuned on a ride set: loaded over the dataclass defaults, old kept."""

from __future__ import annotations

import dataclasses
from importlib import resources

import pytest
import yaml

from mcas.algorithms import base
from mcas.errors import McatuneError
from mcas.registry import get_mca


def _shipped() -> dict:
    return yaml.safe_load(resources.files("mcas.algorithms").joinpath(base.RIDE_SET_PRESETS).read_text())


def test_every_retuned_default_overrides_the_dataclass_defaults_and_keeps_them_as_s_curve():
    shipped = _shipped()
    assert shipped, "no re-tuned presets shipped"
    for key, entry in shipped.items():
        spec = get_mca(key)
        presets = spec.presets()
        assert presets["s-curve"] == spec.params_type()
        new = presets["default"]
        assert new != presets["s-curve"]
        for name, value in entry["params"].items():
            assert getattr(new, name) == pytest.approx(value), (key, name)
        assert {"thesis"} <= set(presets)  # the thesis presets stay as they are


def test_an_mca_without_a_retuned_preset_keeps_its_default(monkeypatch, tmp_path):
    path = tmp_path / "ride_set_presets.yaml"
    path.write_text("clrn:\n  params: {hp_zeta: 0.9}\n")
    monkeypatch.setattr(base, "RIDE_SET_PRESETS", str(path))
    clrn, zyro = get_mca("CLRN"), get_mca("ZyRo")
    assert clrn.preset("default") == dataclasses.replace(clrn.params_type(), hp_zeta=0.9)
    assert zyro.preset("default") == zyro.params_type() and "s-curve" not in zyro.presets()
    path.write_text("clrn:\n  params: {hp_zeta: -1.0}\n")
    with pytest.raises(McatuneError, match="ride-set preset CLRN/default"):
        clrn.presets()
