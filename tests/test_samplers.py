"""Search space, sampler interface, factory, driver and the baselines (random, DE, TPE, CMA-ES)."""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest
from sampler_log import run_batches

from tuner.baselines import DESampler, OptunaSampler, RandomSampler
from tuner.sampler import Candidate, SamplerError, Trial, best_trial
from tuner.samplers import SAMPLER_NAMES, evaluate, make_sampler, optimize, sampler_from_state
from tuner.space import Param, SearchSpace, SearchSpaceError

HAS_CMAES = importlib.util.find_spec("cmaes") is not None

SPACE = SearchSpace((Param("a", -5.0, 5.0), Param("w", 1e-3, 1e3, log=True), Param("n", 1, 20, integer=True)))


def bowl(p: dict) -> float:
    return (p["a"] - 1.0) ** 2 + (math.log10(p["w"]) - 1.0) ** 2 + 0.1 * (p["n"] - 7) ** 2


# ------------------------------------------------------------------ search space
def test_unit_mapping_linear_log_integer():
    x = SPACE.to_unit({"a": 0.0, "w": 1.0, "n": 20})
    np.testing.assert_allclose(x, [0.5, 0.5, 1.0])  # w=1 is the log-midpoint of [1e-3, 1e3]
    p = SPACE.from_unit([0.75, 0.25, 0.49])
    assert p["a"] == pytest.approx(2.5) and p["w"] == pytest.approx(10**-1.5)
    assert p["n"] == 10 and isinstance(p["n"], int)  # 1 + 0.49*19 = 10.31 -> 10
    np.testing.assert_allclose(SPACE.snap([0.75, 0.25, 0.49]), [0.75, 0.25, 9 / 19])
    assert SPACE.from_unit([0, 0, 0]) == {"a": -5.0, "w": 1e-3, "n": 1}


def test_space_validation_names_the_parameter():
    with pytest.raises(SearchSpaceError, match="'k'.*low"):
        Param("k", 2.0, 1.0)
    with pytest.raises(SearchSpaceError, match="'g'.*log scale needs low > 0"):
        Param("g", 0.0, 1.0, log=True)
    with pytest.raises(SearchSpaceError, match="'a'.*duplicate"):
        SearchSpace((Param("a", 0, 1), Param("a", 0, 2)))
    with pytest.raises(SearchSpaceError, match="'w'.*outside"):
        SPACE.to_unit({"a": 0.0, "w": 5e3, "n": 3})
    with pytest.raises(SearchSpaceError, match="'n'.*missing"):
        SPACE.to_unit({"a": 0.0, "w": 1.0})
    with pytest.raises(SearchSpaceError, match="'zz'.*not in the search space"):
        SPACE.to_unit({"a": 0.0, "w": 1.0, "n": 2, "zz": 1})
    with pytest.raises(SearchSpaceError, match="'w'.*x\\[1\\]"):
        SPACE.from_unit([0.5, 1.5, 0.5])
    for bad in ([0.5, math.nan, 0.5], np.array([0.5, 0.5, math.inf]), [0.5, 0.5, -math.inf]):
        with pytest.raises(SearchSpaceError, match="unit coordinate x\\["):
            SPACE.unit_point(bad)  # the samplers' fast path rejects NaN / inf too
    with pytest.raises(SearchSpaceError, match="shape"):
        SPACE.unit_point([[0.5, 0.5, 0.5]])
    with pytest.raises(SearchSpaceError, match="shape"):
        SPACE.unit_point(np.full((3, 1), 0.5))  # a column vector is not silently flattened
    assert SPACE.unit_point([0.5, 1.0 + 1e-12, 0.49])[0][1] == 1.0  # round-off clipped
    with pytest.raises(SearchSpaceError, match="params\\[1\\].*unknown keys"):
        SearchSpace.from_dict({"params": [{"name": "a", "low": 0, "high": 1}, {"name": "b", "low": 0,
                                                                                "high": 1, "scale": 2}]})


def test_space_dict_round_trip():
    assert SearchSpace.from_dict(json.loads(json.dumps(SPACE.to_dict()))) == SPACE


