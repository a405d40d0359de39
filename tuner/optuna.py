"""MVMO as an Optuna sampler: :class:`MVMOSampler` implements ``optuna.samplers.BaseSampler``.

The optimiser is the project's single-particle MVMO (:mod:`tuner.mvmo`, thesis 5.5.1, Erlich et
al. 2010): the same archive, mapping function, schedules and archive crossover
(:func:`tuner.mvmo.particle_offspring`); this module only maps Optuna's distributions onto MVMO's
unit cube and rebuilds MVMO's state from the study.

Unit cube (every axis through :class:`tuner.space.SearchSpace`):

* ``FloatDistribution(low, high)``: x = (X − low)/(high − low); ``log=True``: the same in ln X;
* ``IntDistribution(low, high)`` (step 1, linear or log): the integer nearest to the mapped value
  (the project's integer parameters: the two end values get half-width bins), the archive holds the
  integer's own coordinate;
* ``FloatDistribution(step=s)`` and ``IntDistribution(step=s > 1)``: the grid index
  k ∈ {0 … K}, K = round((high − low)/s), as an integer axis; value low + k·s;
* ``CategoricalDistribution``: the choice index as an integer axis over 0 … n − 1 — an ordinal
  treatment of an unordered variable (the mean and variance of MVMO's archive are taken over the
  indices, so choices listed next to each other are treated as near);
* single-valued distributions are left to Optuna (it returns the one value itself).

State and what "continue" means: the archive (and its mean x̄ and shapes s) is a function of the
study's COMPLETE trials, replayed in trial-number order, so every process sharing one storage, and a
resumed study, holds the same archive.  FAIL and PRUNED trials never enter it (MVMO's rule for
failed trials) but count in FE, the trial number of the schedule ff = FE / ``n_trials``.  The
per-offspring state (the d-factors and the variable pointer) and the proposed unit point are stored
with every trial MVMO proposes (system attribute ``mvmo:state``); a process adopts the newest one in
the study, so processes share one d/pointer chain and a resumed study picks it up.  The random
stream is the process's own: ``seed`` on a study without MVMO state (then a single process is
trial-for-trial the project's ``MVMOSampler`` with batches of one), ``(seed, trial number)`` when
it joins a study that has one — a resumed run continues the same search but is not bit-identical
to an uninterrupted one.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution, IntDistribution
from optuna.samplers import BaseSampler, RandomSampler
from optuna.search_space import IntersectionSearchSpace
from optuna.study import Study, StudyDirection
from optuna.trial import FrozenTrial, TrialState

from mcas.errors import FieldError
from tuner.mvmo import DEFAULT_SETTINGS, coerce_settings, particle_offspring
from tuner.mvmo_core import Archive, MVMOSettings, Particle
from tuner.space import Param, SearchSpace

STATE_KEY = "mvmo:state"
"""Trial system attribute holding MVMO's proposal: space key, unit point x, d-factors, pointer."""

_logger = optuna.logging.get_logger(f"optuna.{__name__}")  # under Optuna's logger: its verbosity applies

UNSUPPORTED_SETTINGS = {"restart_patience": 0.0, "early_particles": 1}
"""Settings of the project's MVMO whose state lives in one process's ask sequence (restart, early
particles): not available here; they must keep these values."""


@dataclass(frozen=True)
class _Axes:
    """Optuna distributions (sorted by name) as a :class:`SearchSpace` of unit-cube axes."""

    distributions: dict[str, BaseDistribution]
    space: SearchSpace
    grids: tuple[tuple[str, BaseDistribution, int] | None, ...]  # per axis: (name, dist, K) if an index
    key: str

    @classmethod
    def of(cls, distributions: Mapping[str, BaseDistribution]) -> _Axes:
        params, grids = [], []
        for name, d in distributions.items():
            grid = _grid_size(d)
            if grid is None:
                params.append(Param(name, d.low, d.high, log=d.log, integer=isinstance(d, IntDistribution)))
            else:
                params.append(Param(name, 0, grid, integer=True))
            grids.append(None if grid is None else (name, d, grid))
        key = repr([(n, optuna.distributions.distribution_to_json(d)) for n, d in distributions.items()])
        return cls(dict(distributions), SearchSpace(tuple(params)), tuple(grids), key)

    def decode(self, x: Sequence[float]) -> tuple[tuple[float, ...], dict[str, Any]]:
        """(snapped unit point, Optuna parameter values) of unit vector ``x``."""
        unit, values = self.space.unit_point(x)
        for grid in self.grids:
            if grid is not None:
                name, d, _ = grid
                k = values[name]
                if isinstance(d, CategoricalDistribution):
                    values[name] = d.choices[k]
                elif isinstance(d, IntDistribution):
                    values[name] = int(d.low + k * d.step)
                else:
                    values[name] = float(min(d.low + k * d.step, d.high))
        return unit, values

    def encode(self, params: Mapping[str, Any]) -> list[float] | None:
        """Unit point of a trial's parameter values; None when a value is missing or outside the axes."""
        values: dict[str, float | int] = {}
        for (name, d), grid in zip(self.distributions.items(), self.grids, strict=True):
            if name not in params:
                return None
            v = params[name]
            if isinstance(d, CategoricalDistribution):
                if v not in d.choices:
                    return None
                values[name] = d.choices.index(v)
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not d.low <= v <= d.high:
                return None
            values[name] = v if grid is None else int(round((v - d.low) / d.step))
        return self.space.to_unit(values).tolist()


