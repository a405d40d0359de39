"""Baseline samplers on the MVMO ask/tell interface (SPEC §6): random search, scipy DE, Optuna TPE/CMA-ES.

All of them see the same unit cube and the same feasibility-first convention.
DE and Optuna minimise one scalar, so an infeasible trial is told as
``cost + infeasible_penalty`` and a failed one as +inf (DE) / a FAIL trial (Optuna).

State: :class:`RandomSampler` restores exactly from its generator state;
:class:`DESampler` and :class:`OptunaSampler` restore by *replaying* the told
history into a freshly seeded optimiser, which is deterministic given the seed.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution

from mcas.errors import names
from tuner.sampler import Sampler, SamplerError, Trial, is_real
from tuner.space import SearchSpace

INFEASIBLE_PENALTY = 1e6
"""Default offset added to the cost of an infeasible trial for scalar-only optimisers."""


def scalar_cost(trial: Trial, infeasible_penalty: float) -> float:
    """The single number a scalar optimiser minimises: +inf for failed, penalised if infeasible."""
    if not trial.ok:
        return math.inf
    return trial.cost if trial.feasible else trial.cost + infeasible_penalty


class RandomSampler(Sampler):
    """Uniform random search in the unit cube (log variables uniform in log space)."""

    name = "random"

    @property
    def assumptions(self) -> tuple[str, ...]:
        return ("random: uniform in the unit cube, i.e. log-uniform for log-scaled parameters",)

    def _ask(self, k: int, first_number: int) -> list[np.ndarray]:
        return list(self._rng.random((k, self.space.dim)))

    def _tell(self, trials: list[Trial]) -> None:
        return None


class _NeedCosts(Exception):  # noqa: N818 - control flow, not an error; not a Type/ValueError (scipy catches those)
    """Raised inside the DE objective when a population member has not been evaluated yet."""

    def __init__(self, start: int, population: np.ndarray) -> None:
        super().__init__(start)
        self.start = start
        self.population = population


DE_STRATEGIES = ("best1bin", "best1exp", "rand1bin", "rand1exp", "rand2bin", "rand2exp", "randtobest1bin",
                 "randtobest1exp", "currenttobest1bin", "currenttobest1exp", "best2bin", "best2exp")
"""scipy.optimize.differential_evolution's strategy names."""


