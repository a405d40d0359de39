"""Ride sets: one parameter set scored ride by ride with the one cost, a named robust aggregate."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mcas.errors import McatuneError
from mcas.tracks import get_track, write_track_csv
from tuner.backends import ProcessPoolBackend, SequentialBackend
from tuner.cost import Evaluation, TuningProblemError, evaluate, failed_evaluation
from tuner.presets import load_tuning_preset
from tuner.ride_set import RideSet, RideSetBackend, aggregate, combine, evaluate_rides, tune_rides
from tuner.tuning import tune

RIDES = ("s-curve", "slalom", "corner")


@pytest.fixture(scope="module")
def problem():
    return load_tuning_preset("clrn", "default").problem(scale=0.5)


@pytest.fixture(scope="module")
def ride_set(problem):
    return RideSet.from_tracks(problem, RIDES, "worst")


def _ev(cost, MF, feasible=True, G=(1, 1, 1, 1), k_S=0.5):
    pen = {f"J_{k}": cost for k in ("P", "fsh", "omega", "omega_dot", "sc", "tr", "Wo")}
    return Evaluation(params={}, cost=cost, feasible=feasible, MF=MF, G=G, penalties=pen, k=0.5, k_S=k_S,
                      k_a=0.4, e_f_sh=0.1, status="ok", error=None, runtime_s=0.01)


def test_aggregates_worst_mean_quantile():
    assert aggregate([1.0, 5.0, 3.0], "worst") == 5.0
    assert aggregate([1.0, 5.0, 3.0], "mean") == 3.0
    assert aggregate([1.0, 2.0, 3.0, 4.0, 5.0], "q0.75") == 4.0
    assert aggregate([1.0, math.inf], "mean") == math.inf and aggregate([1.0, math.inf], "q0.9") == math.inf
    assert aggregate([1.0, 2.0, math.inf], "q0.25") == 1.5
    for bad in ("median", "q1.5", "q0", "qx", ""):
        with pytest.raises(TuningProblemError, match="aggregate"):
            aggregate([1.0], bad)


def test_combine_takes_the_worst_ride_for_mf_bits_and_feasibility():
    rides = [("a", _ev(10.0, 15, k_S=0.9)), ("b", _ev(30.0, 12, G=(1, 0, 1, 1), k_S=0.3)),
             ("c", _ev(20.0, 14, feasible=False, G=(0, 1, 1, 1)))]
    agg = combine({"x": 1.0}, rides, "mean")
    assert agg.cost == pytest.approx(20.0) and agg.MF == 12 and agg.G == (0, 0, 1, 1)
    assert agg.feasible is False and agg.k_S == 0.3  # the highest-cost ride's k_S
    assert agg.penalties["J_P"] == pytest.approx(20.0) and agg.params == {"x": 1.0}
    assert combine({}, rides, "mean", feasibility="mf").feasible is True  # G1 then acts through MF only
    with pytest.raises(TuningProblemError, match="feasibility"):
        RideSet(problem=load_tuning_preset("clrn", "default").problem(), rides=(("s-curve", None),),
                feasibility="some")
    failed = combine({}, [("a", _ev(1.0, 15)), ("b", failed_evaluation({}, "boom", 0.5))], "worst")
    assert failed.status == "failed" and "ride b: boom" in failed.error


def test_each_ride_is_scored_by_the_one_cost_function(problem, ride_set):
    params = {p.name: 0.5 * (p.low + p.high) for p in problem.space.params}
    scored = evaluate_rides(ride_set, [params], SequentialBackend())[0]
    for name, ev in scored.rides:
        direct = evaluate(dataclasses.replace(problem, track=name), params)
        assert ev.cost == direct.cost and ev.MF == direct.MF, name
    assert scored.aggregate.cost == max(ev.cost for _, ev in scored.rides)
    assert scored.aggregate.MF == min(ev.MF for _, ev in scored.rides)
    assert [r["track"] for r in scored.as_dict()["rides"]] == list(RIDES)


def test_process_pool_equals_sequential_for_rides_and_candidates(problem, ride_set):
    rng = np.random.default_rng(3)
    cands = [{p.name: float(rng.uniform(p.low, p.high)) for p in problem.space.params} for _ in range(3)]
    seq = evaluate_rides(ride_set, cands, SequentialBackend())
    with ProcessPoolBackend(2) as pool:
        par = evaluate_rides(ride_set, cands, pool)
    assert [r.aggregate.cost for r in seq] == [r.aggregate.cost for r in par]
    assert [[ev.MF for _, ev in r.rides] for r in seq] == [[ev.MF for _, ev in r.rides] for r in par]


def test_csv_ride_is_read_once_and_a_bad_set_names_the_field(problem, tmp_path):
    path = write_track_csv(get_track("slalom"), tmp_path / "mine.csv")
    rs = RideSet.from_tracks(problem, ["s-curve", str(path)])
    assert rs.rides[1][1] is not None and rs.problems[1].track_csv == rs.rides[1][1]
    path.unlink()  # the set keeps the snapshot: evaluating never opens the file again
    assert evaluate_rides(rs, [{}], SequentialBackend())[0].aggregate.ok
    with pytest.raises(TuningProblemError, match="tracks: 's-curve' is listed twice"):
        RideSet.from_tracks(problem, ["s-curve", "s-curve"])
    with pytest.raises(TuningProblemError, match="tracks"):
        RideSet.from_tracks(problem, [])
    with pytest.raises(McatuneError, match="^tracks.0: no such file nope.csv$"):
        RideSet.from_tracks(problem, ["nope.csv"])


def problem_default(problem):
    from mcas.registry import get_mca
    return get_mca(problem.mca).preset(problem.base_preset)


def test_several_scales_score_every_ride_at_each_k(problem):
    rs = RideSet.from_tracks(problem, ["s-curve", "corner"], "mean", scales=[0.4, 0.6])
    assert rs.names == ("s-curve@0.4", "corner@0.4", "s-curve@0.6", "corner@0.6")
    scored = evaluate_rides(rs, [{}], SequentialBackend())[0]
    assert [ev.k for _, ev in scored.rides] == [0.4, 0.4, 0.6, 0.6]
    assert scored.aggregate.cost == pytest.approx(np.mean([ev.cost for _, ev in scored.rides]))
    with pytest.raises(TuningProblemError, match="scales"):
        RideSet.from_tracks(problem, ["s-curve"], scales=[0.4, 0.4])


def test_tuning_a_ride_set_ranks_by_the_aggregate(problem, ride_set):
    out = tune_rides(ride_set, SequentialBackend(), sampler="random", budget=6, seed=1)
    start = out.result.trials[0].evaluation.params  # the base preset is the first candidate
    assert start == pytest.approx({p.name: min(max(float(getattr(problem_default(problem), p.name)), p.low),
                                               p.high) for p in problem.space.params})
    trials = out.result.trials
    assert len(trials) == 6 and all(t.evaluation.ok for t in trials)
    best = out.result.best.evaluation
    assert best.cost == min(t.evaluation.cost for t in trials if t.evaluation.feasible == best.feasible)
    assert out.best.aggregate.cost == out.result.best.evaluation.cost  # re-scored: evaluation is pure
    assert [name for name, _ in out.best.rides] == list(RIDES)
    assert any("ride set: 3 rides" in a for a in out.result.assumptions)
    with pytest.raises(TuningProblemError, match="ride set's problem"):
        tune(load_tuning_preset("zyro", "default").problem(), "random", 2,
             backend=RideSetBackend(ride_set, SequentialBackend()))