# ------------------------------------------------------------------ interface
def test_trial_ranking_and_best():
    c = Candidate(0, {"a": 0.0}, (0.5,))
    t_feas = c.result(9.0)
    t_infeas = Candidate(1, {"a": 0.0}, (0.5,)).result(1.0, feasible=False)
    t_fail = Candidate(2, {"a": 0.0}, (0.5,)).failed("boom")
    assert best_trial([t_fail, t_infeas, t_feas]) is t_feas
    assert best_trial([t_fail, t_infeas]) is t_infeas
    assert t_fail.rank == (2, math.inf) and not t_fail.ok
    with pytest.raises(SamplerError, match="status"):
        Trial(3, (0.5,), {}, 1.0, True, "weird")


def test_evaluate_turns_exceptions_and_nan_into_failed_trials():
    c = Candidate(0, {"a": 1.0}, (0.6,))
    assert evaluate(lambda p: 1 / 0, c).error.startswith("ZeroDivisionError")
    assert "non-finite" in evaluate(lambda p: math.nan, c).error
    t = evaluate(lambda p: (2.0, False), c)
    assert t.ok and not t.feasible and t.cost == 2.0


def test_make_sampler_unknown_name_lists_valid_ones():
    with pytest.raises(SamplerError,
                       match="valid names: mvmo, mvmo-classic, mvmo-sh, random, de, tpe, cmaes"):
        make_sampler("pso", SPACE, 10, 0)
    with pytest.raises(SamplerError, match="bad option"):
        make_sampler("random", SPACE, 10, 0, archive_size=3)
    with pytest.raises(SamplerError, match="budget"):
        make_sampler("mvmo", SPACE, 0, 0)


def test_random_sampler_exact_state_and_log_uniform():
    s = RandomSampler(SPACE, 3000, seed=1)
    first = run_batches(s, bowl, 3, 10)
    restored = sampler_from_state(json.loads(json.dumps(s.state_dict())))
    assert run_batches(s, bowl, 3, 10) == run_batches(restored, bowl, 3, 10)
    w = np.array([p[1][1] for p in (x[2] for x in first + run_batches(s, bowl, 200, 10))])
    assert abs(np.median(np.log10(w))) < 0.3  # log-uniform on [1e-3, 1e3]: median log10 w ≈ 0


AVAILABLE = [n for n in SAMPLER_NAMES if n != "cmaes" or HAS_CMAES]


@pytest.mark.parametrize("name", AVAILABLE)
def test_every_sampler_runs_and_improves_on_its_first_batch(name):
    sampler = make_sampler(name, SPACE, 300, seed=3)
    result = optimize(bowl, SPACE, sampler, batch_size=10)
    assert len(result.trials) == 300 and sampler.is_finished and sampler.ask(5) == []
    assert [t.number for t in result.trials] == list(range(300))
    first = min(t.cost for t in result.trials[:10])
    assert result.best.cost < 0.5 * first
    assert all(isinstance(t.params["n"], int) and 1e-3 <= t.params["w"] <= 1e3 for t in result.trials)
    assert result.assumptions and all(isinstance(a, str) for a in result.assumptions)


@pytest.mark.parametrize("name", AVAILABLE)
def test_every_sampler_resumes_identically_from_json(name):
    s1 = make_sampler(name, SPACE, 200, seed=5)
    run_batches(s1, bowl, 4, 7)
    s2 = sampler_from_state(json.loads(json.dumps(s1.state_dict())))
    assert run_batches(s1, bowl, 4, 7) == run_batches(s2, bowl, 4, 7)


@pytest.mark.parametrize("name", AVAILABLE)
def test_failed_trials_do_not_break_any_sampler(name):
    def f(p):
        if p["a"] > 2.0 or p["n"] % 4 == 0:
            raise RuntimeError("unstable")
        return bowl(p)

    result = optimize(f, SPACE, make_sampler(name, SPACE, 120, seed=2), 8)
    assert len(result.trials) == 120 and result.best.ok
    assert any(t.status == "failed" for t in result.trials)


def test_de_hands_out_whole_generations_and_waits_for_results():
    s = DESampler(SPACE, 500, seed=0, popsize=5)  # 15 members per generation
    a = s.ask(10)
    b = s.ask(10)
    assert [len(a), len(b)] == [10, 5] and s.ask(3) == []  # generation incomplete: wait
    s.tell([c.result(bowl(c.params)) for c in a + b])
    assert [c.number for c in s.ask(3)] == [15, 16, 17]


