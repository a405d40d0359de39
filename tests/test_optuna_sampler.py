"""tuner.optuna.MVMOSampler against Optuna's own third-party sampler tests, and tuner.minimize.

Optuna publishes its sampler contract as ``optuna.testing.pytest_samplers``: a third-party sampler
subclasses the test cases and provides a ``sampler`` fixture (a factory).  They run here against the
installed Optuna.  The rest: every distribution type, a changing search space, enqueue_trial,
reseeding, resume from storage, the project's MVMO trial for trial, 500 trials on an RDB storage
from 2 processes with failed and pruned trials, and ``tuner.minimize``.
"""

from __future__ import annotations

import logging
import math
import multiprocessing
import os
import statistics
import tempfile

import numpy as np
import optuna
import pytest
from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution
from optuna.testing.pytest_samplers import (
    BasicSamplerTestCase,
    RelativeSamplerTestCase,
    SingleOnlySamplerTestCase,
)
from optuna.trial import TrialState

import tuner
from mcas.errors import FieldError
from tuner.mvmo import MVMOSampler as ProjectMVMO
from tuner.optuna import STATE_KEY, MVMOSampler
from tuner.samplers import make_sampler, optimize
from tuner.space import Param, SearchSpace

optuna.logging.set_verbosity(optuna.logging.ERROR)  # failed trials log warnings


class TestOptunaContract(BasicSamplerTestCase, RelativeSamplerTestCase, SingleOnlySamplerTestCase):
    """Optuna's published sampler test cases (subclass + ``sampler`` fixture, as Optuna's docs say)."""

    @pytest.fixture
    def sampler(self):
        return lambda: MVMOSampler(n_trials=100, seed=0)


def sphere(trial: optuna.Trial) -> float:
    return sum((trial.suggest_float(f"x{i}", -5.0, 5.0) - 1.0) ** 2 for i in range(4))


# ------------------------------------------------------------------ distributions
def test_every_distribution_type_is_sampled_by_mvmo_and_stays_valid():
    def objective(trial: optuna.Trial) -> float:
        a = trial.suggest_float("a", -2.0, 2.0)
        b = trial.suggest_float("b", 1e-4, 1.0, log=True)
        c = trial.suggest_float("c", -1.0, 1.0, step=0.25)
        d = trial.suggest_int("d", -3, 7)
        e = trial.suggest_int("e", 0, 10, step=2)
        f = trial.suggest_int("f", 1, 1000, log=True)
        g = trial.suggest_categorical("g", ["red", "green", "blue"])
        return (a - 0.5) ** 2 + math.log10(b) ** 2 + (c - 0.25) ** 2 + (d - 2) ** 2 + (e - 6) ** 2 / 4 + (
            math.log10(f) - 2) ** 2 + (g != "green")

    study = optuna.create_study(sampler=MVMOSampler(n_trials=150, seed=3))
    study.optimize(objective, n_trials=150)
    later = study.trials[1:]
    assert all(STATE_KEY in t.system_attrs for t in later)  # every trial after the first is MVMO's
    for t in study.trials:
        p = t.params
        assert -2 <= p["a"] <= 2 and 1e-4 <= p["b"] <= 1 and -1 <= p["c"] <= 1
        assert (p["c"] + 1) / 0.25 == pytest.approx(round((p["c"] + 1) / 0.25), abs=1e-9)
        assert isinstance(p["d"], int) and -3 <= p["d"] <= 7
        assert isinstance(p["e"], int) and p["e"] % 2 == 0 and 0 <= p["e"] <= 10
        assert isinstance(p["f"], int) and 1 <= p["f"] <= 1000
        assert p["g"] in ("red", "green", "blue")
    seen = {name: {t.params[name] for t in later} for name in "cdefg"}
    assert seen["g"] == {"red", "green", "blue"} and len(seen["e"]) >= 4 and len(seen["c"]) >= 5
    best = study.best_params  # optimum: a=.5 b=1 c=.25 d=2 e=6 f=100 g=green (value 0)
    assert study.best_value < 0.5 and best["g"] == "green" and best["d"] == 2


