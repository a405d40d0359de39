"""Sampler factory, state restore and a plain sequential ask-evaluate-tell driver (SPEC §6)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from mcas.errors import names
from tuner.baselines import DESampler, OptunaSampler, RandomSampler
from tuner.mvmo import MVMOClassicSampler, MVMOSampler
from tuner.mvmo_core import MVMOSettings
from tuner.mvmo_sh import SINGLE_PARTICLE_SETTINGS, MVMOSHSampler, SwarmSettings
from tuner.sampler import Candidate, Sampler, SamplerError, Trial, ask_batches, best_trial
from tuner.space import SearchSpace

DEFAULT_SAMPLER = "mvmo"
"""The sampler of ``mcatune tune``, the API and the dashboard when none is named: MVMO with the
reference-code settings and the archive crossover (:data:`tuner.mvmo.DEFAULT_SETTINGS`), chosen on
benchmarks/tuning_problems.py."""

SAMPLER_NAMES = ("mvmo", "mvmo-classic", "mvmo-sh", "random", "de", "tpe", "cmaes")
_CLASSES: dict[str, type[Sampler]] = {
    "mvmo": MVMOSampler, "mvmo-classic": MVMOClassicSampler, "mvmo-sh": MVMOSHSampler,
    "random": RandomSampler, "de": DESampler, "optuna": OptunaSampler,
}

_MVMO_SETTINGS = tuple(f.name for f in fields(MVMOSettings))
SETTING_NAMES: dict[str, tuple[str, ...]] = {
    "mvmo": _MVMO_SETTINGS, "mvmo-classic": _MVMO_SETTINGS,
    "mvmo-sh": tuple(n for n in _MVMO_SETTINGS if n not in SINGLE_PARTICLE_SETTINGS)
    + tuple(f.name for f in fields(SwarmSettings)),
    "random": (), "de": ("popsize", "mutation", "recombination", "strategy"), "tpe": (), "cmaes": (),
}
"""The control settings a study may set per sampler (``Study.sampler_options``): the MVMO /
MVMO-SH settings dataclasses' fields and DE's scipy controls.  Plain JSON values; each sampler
validates its own, naming the field."""


def make_sampler(name: str, space: SearchSpace, budget: int, seed: int | None = None, **options: Any
                 ) -> Sampler:
    """A sampler by name: "mvmo" (:data:`DEFAULT_SAMPLER`), "mvmo-classic", "mvmo-sh", "random", "de",
    "tpe" or "cmaes".

    ``options`` go to the sampler's constructor (MVMO: :class:`~tuner.mvmo_core.MVMOSettings`
    fields and ``start``; MVMO-SH also swarm fields; DE: scipy options; Optuna: ``sampler_options``).
    """
    if name not in SAMPLER_NAMES:
        raise SamplerError(f"unknown sampler {name!r}; valid names: {', '.join(SAMPLER_NAMES)}")
    try:
        if name in ("tpe", "cmaes"):
            return OptunaSampler(space, budget, seed, kind=name, **options)
        return _CLASSES[name](space, budget, seed, **options)
    except TypeError as exc:  # unexpected keyword
        raise SamplerError(f"sampler {name!r}: bad option ({exc})") from exc


def sampler_from_state(state: Mapping[str, Any]) -> Sampler:
    """Restore any sampler from its :meth:`Sampler.state_dict` output."""
    name = state.get("sampler") if isinstance(state, Mapping) else None
    if name not in _CLASSES:
        raise SamplerError(f"state 'sampler' is {name!r}; valid: {names(sorted(_CLASSES))}")
    return _CLASSES[name].load_state_dict(state)


@dataclass(frozen=True)
class OptimizationResult:
    """All trials of a run (in number order), the best one and the sampler's assumptions."""

    trials: tuple[Trial, ...]
    best: Trial | None
    assumptions: tuple[str, ...]


Objective = Callable[[dict[str, Any]], "float | tuple[float, bool]"]


def evaluate(f: Objective, candidate: Candidate) -> Trial:
    """Evaluate one candidate; f returns cost or (cost, feasible); exceptions and NaN become failed."""
    try:
        value = f(dict(candidate.params))
    except Exception as exc:  # noqa: BLE001 - any evaluation failure becomes a failed trial
        return candidate.failed(f"{type(exc).__name__}: {exc}")
    cost, feasible = value if isinstance(value, tuple) else (value, True)
    try:
        cost = float(cost)
    except (TypeError, ValueError):
        return candidate.failed(f"objective returned a non-number cost {cost!r}")
    if not math.isfinite(cost):
        return candidate.failed(f"objective returned a non-finite cost {cost!r}")
    return candidate.result(cost, bool(feasible))


def optimize(f: Objective, space: SearchSpace, sampler: Sampler, batch_size: int = 1) -> OptimizationResult:
    """Sequential driver: ask ``batch_size`` candidates, evaluate them, tell, until the budget is spent."""
    if sampler.space != space:
        raise SamplerError("sampler.space differs from the given space", field="optimize")
    trials: list[Trial] = []
    for candidates in ask_batches(sampler, batch_size, "optimize"):
        results = [evaluate(f, c) for c in candidates]
        sampler.tell(results)
        trials.extend(results)
    return OptimizationResult(tuple(trials), best_trial(trials), sampler.assumptions)
