"""MVMO-SH's optional local search: replayed L-BFGS-B in ask/tell form, exact resume, budget, failures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tuner.local_search import LocalSearch, gradient_points
from tuner.mvmo_core import MVMOSettingsError
from tuner.mvmo_sh import MVMOSHSampler
from tuner.samplers import optimize, sampler_from_state
from tuner.space import Param, SearchSpace

CENTRE = np.array([0.3, 0.71, 0.55, 0.2, 0.9])


def quadratic(x) -> float:  # weighted, minimum 0 at CENTRE
    return float(np.sum((np.asarray(x) - CENTRE) ** 2 * np.arange(1, 6)))


def drive(search: LocalSearch, f, first: int = 0) -> tuple[LocalSearch, int]:
    """Ask/tell the search alone until it finishes; returns (search, evaluations)."""
    n = first
    while True:
        search, points, finished = search.propose()
        if finished:
            return search, n - first
        assert points, "a lone search is never waiting"
        for p in points:
            search = search.issue(n, p).record(n, f(p), True, True)
            n += 1


def test_gradient_points_step_forward_and_back_at_the_upper_bound():
    pts = gradient_points((0.2, 1.0), 0.01)
    assert pts == [(0.2, 1.0), (0.2 + 0.01, 1.0), (0.2, 1.0 - 0.01)]


def test_converges_on_a_weighted_quadratic():
    search, n = drive(LocalSearch.start([0.5] * 5, 400, 1e-7), quadratic)
    point, cost, feasible = search.best()
    assert cost < 1e-9 and feasible  # measured 5e-12
    assert np.allclose(point, CENTRE, atol=1e-5)
    assert n < 100 and n % 6 == 0  # whole gradients: value + 5 neighbours each


def test_evaluation_cap_is_never_exceeded():
    search, n = drive(LocalSearch.start([0.5] * 5, 20, 1e-7), quadratic)
    assert n <= 20 and search.spent == n
    assert search.best()[1] < quadratic([0.5] * 5)


def test_json_round_trip_mid_search_gives_identical_proposals():
    search = LocalSearch.start([0.5] * 5, 400, 1e-7)
    for n in range(3 * 6):  # three gradients in
        search, points, _ = search.propose()
        search = search.issue(n, points[0]).record(n, quadratic(points[0]), True, True)
    search, _, _ = search.propose()  # one point queued
    search = search.issue(99, search.queued[0])
    restored = LocalSearch.from_dict(json.loads(json.dumps(search.to_dict())))
    assert restored == search and restored.propose() == search.propose()
    assert restored.propose()[1] == list(search.queued)  # from the queue, no replay


def test_waits_on_pending_points_and_stops_on_a_failure():
    search = LocalSearch.start([0.5, 0.5], 50, 1e-7)
    search, points, finished = search.propose()
    assert len(points) == 3 and not finished
    for n, p in enumerate(points):
        search = search.issue(n, p)
    assert search.queued == () and search.propose()[1:] == ([], False)  # all in flight: waiting
    search = search.record(0, float("nan"), True, True)  # the centre failed
    search = search.record(1, 1.0, True, True).record(2, 2.0, True, True)
    assert search.propose()[1:] == ([], True)
    assert search.best() == (points[1], 1.0, True)


def box(dim: int) -> SearchSpace:
    return SearchSpace(tuple(Param(f"x{i}", -100.0, 100.0) for i in range(dim)))


SHIFT = np.linspace(-50.0, 60.0, 10)


def sphere(p: dict) -> float:
    x = np.array(list(p.values()))
    return float(np.sum((x - SHIFT[: x.size]) ** 2))


@pytest.mark.parametrize("batch", [1, 4])
def test_mvmo_sh_with_local_search_solves_the_sphere_at_50_d(batch):
    # measured (D = 10, 500 evaluations, seeds 0-4): off 250..1600, on ~1e-9
    space = box(10)
    off = optimize(sphere, space, MVMOSHSampler(space, 500, seed=0), batch)
    on = optimize(sphere, space, MVMOSHSampler(space, 500, seed=0, local_search_prob=0.05), batch)
    assert off.best.cost > 1.0 and on.best.cost < 1e-6
    assert len(on.trials) == 500


def test_local_search_off_draws_nothing_from_the_rng():
    space = box(4)
    a = optimize(sphere, space, MVMOSHSampler(space, 120, seed=3), 2)
    b = optimize(sphere, space, MVMOSHSampler(space, 120, seed=3, local_search_max=5), 2)
    assert [t.x for t in a.trials] == [t.x for t in b.trials]


def test_mvmo_sh_resumes_exactly_in_the_middle_of_a_local_search():
    space = box(5)
    s1 = MVMOSHSampler(space, 300, seed=4, local_search_prob=1.0, local_search_evals=120)
    for _ in range(8):
        cands = s1.ask(3)
        s1.tell([c.result(sphere(c.params)) for c in cands])
    assert s1.local is not None  # the search is running
    pending = s1.ask(4)  # serialise with candidates out
    s2 = sampler_from_state(json.loads(json.dumps(s1.state_dict())))
    for s in (s1, s2):
        s.tell([c.result(sphere(c.params)) for c in reversed(pending)])
    rest = [optimize(sphere, space, s, 3).trials for s in (s1, s2)]
    assert [(t.number, t.x, t.cost) for t in rest[0]] == [(t.number, t.x, t.cost) for t in rest[1]]
    assert s1.local_searches == s2.local_searches == 1


def test_local_search_settings_name_the_field():
    for field, bad in (("local_search_prob", 1.5), ("local_search_evals", 1), ("local_search_step", 0.0),
                       ("local_search_max", -1)):
        with pytest.raises(MVMOSettingsError, match=field):
            MVMOSHSampler(box(2), 10, 0, **{field: bad})


def test_local_search_keeps_integer_variables_on_their_grid():
    space = SearchSpace((Param("x0", -100.0, 100.0), Param("x1", -100.0, 100.0),
                         Param("n", 1, 9, integer=True)))

    def f(p: dict) -> float:
        return (p["x0"] - 3.0) ** 2 + (p["x1"] + 7.0) ** 2 + (p["n"] - 4) ** 2

    result = optimize(f, space, MVMOSHSampler(space, 200, seed=1, local_search_prob=1.0), 2)
    assert all(float(t.params["n"]).is_integer() for t in result.trials)
    assert result.best.cost < 1e-6  # the continuous part is polished, n found by the swarm
