"""The ask/tell sampler interface shared by MVMO, MVMO-SH and the baselines (SPEC §6).

A sampler hands out numbered :class:`Candidate` points (``ask``), receives their
:class:`Trial` results (``tell``) and can be serialised to plain JSON at any
moment (``state_dict``) and restored (``load_state_dict``) so a study resumes
exactly.  All randomness comes from one seeded ``numpy.random.Generator`` owned
by the sampler; there is no module-level state.

Ranking is feasibility-first everywhere: feasible trials rank above infeasible
ones, and failed trials (status "failed" or a non-finite cost) rank below both.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from mcas.errors import McatuneError, names
from tuner.space import SearchSpace

STATE_FORMAT = 1
TRIAL_STATUSES = ("ok", "failed")


class SamplerError(McatuneError):
    """Bad use of a sampler (unknown trial number, bad batch size, bad state); names the field."""


@dataclass(frozen=True)
class Candidate:
    """A point to evaluate: its trial number, parameter values and unit-cube coordinates."""

    number: int
    params: dict[str, float | int]
    x: tuple[float, ...]

    def result(
        self, cost: float, feasible: bool = True, extra: Mapping[str, Any] | None = None
    ) -> Trial:
        """The successful outcome of evaluating this candidate."""
        return Trial(self.number, self.x, dict(self.params), float(cost), bool(feasible), "ok", None,
                     dict(extra or {}))

    def failed(self, error: str, extra: Mapping[str, Any] | None = None) -> Trial:
        """A failed evaluation (exception, NaN, solver failure) with its reason."""
        return Trial(self.number, self.x, dict(self.params), math.nan, False, "failed", str(error),
                     dict(extra or {}))

    def to_dict(self) -> dict[str, Any]:
        return {"number": self.number, "params": dict(self.params), "x": list(self.x)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Candidate:
        return cls(int(data["number"]), dict(data["params"]), tuple(float(v) for v in data["x"]))


@dataclass(frozen=True)
class Trial:
    """The result record of one evaluation (the ``TrialResult`` told to a sampler)."""

    number: int
    x: tuple[float, ...]
    params: dict[str, float | int]
    cost: float
    feasible: bool = True
    status: str = "ok"
    error: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in TRIAL_STATUSES:
            raise SamplerError(f"Trial.status must be one of {names(TRIAL_STATUSES)}, got {self.status!r}")
        if isinstance(self.number, bool) or not isinstance(self.number, (int, np.integer)) or self.number < 0:
            raise SamplerError(f"Trial.number must be a non-negative integer, got {self.number!r}")

    @property
    def ok(self) -> bool:
        """True when the evaluation succeeded with a finite cost."""
        return self.status == "ok" and math.isfinite(self.cost)

    @property
    def rank(self) -> tuple[int, float]:
        """Feasibility-first sort key: (0 feasible | 1 infeasible | 2 failed, cost)."""
        return rank_key(self.cost, self.feasible, self.ok)


TrialResult = Trial
"""Alias: the record told to :meth:`Sampler.tell`."""


def is_real(v: Any) -> bool:
    """A finite real number (numpy scalars included, bools excluded): the check of numeric settings."""
    number = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
    return number and math.isfinite(v)


def rank_key(cost: float, feasible: bool, ok: bool = True) -> tuple[int, float]:
    """Feasibility-first ordering (SPEC §6 step 3): feasible < infeasible < failed, then cost."""
    if not ok or not math.isfinite(cost):
        return (2, math.inf)
    return (0 if feasible else 1, float(cost))


def best_trial(trials: Iterable[Trial]) -> Trial | None:
    """The best trial by feasibility-first ranking (ties: lowest number), or None."""
    trials = list(trials)
    if not trials:
        return None
    return min(trials, key=lambda t: (t.rank, t.number))


def new_seed() -> int:
    """A fresh 63-bit seed drawn from OS entropy (recorded so a run can be replayed)."""
    return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


class Sampler(ABC):
    """Abstract ask/tell optimiser over a :class:`SearchSpace` with an evaluation budget.

    Subclasses implement ``_ask`` (unit points for the next numbers), ``_tell``
    (update from results sorted by number) and the two algorithm-state hooks.
    ``budget`` is FE_max: the number of evaluations the sampler hands out in total.
    """

    name: ClassVar[str] = "abstract"

    def __init__(self, space: SearchSpace, budget: int, seed: int | None = None) -> None:
        if not isinstance(space, SearchSpace):
            raise SamplerError(f"space must be a SearchSpace, got {type(space).__name__}")
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
            raise SamplerError(f"budget must be a positive integer, got {budget!r}")
        bad_seed = isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
        if seed is not None and bad_seed:
            raise SamplerError(f"seed must be a non-negative integer or None, got {seed!r}")
        self.space = space
        self.budget = int(budget)
        self.seed = new_seed() if seed is None else int(seed)
        self._rng = np.random.default_rng(self.seed)
        self._issued = 0
        self._told = 0
        self._pending: dict[int, Candidate] = {}
        self._queue: list[tuple[float, ...]] = []

    # ----------------------------------------------------------------- public API
    @property
    def n_issued(self) -> int:
        return self._issued

    @property
    def n_told(self) -> int:
        return self._told

    @property
    def pending(self) -> tuple[Candidate, ...]:
        return tuple(self._pending[k] for k in sorted(self._pending))

    @property
    def is_finished(self) -> bool:
        """True when the whole budget has been evaluated and told (or the algorithm stopped)."""
        return self._told >= self.budget or (self._algorithm_stopped and not self._pending)

    @property
    def assumptions(self) -> tuple[str, ...]:
        """Human-readable decisions taken where the references are silent."""
        return ()

    def enqueue(self, params: Mapping[str, Any]) -> None:
        """Queue a point (e.g. a start point or the current defaults) to be asked first."""
        self._queue.append(tuple(self.space.to_unit(params).tolist()))

    def ask(self, n: int = 1) -> list[Candidate]:
        """Up to ``n`` new candidates (fewer near the end of the budget, or [] when finished)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise SamplerError(f"n must be a positive integer, got {n!r}", field="ask")
        k = min(int(n), self.budget - self._issued)
        if k <= 0 or self._algorithm_stopped:
            return []
        xs = [np.asarray(x) for x in self._queue[:k]]
        del self._queue[: len(xs)]
        if len(xs) < k:
            xs.extend(self._ask(k - len(xs), self._issued + len(xs)))
        out = []
        for x in xs:
            unit, values = self.space.unit_point(x)
            cand = Candidate(self._issued, self._params_for(self._issued, values), unit)
            self._pending[cand.number] = cand
            self._issued += 1
            out.append(cand)
        return out

    def tell(self, results: Sequence[Trial]) -> None:
        """Record results of asked candidates (any order; processed in trial-number order)."""
        results = list(results)
        numbers = set()
        for i, r in enumerate(results):
            if not isinstance(r, Trial):
                raise SamplerError(f"results[{i}] must be a Trial, got {type(r).__name__}", field="tell")
            if r.number not in self._pending or r.number in numbers:
                raise SamplerError(
                    f"tell: results[{i}] trial number {r.number} was not asked or is already told"
                )
            numbers.add(r.number)
        results.sort(key=lambda r: r.number)
        # the sampler's own x is authoritative for the archive (what it really proposed)
        trials = [_normalised(r, self._pending.pop(r.number).x) for r in results]
        self._told += len(trials)
        if trials:
            self._tell(trials)

    def state_dict(self) -> dict[str, Any]:
        """The complete sampler state as JSON-serialisable plain data."""
        return {
            "format": STATE_FORMAT,
            "sampler": self.name,
            "space": self.space.to_dict(),
            "budget": self.budget,
            "seed": self.seed,
            "config": self._config(),
            "issued": self._issued,
            "told": self._told,
            "pending": [c.to_dict() for c in self.pending],
            "queue": [list(x) for x in self._queue],
            "rng": _jsonable_rng_state(self._rng.bit_generator.state),
            "algorithm": self._algorithm_state(),
        }

    @classmethod
    def load_state_dict(cls, state: Mapping[str, Any]) -> Sampler:
        """Rebuild a sampler from :meth:`state_dict` output; the continuation is identical."""
        if not isinstance(state, Mapping):
            raise SamplerError("state must be a mapping", field="load_state_dict")
        for key in ("format", "sampler", "space", "budget", "seed", "config", "issued", "told", "pending",
                    "queue", "rng", "algorithm"):
            if key not in state:
                raise SamplerError(f"state is missing key {key!r}", field="load_state_dict")
        if state["format"] != STATE_FORMAT:
            raise SamplerError(f"state format {state['format']!r} != {STATE_FORMAT}", field="load_state_dict")
        if state["sampler"] != cls.name:
            raise SamplerError(
                f"load_state_dict: state 'sampler' is {state['sampler']!r}, expected {cls.name!r}"
            )
        obj = cls(SearchSpace.from_dict(state["space"]), state["budget"], state["seed"], **state["config"])
        obj._issued = int(state["issued"])
        obj._told = int(state["told"])
        obj._pending = {int(c["number"]): Candidate.from_dict(c) for c in state["pending"]}
        obj._queue = [tuple(float(v) for v in x) for x in state["queue"]]
        obj._rng.bit_generator.state = state["rng"]
        obj._load_algorithm_state(state["algorithm"])
        return obj

    # ----------------------------------------------------------- subclass hooks
    @property
    def _algorithm_stopped(self) -> bool:
        """True when the algorithm itself cannot propose more points (e.g. DE converged)."""
        return False

    @abstractmethod
    def _ask(self, k: int, first_number: int) -> list[np.ndarray]:
        """k unit points for trial numbers first_number, first_number + 1, ... (may return fewer)."""

    @abstractmethod
    def _tell(self, trials: list[Trial]) -> None:
        """Update from told trials, sorted by number; ``trial.x`` is the proposed unit point."""

    def _params_for(self, number: int, values: dict[str, float | int]) -> dict[str, float | int]:
        """Parameter values of candidate ``number`` (default: ``values``, the unit point mapped back)."""
        return values

    def _config(self) -> dict[str, Any]:
        """Constructor keyword arguments (JSON) needed to rebuild this sampler."""
        return {}

    def _algorithm_state(self) -> dict[str, Any]:
        return {}

    def _load_algorithm_state(self, state: Mapping[str, Any]) -> None:
        return None