class DESampler(Sampler):
    """scipy.optimize.differential_evolution driven generation by generation.

    DE runs with ``vectorized=True, updating='deferred'``, so every objective call is
    one whole generation.  The objective answers from the told costs and raises as
    soon as it meets a generation that is not evaluated yet; that generation is then
    handed out by ``ask``.  When it is fully told, the next ``ask`` re-runs DE from
    its seed over the known costs (deterministic replay, no threads) up to the next
    unknown generation.  ``ask(n)`` returns at most the rest of the current
    generation, and [] while a generation waits for results.  Replay costs
    O(generations²) cheap numpy steps, negligible against evaluations.
    """

    name = "de"

    def __init__(
        self,
        space: SearchSpace,
        budget: int,
        seed: int | None = None,
        popsize: int = 15,
        mutation: float | tuple[float, float] = (0.5, 1.0),
        recombination: float = 0.7,
        strategy: str = "best1bin",
        init: str = "latinhypercube",
        infeasible_penalty: float = INFEASIBLE_PENALTY,
        x0: list[float] | None = None,
    ) -> None:
        super().__init__(space, budget, seed)
        if isinstance(popsize, bool) or not isinstance(popsize, int) or popsize < 1:
            raise SamplerError(f"must be a positive integer, got {popsize!r}", field="popsize")
        pair = mutation if isinstance(mutation, (tuple, list)) else (mutation, mutation)
        if len(pair) != 2 or not all(is_real(v) and 0 <= v < 2 for v in pair) or pair[0] > pair[1]:
            raise SamplerError(f"must be a number in [0, 2) or a pair lo <= hi in [0, 2), "
                               f"got {mutation!r}", field="mutation")
        if not is_real(recombination) or not 0 <= recombination <= 1:
            raise SamplerError(f"must be in [0, 1], got {recombination!r}", field="recombination")
        if strategy not in DE_STRATEGIES:
            raise SamplerError(f"must be one of {names(DE_STRATEGIES)}, got {strategy!r}", field="strategy")
        self.options = {"popsize": popsize, "mutation": list(mutation) if isinstance(mutation, (tuple, list))
                        else mutation, "recombination": recombination, "strategy": strategy, "init": init}
        self.infeasible_penalty = float(infeasible_penalty)
        self.x0 = None if x0 is None else [float(v) for v in x0]
        self._costs: dict[int, float] = {}
        self._generation: tuple[int, np.ndarray] | None = None
        self._stopped = False

    @property
    def assumptions(self) -> tuple[str, ...]:
        o = self.options
        mutation = tuple(o["mutation"]) if isinstance(o["mutation"], list) else o["mutation"]
        return (
            f"de: scipy differential_evolution ({o['strategy']}, popsize {o['popsize']}*D, mutation "
            f"{mutation}, recombination {o['recombination']}, {o['init']} init, tol = atol = 0, "
            "no polish) on the unit cube",
            f"de: infeasible trials are told as cost + {self.infeasible_penalty:g}, failed ones as +inf",
            "de: state restored by replaying the told costs into DE from its seed",
        )

    def enqueue(self, params: Mapping[str, Any]) -> None:
        """A start point becomes DE's ``x0`` (replaces one initial member); only before the first ask."""
        if self._issued:
            raise SamplerError("enqueue (x0) is only possible before the first ask", field="de")
        self.x0 = self.space.to_unit(params).tolist()

    @property
    def _algorithm_stopped(self) -> bool:
        return self._stopped

    def _replay(self) -> None:
        """Run DE over the known costs until it asks for an unknown generation (or stops)."""
        costs = self._costs
        counter = [0]

        def objective(x: np.ndarray) -> np.ndarray:
            population = np.atleast_2d(x.T)
            start = counter[0]
            numbers = range(start, start + population.shape[0])
            if not all(n in costs for n in numbers):
                raise _NeedCosts(start, population.copy())
            counter[0] += population.shape[0]
            return np.array([costs[n] for n in numbers])

        opts = dict(self.options)
        if isinstance(opts["mutation"], list):
            opts["mutation"] = tuple(opts["mutation"])
        try:
            differential_evolution(
                objective, [(0.0, 1.0)] * self.space.dim, vectorized=True, updating="deferred",
                rng=self.seed, polish=False, tol=0.0, atol=0.0, maxiter=self.budget + 1,
                x0=None if self.x0 is None else np.asarray(self.x0), **opts,
            )
        except _NeedCosts as need:
            self._generation = (need.start, need.population)
            return
        self._generation = None
        self._stopped = True

    def _ask(self, k: int, first_number: int) -> list[np.ndarray]:
        gen = self._generation
        if gen is None or first_number >= gen[0] + len(gen[1]):
            start = gen[0] + len(gen[1]) if gen is not None else 0
            if gen is not None and not all(n in self._costs for n in range(gen[0], start)):
                return []  # the current generation still waits for results
            self._replay()
            gen = self._generation
            if gen is None:
                return []
        start, population = gen
        lo = first_number - start
        return [np.clip(x, 0.0, 1.0) for x in population[lo: lo + k]]

    def _tell(self, trials: list[Trial]) -> None:
        for t in trials:
            self._costs[t.number] = scalar_cost(t, self.infeasible_penalty)

    def _config(self) -> dict[str, Any]:
        return {**self.options, "infeasible_penalty": self.infeasible_penalty, "x0": self.x0}

    def _algorithm_state(self) -> dict[str, Any]:
        # JSON has no inf: failed trials are stored as None
        return {"costs": [[n, c if math.isfinite(c) else None] for n, c in sorted(self._costs.items())]}

    def _load_algorithm_state(self, state: Mapping[str, Any]) -> None:
        self._costs = {int(n): (math.inf if c is None else float(c)) for n, c in state["costs"]}
        self._generation = None
        self._stopped = False
        if self._issued:
            self._replay()  # re-derive the generation being handed out


