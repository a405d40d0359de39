"""Fixed-k cells judge C4* on k_S1 = k_S/k in [0.9, 1]; plant geometry is never searched."""

from __future__ import annotations

import pytest

import criteria
from criteria.profile import CriteriaProfileError
from mcas.pipeline import simulate_ride
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track
from studies.table import best_mf_table
from tuner.cost import (
    FIXED_K_SCALE_CRITERION,
    PLANT_GEOMETRY_PARAMS,
    TuningProblem,
    TuningProblemError,
    evaluate,
    problem_context,
)
from tuner.presets import load_tuning_preset, tuning_preset_names
from tuner.space import Param, SearchSpace


def _ride(k: float):
    spec = get_mca("CLRN")
    return simulate_ride(spec, spec.preset("default"), get_track("s-curve"), k)


def test_k_S1_criterion_refuses_an_amplified_ride_that_k_S_accepts():
    # the same ride passes k_S in [0.36, 1] and fails a k_S1 range that excludes its k_S1
    motion = _ride(0.4)
    q = criteria.evaluate(motion).quantities
    assert 0.36 <= q.k_S <= 1.0 and q.k_S1 > 0.5
    on_k_S1 = criteria.get_profile().with_overrides(scale_criterion="k_S1", k_S1_min=0.4, k_S1_max=0.5)
    rep = criteria.evaluate(motion, on_k_S1)
    assert rep.index.bits["C4"]["k_S"] == 0 and rep.G[2] == 0
    assert rep.margins["C4"]["k_S"] > 0 and rep.penalties.J_sc > 0
    assert any("judge k_S1" in a for a in rep.assumptions)


def test_bad_scale_criterion_is_named():
    with pytest.raises(CriteriaProfileError, match="scale_criterion"):
        criteria.get_profile().with_overrides(scale_criterion="k")


def test_fixed_k_problem_judges_k_S1_and_scale_free_keeps_k_S():
    space = SearchSpace((Param("hp_omega_n", 0.5, 2.0),))
    fixed = TuningProblem(mca="CLRN", space=space, scale=0.7)
    assert fixed.scale_criterion == FIXED_K_SCALE_CRITERION == "k_S1"
    assert problem_context(fixed).profile.scale_bounds() == ("k_S1", 0.9, 1.0)
    free = TuningProblem(mca="CLRN", space=SearchSpace((*space.params, Param("k", 0.4, 1.0))), scale=None)
    assert free.scale_criterion == "k_S"
    assert problem_context(free).profile.scale_bounds() == ("k_S", 0.36, 1.0)
    ev = evaluate(fixed, {"hp_omega_n": 1.0})
    assert ev.ok and ev.k_S1 == pytest.approx(ev.k_S / 0.7)


def test_every_preset_search_space_is_free_of_plant_geometry():
    for mca in mca_names():
        for name in tuning_preset_names(mca):
            preset = load_tuning_preset(mca, name)
            assert not PLANT_GEOMETRY_PARAMS & set(preset.space.names), (mca, name)
    assert "r_Sz" in PLANT_GEOMETRY_PARAMS


def test_a_search_space_with_plant_geometry_is_refused():
    with pytest.raises(TuningProblemError, match="space.r_Sz"):
        TuningProblem(mca="OpT", space=SearchSpace((Param("r_Sz", 0.0, 1.0),)), scale=0.4)


class _Store:
    def __init__(self, rows):
        self.rows = rows

    def list_studies(self, sweep_id=None, config=True):
        return self.rows


def test_table_cell_reports_k_S1():
    row = {"id": "a", "mca": "CLRN", "scale": 0.5, "track": "s-curve", "best_MF": 14, "best_k_S": 0.47,
           "best_cost": 1.0, "status": "done", "n_trials": 10, "budget": 10}
    cell = best_mf_table(_Store([row]))["cells"]["CLRN"]["0.50"]
    assert cell["k_S1"] == pytest.approx(0.94) and cell["k_S"] == 0.47


def test_tune_json_reports_k_S1_beside_k_S(tmp_path, capsys):
    import json

    from service.cli import main

    db = f"sqlite:///{tmp_path / 's.db'}"
    assert main(["tune", "--mca", "clrn", "--scale", "0.5", "--budget", "3", "--seed", "1", "--json",
                 "--db", db]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["best"]["k_S1"] == pytest.approx(out["best"]["k_S"] / 0.5)
    assert any("judges C4* and J_sc on k_S1" in a for a in out["assumptions"])