def ask_batches(sampler: Sampler, batch_size: int, driver: str) -> Iterator[list[Candidate]]:
    """Batches of up to ``batch_size`` candidates until ``sampler`` is finished; the caller tells each
    batch before asking for the next (a sampler with untold candidates that proposes none is an error
    of the ``driver``)."""
    while not sampler.is_finished:
        candidates = sampler.ask(batch_size)
        if not candidates:
            if sampler.pending:  # pragma: no cover - both drivers always tell what they asked
                raise SamplerError("sampler has pending candidates but proposes none", field=f"{driver}")
            return
        yield candidates


def _normalised(r: Trial, x: tuple[float, ...]) -> Trial:
    """``r`` with the proposed ``x``, a float cost and a bool feasible flag (``r`` itself if already so)."""
    if r.x is x and type(r.cost) is float and type(r.feasible) is bool:
        return r
    return Trial(r.number, x, r.params, float(r.cost), bool(r.feasible), r.status, r.error, r.extra)


def _jsonable_rng_state(state: Any) -> Any:
    """numpy bit-generator state with numpy scalars/arrays turned into plain Python values."""
    if isinstance(state, dict):
        return {k: _jsonable_rng_state(v) for k, v in state.items()}
    if isinstance(state, np.ndarray):
        return state.tolist()
    if isinstance(state, np.generic):
        return state.item()
    return state