class OptunaSampler(Sampler):
    """An in-memory Optuna study (TPE or CMA-ES) driven by ``study.ask()`` / ``study.tell()``.

    Restored by replaying the recorded ask/tell/enqueue log into a freshly seeded study.
    """

    name = "optuna"
    KINDS = ("tpe", "cmaes")

    def __init__(
        self,
        space: SearchSpace,
        budget: int,
        seed: int | None = None,
        kind: str = "tpe",
        infeasible_penalty: float = INFEASIBLE_PENALTY,
        sampler_options: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__(space, budget, seed)
        import optuna

        if kind not in self.KINDS:
            raise SamplerError(f"must be one of {names(self.KINDS)}, got {kind!r}", field="kind")
        if kind == "cmaes" and importlib.util.find_spec("cmaes") is None:
            raise ModuleNotFoundError("optuna: kind='cmaes' needs the 'cmaes' package (pip install cmaes)")
        self.kind = kind
        self.infeasible_penalty = float(infeasible_penalty)
        self.sampler_options = dict(sampler_options or {})
        if kind == "tpe":
            sampler = optuna.samplers.TPESampler(seed=self.seed % 2**32, **self.sampler_options)
        else:
            sampler = optuna.samplers.CmaEsSampler(seed=self.seed % 2**32, **self.sampler_options)
        self._study = optuna.create_study(direction="minimize", sampler=sampler)
        self._distributions = {
            p.name: (optuna.distributions.IntDistribution(int(p.low), int(p.high), log=p.log) if p.integer
                     else optuna.distributions.FloatDistribution(p.low, p.high, log=p.log))
            for p in space.params
        }
        self._trial_of: dict[int, int] = {}  # our number -> optuna trial number
        self._params_of: dict[int, dict[str, Any]] = {}
        self._log: list[list[Any]] = []

    @property
    def assumptions(self) -> tuple[str, ...]:
        return (
            f"optuna-{self.kind}: in-memory study, sampler seeded with seed mod 2**32",
            f"optuna-{self.kind}: infeasible trials told as cost + {self.infeasible_penalty:g}, failed "
            "ones as FAIL",
            f"optuna-{self.kind}: state restored by replaying the ask/tell log into a fresh study",
        )

    def enqueue(self, params: Mapping[str, Any]) -> None:
        self.space.to_unit(params)  # validates names and bounds
        self._study.enqueue_trial(dict(params))
        self._log.append(["enqueue", dict(params)])

    def _ask(self, k: int, first_number: int) -> list[np.ndarray]:
        out = []
        for number in range(first_number, first_number + k):
            trial = self._study.ask(self._distributions)
            self._trial_of[number] = trial.number
            self._params_of[number] = dict(trial.params)
            out.append(self.space.to_unit(trial.params))
        self._log.append(["ask", first_number, k])
        return out

    def _params_for(self, number: int, values: dict[str, float | int]) -> dict[str, float | int]:
        return dict(self._params_of[number])  # exactly what Optuna proposed

    def _tell(self, trials: list[Trial]) -> None:
        from optuna.trial import TrialState

        told = []
        for t in trials:
            value = scalar_cost(t, self.infeasible_penalty)
            if math.isfinite(value):
                self._study.tell(self._trial_of.pop(t.number), value)
            else:
                self._study.tell(self._trial_of.pop(t.number), state=TrialState.FAIL)
            self._params_of.pop(t.number, None)
            told.append([t.number, value if math.isfinite(value) else None])
        self._log.append(["tell", told])

    def _config(self) -> dict[str, Any]:
        return {"kind": self.kind, "infeasible_penalty": self.infeasible_penalty,
                "sampler_options": self.sampler_options}

    def _algorithm_state(self) -> dict[str, Any]:
        return {"log": self._log}

    def _load_algorithm_state(self, state: Mapping[str, Any]) -> None:
        from optuna.trial import TrialState

        for entry in state["log"]:
            if entry[0] == "enqueue":
                self.enqueue(entry[1])
            elif entry[0] == "ask":
                self._ask(int(entry[2]), int(entry[1]))
            elif entry[0] == "tell":
                for number, value in entry[1]:
                    trial_number = self._trial_of.pop(int(number))
                    self._params_of.pop(int(number), None)
                    if value is None:
                        self._study.tell(trial_number, state=TrialState.FAIL)
                    else:
                        self._study.tell(trial_number, float(value))
                self._log.append(entry)
            else:
                raise SamplerError(f"unknown log entry {entry[0]!r} in state", field="optuna")