def _grid_size(d: BaseDistribution) -> int | None:
    """K of an index axis (categorical or stepped), None for a plain float/int axis."""
    if isinstance(d, CategoricalDistribution):
        return len(d.choices) - 1
    stepped = d.step is not None if isinstance(d, FloatDistribution) else d.step != 1
    if stepped:
        return int(round((d.high - d.low) / d.step))
    return None


class MVMOSampler(BaseSampler):
    """Mean-variance mapping optimisation (the project's default MVMO) as an Optuna sampler.

    Args:
        n_trials: FE_max of MVMO's schedules (ff = trial number / n_trials, held at 1 beyond it);
            pass the study's planned number of trials.
        seed: seed of MVMO's random stream and of the independent sampler.
        settings: :class:`~tuner.mvmo_core.MVMOSettings` (or a mapping of its fields); default
            :data:`tuner.mvmo.DEFAULT_SETTINGS`; keyword ``overrides`` are applied on top.
        independent_sampler: samples the parameters outside the relative search space (the first
            trial, conditional parameters, a changed distribution); default ``RandomSampler(seed)``.
        warn_independent_sampling: log a warning whenever a parameter is sampled independently after
            the first complete trial (as Optuna's CmaEsSampler does).

    Single-objective only.  The relative search space is Optuna's intersection search space of the
    complete trials, without single-valued distributions; it may change between trials (MVMO then
    restarts on the new axes with an archive rebuilt from the trials that lie in them).
    """

    def __init__(
        self,
        n_trials: int,
        *,
        seed: int | None = None,
        settings: MVMOSettings | Mapping[str, Any] | None = None,
        independent_sampler: BaseSampler | None = None,
        warn_independent_sampling: bool = True,
        **overrides: Any,
    ) -> None:
        if isinstance(n_trials, bool) or not isinstance(n_trials, (int, np.integer)) or n_trials < 1:
            raise FieldError("n_trials", f"must be a positive integer, got {n_trials!r}")
        bad_seed = isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
        if seed is not None and bad_seed:
            raise FieldError("seed", f"must be a non-negative integer or None, got {seed!r}")
        self.settings = coerce_settings(settings, overrides, DEFAULT_SETTINGS)
        for name, value in UNSUPPORTED_SETTINGS.items():
            if getattr(self.settings, name) != value:
                raise FieldError(f"settings.{name}", f"must be {value!r} in the Optuna sampler (its state "
                                 f"is one process's ask sequence), got {getattr(self.settings, name)!r}")
        self.n_trials = int(n_trials)
        self._seed = None if seed is None else int(seed)
        self._independent_sampler = independent_sampler or RandomSampler(seed=seed)
        self._warn_independent_sampling = warn_independent_sampling
        self._search_space = IntersectionSearchSpace()
        self._lock = threading.Lock()
        self._rng: np.random.Generator | None = None
        self._reset(None)

    def _reset(self, axes: _Axes | None) -> None:
        """Forget MVMO's state (a new search space): nothing recorded, no particle yet."""
        self._axes = axes
        self._particle: Particle | None = None
        self._recorded: set[int] = set()
        self._last_recorded = -1
        self._scanned = 0  # the study's trials before this index are finished and seen
        self._state_number = -1  # trial number whose d/pointer the particle carries

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_lock"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def reseed_rng(self) -> None:
        self._rng = np.random.default_rng()
        self._independent_sampler.reseed_rng()

    def infer_relative_search_space(self, study: Study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        space = self._search_space.calculate(study, use_cache=True)
        return {name: d for name, d in space.items() if not d.single()}

    def sample_relative(self, study: Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]
                        ) -> dict[str, Any]:
        self._raise_error_if_multi_objective(study)
        space = {name: search_space[name] for name in sorted(search_space) if not search_space[name].single()}
        if not space:
            return {}
        fixed = trial.system_attrs.get("fixed_params", {})
        if all(name in fixed for name in space):  # an enqueued trial: no offspring (as the project's queue)
            return {}
        with self._lock:
            axes = self._axes
            if axes is None or axes.distributions != space:
                axes = _Axes.of(space)
                self._reset(axes)
            particle = self._sync(study, trial, axes)
            ff = min(trial.number / self.n_trials, 1.0)
            child, self._particle = particle_offspring(self._rng, particle, self.settings, ff)
            self._state_number = trial.number
            unit, params = axes.decode(child)
            state = {"space": axes.key, "x": list(unit), "d": list(self._particle.d),
                     "pointer": self._particle.pointer}
        study._storage.set_trial_system_attr(trial._trial_id, STATE_KEY, state)
        return params

    def _sync(self, study: Study, trial: FrozenTrial, axes: _Axes) -> Particle:
        """The particle for ``trial``: archive from the complete trials, d/pointer from the newest state."""
        trials = study._get_trials(deepcopy=False, use_cache=True)
        newest: tuple[int, Mapping[str, Any]] | None = None
        new: list[FrozenTrial] = []
        prefix, key, recorded = True, axes.key, self._recorded
        for i in range(self._scanned, len(trials)):  # before _scanned: all finished and seen
            t = trials[i]
            number, state = t.number, t.state
            st = t.system_attrs.get(STATE_KEY)
            if st is not None and number != trial.number and st["space"] == key and (
                    newest is None or number > newest[0]):
                newest = (number, st)
            if state == TrialState.COMPLETE and number not in recorded:
                new.append(t)
            if prefix and state.is_finished():
                self._scanned = i + 1
            else:
                prefix = False
        if self._rng is None:  # first proposal of this process: its own stream (see the module docstring)
            self._rng = np.random.default_rng(
                self._seed if newest is None or self._seed is None else [self._seed, trial.number])
        particle = self._particle
        if particle is None:
            particle = Particle.start(axes.space.dim, self.settings, self._rng)
        if newest is not None and newest[0] > self._state_number:
            d, pointer = tuple(newest[1]["d"]), int(newest[1]["pointer"])
            particle = Particle(particle.archive, particle.mean, particle.s, d, pointer)
            self._state_number = newest[0]
        if new and min(t.number for t in new) < self._last_recorded:  # arrived out of order: replay all
            dim = axes.space.dim
            particle = Particle(Archive.empty(self.settings.archive_size, dim), (0.5,) * dim, (0.0,) * dim,
                                particle.d, particle.pointer)
            self._recorded = set()
            new = [t for t in trials if t.state == TrialState.COMPLETE]
        sign = 1.0 if study.direction == StudyDirection.MINIMIZE else -1.0
        for t in sorted(new, key=lambda t: t.number):
            self._recorded.add(t.number)
            self._last_recorded = max(self._last_recorded, t.number)
            x = _archived_point(t, axes)
            if x is not None and t.value is not None and math.isfinite(t.value):
                particle = particle.record(x, sign * t.value, True)
        self._particle = particle
        return particle

    def sample_independent(self, study: Study, trial: FrozenTrial, param_name: str,
                           param_distribution: BaseDistribution) -> Any:
        self._raise_error_if_multi_objective(study)
        if self._warn_independent_sampling and any(
                t.state == TrialState.COMPLETE for t in study._get_trials(deepcopy=False, use_cache=True)):
            _logger.warning(
                f"The parameter `{param_name}` in Trial#{trial.number} is sampled independently using "
                f"`{type(self._independent_sampler).__name__}` instead of `MVMOSampler`, potentially "
                "degrading the optimization performance. This fallback happened because the parameter is "
                "outside the relative search space (conditional, new, or with a changed distribution). "
                "You can suppress this warning by setting `warn_independent_sampling` to `False` in the "
                "constructor of `MVMOSampler` if this independent sampling is intended behavior."
            )
        return self._independent_sampler.sample_independent(study, trial, param_name, param_distribution)

    def before_trial(self, study: Study, trial: FrozenTrial) -> None:
        self._independent_sampler.before_trial(study, trial)

    def after_trial(self, study: Study, trial: FrozenTrial, state: TrialState,
                    values: Sequence[float] | None) -> None:
        self._independent_sampler.after_trial(study, trial, state, values)


def _archived_point(t: FrozenTrial, axes: _Axes) -> list[float] | tuple[float, ...] | None:
    """The unit point a complete trial enters the archive with: MVMO's own proposal when the trial
    evaluated exactly it (as the project's sampler archives its proposal), else its parameters encoded."""
    st = t.system_attrs.get(STATE_KEY)
    if st is not None and st["space"] == axes.key:
        unit, values = axes.decode(st["x"])
        if all(t.params.get(name) == v for name, v in values.items()):
            return unit
    return axes.encode(t.params)
