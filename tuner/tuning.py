"""The tuning loop: ask a batch → evaluate on a backend → tell, until the budget is spent (thesis Fig. 5.24).

``tune`` drives any :class:`~tuner.sampler.Sampler` (by name or instance) over a
:class:`~tuner.cost.TuningProblem`.  The batch size defaults to the backend's worker
count; MVMO then draws each batch of offspring from one archive snapshot (a documented
deviation from the sequential algorithm, ``MVMO_ASSUMPTIONS``), so a batch of 1 is the
exact sequential MVMO.  After every batch ``on_batch(trials, sampler_state)`` receives the
batch's trials and the sampler's JSON state (what a study store checkpoints),
``progress(info)`` a :class:`TuneProgress`, and ``stop(records)`` (all trials so far) may end
the run early by returning True (e.g. once a target MF is reached).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from tuner.backends import Backend, SequentialBackend
from tuner.cost import COST_ASSUMPTIONS, Evaluation, TuningProblem
from tuner.sampler import Sampler, SamplerError, Trial, ask_batches, rank_key
from tuner.samplers import DEFAULT_SAMPLER, make_sampler


@dataclass(frozen=True)
class TrialRecord:
    """One numbered evaluation of a run (trial number = the sampler's candidate number)."""

    number: int
    evaluation: Evaluation

    @property
    def rank(self) -> tuple[int, float]:
        """Feasibility-first key (feasible < infeasible < failed, then cost)."""
        ev = self.evaluation
        return rank_key(ev.cost, ev.feasible, ev.ok)

    def as_dict(self) -> dict[str, Any]:
        return {"number": self.number, **self.evaluation.as_dict()}


@dataclass(frozen=True)
class TuneProgress:
    """Progress after a batch: evaluations done, budget, best so far, throughput."""

    done: int
    budget: int
    best_cost: float
    best_MF: int | None
    best_k_S: float
    failed: int
    elapsed_s: float

    @property
    def rate(self) -> float:
        """Evaluations per second so far."""
        return self.done / self.elapsed_s if self.elapsed_s > 0 else math.nan


@dataclass(frozen=True)
class TuneResult:
    """A finished run: the best trial, every trial in number order, timing and provenance."""

    best: TrialRecord | None
    trials: tuple[TrialRecord, ...]
    wall_s: float
    sampler: str
    seed: int
    budget: int
    batch_size: int
    backend: str
    assumptions: tuple[str, ...]

    @property
    def evaluations(self) -> int:
        return len(self.trials)

    @property
    def best_params(self) -> dict[str, Any] | None:
        return None if self.best is None else dict(self.best.evaluation.params)

    @property
    def best_cost(self) -> float:
        return math.nan if self.best is None else self.best.evaluation.cost

    @property
    def best_MF(self) -> int | None:
        return None if self.best is None else self.best.evaluation.MF

    @property
    def failed(self) -> int:
        return sum(t.evaluation.status == "failed" for t in self.trials)


def best_record(records: list[TrialRecord] | tuple[TrialRecord, ...]) -> TrialRecord | None:
    """Feasibility-first best (ties: lowest trial number); None when there is none."""
    return min(records, key=lambda r: (r.rank, r.number)) if records else None


def _to_trial(candidate: Any, ev: Evaluation) -> Trial:
    extra = {"MF": ev.MF, "k_S": ev.k_S}
    if ev.status == "failed":
        return candidate.failed(ev.error or "failed", extra)
    return candidate.result(ev.cost, ev.feasible, extra)


@contextmanager
def quiet_optuna() -> Iterator[None]:
    """Optuna's per-trial INFO logging silenced (WARNING) for the duration, then restored."""
    try:
        import optuna
    except ImportError:  # pragma: no cover - optuna is a dependency
        yield
        return
    level = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        yield
    finally:
        optuna.logging.set_verbosity(level)


OnBatch = Callable[[tuple[TrialRecord, ...], dict[str, Any]], None]
OnProgress = Callable[[TuneProgress], None]
StopWhen = Callable[[tuple[TrialRecord, ...]], bool]


def _sampler_for(problem: TuningProblem, sampler: str | Sampler, budget: int | None, seed: int | None,
                 sampler_options: Mapping[str, Any] | None) -> Sampler:
    """A ready sampler checked against ``problem`` (its space, budget and seed), or one built by name."""
    if isinstance(sampler, Sampler):
        if sampler.space != problem.space:
            raise SamplerError("its search space differs from problem.space", field="sampler")
        if budget is not None and budget != sampler.budget:
            raise SamplerError(f"{budget} differs from the sampler's budget {sampler.budget}", field="budget")
        if seed is not None and seed != sampler.seed:
            raise SamplerError(f"{seed} differs from the sampler's seed {sampler.seed}", field="seed")
        return sampler
    if budget is None:
        raise SamplerError("required when the sampler is given by name", field="budget")
    with quiet_optuna():
        return make_sampler(sampler, problem.space, budget, seed, **dict(sampler_options or {}))


@dataclass
class _Run:
    """The state of one tuning loop: every record so far, the incumbent, failures, the start time."""

    records: list[TrialRecord]
    best: TrialRecord | None = None
    failed: int = 0
    t0: float = 0.0

    def add(self, batch: tuple[TrialRecord, ...]) -> None:
        self.records.extend(batch)
        self.failed += sum(r.evaluation.status == "failed" for r in batch)
        self.best = best_record([*batch, *([self.best] if self.best else [])])

    def progress(self, budget: int) -> TuneProgress:
        ev = self.best.evaluation if self.best is not None else None
        return TuneProgress(done=len(self.records), budget=budget,
                            best_cost=math.nan if ev is None else ev.cost,
                            best_MF=None if ev is None else ev.MF,
                            best_k_S=math.nan if ev is None else ev.k_S, failed=self.failed,
                            elapsed_s=time.perf_counter() - self.t0)


def _loop(problem: TuningProblem, smp: Sampler, be: Backend, batch_size: int, run: _Run,
          on_batch: OnBatch | None, progress: OnProgress | None, stop: StopWhen | None) -> None:
    """Ask a batch, evaluate it on the backend, tell it, report it — until the sampler is done."""
    for candidates in ask_batches(smp, batch_size, "tune"):
        evaluations = be.map(problem, [c.params for c in candidates])
        pairs = list(zip(candidates, evaluations, strict=True))
        smp.tell([_to_trial(c, ev) for c, ev in pairs])
        batch = tuple(TrialRecord(c.number, ev) for c, ev in pairs)
        run.add(batch)
        if on_batch is not None:
            on_batch(batch, smp.state_dict())
        if progress is not None:
            progress(run.progress(smp.budget))
        if stop is not None and stop(tuple(run.records)):
            break


def tune(
    problem: TuningProblem,
    sampler: str | Sampler = DEFAULT_SAMPLER,
    budget: int | None = None,
    batch_size: int | None = None,
    backend: Backend | None = None,
    seed: int | None = None,
    progress: OnProgress | None = None,
    on_batch: OnBatch | None = None,
    sampler_options: Mapping[str, Any] | None = None,
    stop: StopWhen | None = None,
) -> TuneResult:
    """Tune ``problem`` with ``sampler`` over ``budget`` evaluations (eq. 5.18 cost, feasibility = G1).

    ``sampler``: a name of ``tuner.SAMPLER_NAMES`` (built over ``problem.space`` with ``budget``,
    ``seed`` and ``sampler_options``) or a ready :class:`Sampler` (then ``budget``/``seed`` must be
    None or match it; a restored sampler continues where its state left off).  ``backend``
    defaults to :class:`SequentialBackend` (closed here only if created here).
    """
    if not isinstance(problem, TuningProblem):
        hint = " (a TuningPreset: call .problem())" if hasattr(problem, "problem") else ""
        raise TypeError(f"problem: expected a TuningProblem, got {type(problem).__name__}{hint}")
    smp = _sampler_for(problem, sampler, budget, seed, sampler_options)
    be = SequentialBackend() if backend is None else backend
    if batch_size is None:
        batch_size = max(1, int(getattr(be, "workers", 1)))
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise SamplerError(f"must be a positive integer, got {batch_size!r}", field="batch_size")
    run = _Run(records=[], t0=time.perf_counter())
    try:
        with quiet_optuna():
            _loop(problem, smp, be, batch_size, run, on_batch, progress, stop)
    finally:
        if backend is None:
            be.close()
    wall = time.perf_counter() - run.t0
    sampler_name = smp.name if smp.name != "optuna" else getattr(smp, "kind", smp.name)
    assumptions = tuple(dict.fromkeys((*problem.assumptions, *COST_ASSUMPTIONS, *smp.assumptions,
                                       f"tune: batch size {batch_size} (default = backend workers); "
                                       "each batch is asked from one sampler snapshot")))
    return TuneResult(best=run.best, trials=tuple(sorted(run.records, key=lambda r: r.number)), wall_s=wall,
                      sampler=sampler_name, seed=smp.seed, budget=smp.budget, batch_size=batch_size,
                      backend=be.describe(), assumptions=assumptions)