def test_stepped_and_categorical_axes_map_to_indices():
    from tuner.optuna import _Axes

    axes = _Axes.of({"c": FloatDistribution(-1.0, 1.0, step=0.5),
                     "g": CategoricalDistribution(["x", "y", "z"]), "i": IntDistribution(0, 10, step=5)})
    bounds = [(p.low, p.high, p.integer) for p in axes.space.params]
    assert bounds == [(0, 4, True), (0, 2, True), (0, 2, True)]
    unit, values = axes.decode([0.74, 0.5, 1.0])  # index round(0.74*4) = 3, round(0.5*2) = 1, 2
    assert values == {"c": 0.5, "g": "y", "i": 10} and unit == (0.75, 0.5, 1.0)
    assert axes.encode(values) == [0.75, 0.5, 1.0]
    assert axes.encode({"c": 0.5, "g": "w", "i": 10}) is None  # not a choice: not in this space


# ------------------------------------------------------------------ dynamic space, enqueue, seeds
def test_changing_search_space_restarts_on_the_new_axes_with_a_warning(caplog):
    study = optuna.create_study(sampler=MVMOSampler(n_trials=60, seed=1))
    study.optimize(lambda t: t.suggest_float("x", -1, 1) ** 2 + t.suggest_float("y", -1, 1) ** 2, n_trials=20)
    with caplog.at_level(logging.WARNING, logger="optuna"):
        study.optimize(lambda t: t.suggest_float("x", -1, 1) ** 2 + (t.suggest_int("z", 0, 9) - 4) ** 2,
                       n_trials=20)
    warned = [r for r in caplog.records if "sampled independently" in r.getMessage()]
    assert warned and "`z` in Trial#20" in warned[0].getMessage()  # z is new: independent once
    spaces = [set(t.params) for t in study.trials[21:]]
    assert all(STATE_KEY in t.system_attrs for t in study.trials[21:]) and spaces == [{"x", "z"}] * 19
    key = [study.trials[n].system_attrs[STATE_KEY]["space"] for n in (19, 39)]
    assert key[0] != key[1]


def test_enqueued_trial_is_evaluated_as_given_and_enters_the_archive():
    study = optuna.create_study(sampler=MVMOSampler(n_trials=40, seed=2))
    study.enqueue_trial({f"x{i}": 1.0 for i in range(4)})  # the optimum
    study.optimize(sphere, n_trials=40)
    first = study.trials[0]
    assert first.params == {f"x{i}": 1.0 for i in range(4)} and STATE_KEY not in first.system_attrs
    assert study.best_trial.number == 0
    # MVMO's offspring are mutations of the archive best: later trials copy most coordinates from it
    copies = [sum(v == 1.0 for v in t.params.values()) for t in study.trials[1:]]
    assert statistics.median(copies) >= 1


def params_of(seed: int, n: int = 30, reseed: bool = False) -> list[dict]:
    sampler = MVMOSampler(n_trials=n, seed=seed)
    if reseed:
        sampler.reseed_rng()
    study = optuna.create_study(sampler=sampler)
    study.optimize(sphere, n_trials=n)
    return [t.params for t in study.trials]


def test_same_seed_same_trials_and_reseed_changes_them():
    a, b = params_of(7), params_of(7)
    assert a == b
    assert params_of(8)[1:] != a[1:]
    assert params_of(7, reseed=True)[1:] != a[1:]


def test_trial_for_trial_the_projects_mvmo_with_batches_of_one():
    names = [f"x{i}" for i in range(4)]
    space = SearchSpace(tuple(Param(n, -5.0, 5.0) for n in names))
    start = {n: 3.0 for n in names}
    project = ProjectMVMO(space, 120, seed=11, start=start)
    run = optimize(lambda p: sum((v - 1.0) ** 2 for v in p.values()), space, project)
    study = optuna.create_study(sampler=MVMOSampler(n_trials=120, seed=11))
    study.enqueue_trial(start)
    study.optimize(sphere, n_trials=120)
    assert [t.params for t in study.trials] == [dict(t.params) for t in run.trials]
    assert study.best_value == run.best.cost