def test_optuna_proposes_its_own_params_and_rejects_bad_kind():
    s = OptunaSampler(SPACE, 20, seed=0, kind="tpe")
    s.enqueue({"a": 1.0, "w": 10.0, "n": 7})
    c = s.ask(2)
    assert c[0].params == {"a": 1.0, "w": 10.0, "n": 7}
    with pytest.raises(SamplerError, match="kind"):
        OptunaSampler(SPACE, 20, seed=0, kind="nsga")


@pytest.mark.skipif(HAS_CMAES, reason="the 'cmaes' package is installed")
def test_cmaes_without_package_is_a_clear_error():
    with pytest.raises(ModuleNotFoundError, match="cmaes"):
        make_sampler("cmaes", SPACE, 20, 0)


@pytest.mark.parametrize("option, needle", [
    ({"mutation": 2.5}, "mutation"), ({"mutation": (1.0, 0.5)}, "mutation"),
    ({"mutation": float("nan")}, "mutation"), ({"recombination": 1.5}, "recombination"),
    ({"strategy": "best9bin"}, "strategy"), ({"popsize": 0}, "popsize"),
])
def test_de_rejects_bad_controls_naming_them(option, needle):
    space = SearchSpace((Param("a", 0.0, 1.0), Param("b", 0.0, 1.0)))
    with pytest.raises(SamplerError, match=f"^{needle}: ") as err:
        make_sampler("de", space, 50, 0, **option)
    assert err.value.field == needle  # the setting, as data


def test_changed_settings_are_named_in_the_assumptions():
    space = SearchSpace((Param("a", 0.0, 1.0), Param("b", 0.0, 1.0)))
    classic = make_sampler("mvmo-classic", space, 50, 0).assumptions
    assert not any("settings changed" in a or "default variant" in a for a in classic)
    default = make_sampler("mvmo", space, 50, 0).assumptions
    assert any("'mvmo-classic' is SPEC §6's MVMO" in a for a in default)
    assert "archive_size=25" in default[-1] and default[-1].startswith("mvmo: settings changed")
    line = make_sampler("mvmo-sh", space, 50, 0, fs_fin=10.0, n_particles=3).assumptions[-1]
    assert line == "mvmo-sh: settings changed from the SPEC §6 defaults: fs_fin=10.0, n_particles=3"
    de = make_sampler("de", space, 50, 0, popsize=4, strategy="rand1bin").assumptions[0]
    assert "rand1bin, popsize 4*D" in de


def test_one_default_sampler_for_cli_api_dashboard_and_tune():
    import inspect

    from service.api.models import build_models
    from service.api.settings import ApiSettings
    from service.dashboard.routes import meta
    from service.dashboard.settings import DashboardSettings
    from studies.config import Study
    from tuner.samplers import DEFAULT_SAMPLER
    from tuner.tuning import tune

    assert DEFAULT_SAMPLER == "mvmo" and "mvmo-classic" in SAMPLER_NAMES
    assert Study(mca="CLRN", budget=10).sampler == DEFAULT_SAMPLER
    assert build_models(ApiSettings()).StudyRequest.model_fields["sampler"].default == DEFAULT_SAMPLER
    assert inspect.signature(tune).parameters["sampler"].default == DEFAULT_SAMPLER
    assert meta(DashboardSettings())["default_sampler"] == DEFAULT_SAMPLER


def test_classic_mvmo_is_spec_defaults_and_default_mvmo_is_the_reference_variant():
    from tuner.mvmo import DEFAULT_SETTINGS
    from tuner.mvmo_core import MVMOSettings

    space = SearchSpace(tuple(Param(f"x{i}", 0.0, 1.0) for i in range(6)))
    classic, default = make_sampler("mvmo-classic", space, 60, 1), make_sampler("mvmo", space, 60, 1)
    assert classic.settings == MVMOSettings() and default.settings == DEFAULT_SETTINGS
    assert default.settings.archive_size == 25 and default.settings.m_range(6) == (1, 3)
    assert make_sampler("mvmo", space, 60, 1, archive_size=7).settings.fs_ini == 0.5  # overrides the variant
    restored = sampler_from_state(json.loads(json.dumps(classic.state_dict())))
    assert restored.name == "mvmo-classic" and restored.settings == MVMOSettings()
