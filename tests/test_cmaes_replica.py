"""benchmarks/cmaes_replica.py asks exactly what Optuna's CmaEsSampler asks, trial for trial."""

import sys
from pathlib import Path

import numpy as np
import optuna
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from cmaes_replica import minimize_like_optuna_cmaes, optuna_cmaes_trials  # noqa: E402


def rosenbrock(x: np.ndarray) -> float:
    return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1.0 - x[:-1]) ** 2))


def optuna_trials(low, high, seed, n):
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.CmaEsSampler(seed=seed))
    dists = {f"x{i}": optuna.distributions.FloatDistribution(lo, hi)
             for i, (lo, hi) in enumerate(zip(low, high, strict=True))}
    xs = []
    for _ in range(n):
        trial = study.ask(dists)
        x = np.array([trial.params[f"x{i}"] for i in range(len(low))])
        study.tell(trial, rosenbrock(x))
        xs.append(x)
    return xs


@pytest.mark.parametrize("seed", [0, 7])
def test_replica_asks_optunas_trials_bit_for_bit_over_several_generations(seed):
    # D = 12: Optuna orders the CMA-ES coordinates by name (x0, x1, x10, x11, x2, ...)
    low = np.array([-5.0, -2.0, 0.0, -100.0] * 3)
    high = np.array([5.0, 3.0, 1.0, 100.0] * 3)
    n = 1 + 11 * 15  # the random start-up trial, then 15 generations of the default population (11 at D = 12)
    expected = optuna_trials(low, high, seed, n)
    replica = optuna_cmaes_trials(low, high, seed)
    got = [next(replica)]
    for x in expected[:-1]:
        got.append(replica.send(rosenbrock(x)))
    for i, (a, b) in enumerate(zip(got, expected, strict=True)):
        assert np.array_equal(a, b), f"trial {i}: replica {a} != optuna {b}"


def test_minimize_tracks_the_best_value_and_improves_on_the_start():
    low, high = -np.ones(3) * 2, np.ones(3) * 2
    start = rosenbrock(next(optuna_cmaes_trials(low, high, 3)))
    best = minimize_like_optuna_cmaes(rosenbrock, low, high, 300, 3)
    assert best < min(start, 1.0)