# ------------------------------------------------------------------ storage: resume, parallel
def test_resume_from_storage_rebuilds_the_archive_and_continues_the_d_chain(tmp_path):
    url = f"sqlite:///{tmp_path / 'resume.db'}"
    study = optuna.create_study(study_name="s", storage=url, sampler=MVMOSampler(n_trials=80, seed=5))
    study.optimize(sphere, n_trials=40)
    last = study.trials[-1].system_attrs[STATE_KEY]
    resumed_sampler = MVMOSampler(n_trials=80, seed=5)
    resumed = optuna.load_study(study_name="s", storage=url, sampler=resumed_sampler)
    resumed.optimize(sphere, n_trials=1)
    particle = resumed_sampler._particle
    done = sorted(t.value for t in resumed.trials[:40] if t.state == TrialState.COMPLETE)
    assert particle.archive.cost.tolist() == done[:25]  # the archive: the 25 best complete trials
    first = resumed.trials[40].system_attrs[STATE_KEY]
    # the d-factors continue from trial 39's (only the mutated variables change)
    assert sum(a != b for a, b in zip(first["d"], last["d"], strict=True)) <= 4
    resumed.optimize(sphere, n_trials=39)
    assert len(resumed.trials) == 80 and resumed.best_value < study.trials[0].value
    # an uninterrupted run of the same seed: same schedule, its own stream after trial 39
    whole = optuna.create_study(sampler=MVMOSampler(n_trials=80, seed=5))
    whole.optimize(sphere, n_trials=80)
    assert [t.params for t in whole.trials[:40]] == [t.params for t in resumed.trials[:40]]
    assert whole.trials[40].params != resumed.trials[40].params


def clrn_problem():
    from studies.config import Study

    return Study.submit(dict(mca="CLRN", budget=500, preset="default", scale=0.5, track="s-curve")).problem()


INFEASIBLE_PENALTY = 1e6
BUDGET = 500


def clrn_objective(problem):
    from tuner.cost import evaluate

    def objective(trial: optuna.Trial) -> float:
        params = {p.name: trial.suggest_float(p.name, p.low, p.high, log=p.log) for p in problem.space.params}
        if trial.number % 41 == 17:
            raise RuntimeError("injected failure")
        ev = evaluate(problem, params)
        if trial.number % 37 == 23:
            trial.report(ev.cost, 0)
            raise optuna.TrialPruned()
        if ev.status == "failed":
            raise RuntimeError(ev.error)
        return ev.cost if ev.feasible else ev.cost + INFEASIBLE_PENALTY

    return objective


def _worker(url: str, seed: int) -> None:
    optuna.logging.set_verbosity(optuna.logging.ERROR)  # failed trials log warnings
    study = optuna.load_study(study_name="clrn", storage=url,
                              sampler=MVMOSampler(n_trials=BUDGET, seed=seed))
    study.optimize(clrn_objective(clrn_problem()), n_trials=(BUDGET - 1) // 2 + seed, catch=(RuntimeError,))


@pytest.fixture
def rdb_url(db_url):
    """conftest's SQLite / PostgreSQL URL; the SQLite file on tmpfs when there is one (Optuna commits
    every parameter: on the shared box's disk 500 trials take minutes of fsync)."""
    if not db_url.startswith("sqlite") or not os.path.isdir("/dev/shm"):
        yield db_url
        return
    with tempfile.TemporaryDirectory(dir="/dev/shm") as tmp:
        yield f"sqlite:///{tmp}/optuna.db"


@pytest.fixture(scope="module")
def project_spread() -> list[float]:
    """Best costs of the project's tune on the CLRN problem, seeds 0-3, batches of 2, start point first."""
    from tuner.backends import SequentialBackend
    from tuner.cost import preset_start_point
    from tuner.tuning import tune

    problem = clrn_problem()
    out = []
    for seed in range(4):
        smp = make_sampler("mvmo", problem.space, BUDGET, seed)
        smp.enqueue(preset_start_point(problem))
        out.append(tune(problem, smp, backend=SequentialBackend(), batch_size=2).best_cost)
    return out


def test_500_trials_two_processes_on_rdb_storage_reach_the_projects_tune(rdb_url, project_spread):
    from tuner.cost import preset_start_point

    db_url = rdb_url
    problem = clrn_problem()
    start = preset_start_point(problem)
    study = optuna.create_study(study_name="clrn", storage=db_url, sampler=MVMOSampler(n_trials=BUDGET))
    study.enqueue_trial(start)  # evaluated here: two processes may pop one waiting trial on SQLite
    study.optimize(clrn_objective(problem), n_trials=1)
    ctx = multiprocessing.get_context("fork")
    procs = [ctx.Process(target=_worker, args=(db_url, seed)) for seed in (0, 1)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=300)
    assert [p.exitcode for p in procs] == [0, 0]
    trials = optuna.load_study(study_name="clrn", storage=db_url).trials
    states = [t.state for t in trials]
    assert len(trials) == BUDGET
    assert states.count(TrialState.FAIL) >= 10 and states.count(TrialState.PRUNED) >= 10
    mvmo = [t for t in trials if STATE_KEY in t.system_attrs]
    assert len(mvmo) == BUDGET - 1  # every trial but the enqueued start point was MVMO's
    best = min(t.value for t in trials if t.state == TrialState.COMPLETE)
    # a fresh process joining the study rebuilds the same archive: the 25 best complete trials
    joined = MVMOSampler(n_trials=BUDGET, seed=9)
    late = optuna.load_study(study_name="clrn", storage=db_url, sampler=joined)
    late.optimize(clrn_objective(problem), n_trials=1, catch=(RuntimeError,))
    done = sorted(t.value for t in trials if t.state == TrialState.COMPLETE)
    assert joined._particle.archive.cost.tolist() == done[:25]
    # the project's own tune, same problem, budget, start point and 2 workers (batches of 2): costs are
    # heavy-tailed (its seeds span 6e-10 ... 4e-5 here), one parallel run is one draw: within a decade
    # of the worst of 4 seeds (a random search reaches 3e-4 ... 1.4e-3, the start point 1.4e-3)
    assert best <= 10 * max(project_spread), (best, project_spread)
    assert best < trials[0].value / 10


def test_readme_example_runs():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme.split("### MVMO in an Optuna study, or on a plain function", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["study"].best_value < 0.1 and scope["res"].fun < 0.1


# ------------------------------------------------------------------ bad input
def test_bad_construction_names_the_field():
    with pytest.raises(FieldError, match="n_trials"):
        MVMOSampler(n_trials=0)
    with pytest.raises(FieldError, match="seed"):
        MVMOSampler(n_trials=10, seed=-1)
    with pytest.raises(FieldError, match=r"settings.restart_patience: must be 0.0 .* got 0.1"):
        MVMOSampler(n_trials=10, restart_patience=0.1)


# ------------------------------------------------------------------ tuner.minimize
def shifted(x: np.ndarray) -> float:
    return float(np.sum((x - np.array([1.0, -2.0, 0.5])) ** 2))


@pytest.mark.parametrize("sampler", ["mvmo", "mvmo-sh", "de"])
def test_minimize_returns_the_projects_sampler_best_point(sampler):
    bounds = [(-5.0, 5.0)] * 3
    res = tuner.minimize(shifted, bounds, budget=200, seed=4, sampler=sampler)
    space = SearchSpace(tuple(Param(f"x{i}", -5.0, 5.0) for i in range(3)))
    ref = optimize(lambda p: shifted(np.array(list(p.values()))), space, make_sampler(sampler, space, 200, 4))
    assert isinstance(res, __import__("scipy").optimize.OptimizeResult)
    assert res.x.tolist() == list(ref.best.params.values()) and res.fun == ref.best.cost
    assert res.success and res.status == 0 and res.nfev == 200 and "200 evaluations" in res.message
    assert res.fun < 0.5


def test_minimize_vectorized_batches_x0_and_failures():
    calls = []

    def fun(X: np.ndarray) -> np.ndarray:
        calls.append(X.shape)
        out = np.sum((X - 1.0) ** 2, axis=0)
        out[X[0] > 4.0] = np.nan  # a failed region
        return out

    res = tuner.minimize(fun, __import__("scipy").optimize.Bounds([-5, -5], [5, 5]), budget=100, seed=1,
                         x0=[1.0, 1.0], vectorized=True, batch_size=10)
    assert calls[0] == (2, 10) and len(calls) == 10 and res.nit == 10 and res.nfev == 100
    assert res.x.tolist() == [1.0, 1.0] and res.fun == 0.0
    nothing = tuner.minimize(lambda x: math.nan, [(0, 1)], budget=5, seed=0)
    assert not nothing.success and nothing.status == 1 and nothing.x is None


def test_minimize_bad_input_names_the_field():
    with pytest.raises(FieldError, match="bounds.1"):
        tuner.minimize(shifted, [(0, 1), (2, 1)], budget=10)
    with pytest.raises(FieldError, match="x0"):
        tuner.minimize(shifted, [(0, 1)] * 3, budget=10, x0=[0.5])
    with pytest.raises(FieldError, match="fun"):
        tuner.minimize(lambda X: np.zeros(1), [(0, 1)], budget=4, vectorized=True, batch_size=2)
