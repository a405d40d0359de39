"""The crash-safe study runner: one leased study, checkpointed at batch boundaries.

``run_study`` owns ask/tell for one study.  The trials of finished batches, the sampler's JSON
state after the last of them and the study's progress go to the store in one transaction (and
only while this runner still holds the job's lease), at most every ``CHECKPOINT_INTERVAL_S``
and always at the end, on a stop and on an interrupt.  After a crash at any instant (kill -9) the
study resumes from its last checkpoint: the sampler is restored exactly, so no trial is
lost or duplicated and a seeded study yields the same trials as an uninterrupted one.
A ride-set study (``tracks``) scores every candidate on each of its rides
(:class:`~tuner.ride_set.RideSetBackend`) and stores the aggregate with the per-ride results.
A study queued without a batch size (the API's and the dashboard's default) takes the backend's
worker count, recorded with the study before its first batch, so every resume uses the same.
Cancel: the flag is checked at each checkpoint — the runner stops asking, the in-flight
batch is finished and stored, and the study is marked ``cancelled``.
Interrupt (Ctrl-C, or SIGTERM where the CLI maps it to one): the batch in flight is dropped
(a batch is stored whole or not at all) and the study keeps its last checkpoint; it is
marked ``cancelled`` (``on_interrupt="cancel"``, an interactive run) or handed back to the
queue at once (``"requeue"``, a worker being stopped); either way a resume is exact.
"""

from __future__ import annotations

import datetime as dt
import math
import os
import socket
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mcas.errors import FieldError
from studies.config import Study
from studies.replay import replay
from studies.store import LeaseLost, Store
from studies.trials import StoredTrial, best_trial
from tuner.backends import Backend, SequentialBackend
from tuner.cost import preset_start_point
from tuner.ride_set import RideSetBackend
from tuner.samplers import make_sampler, sampler_from_state
from tuner.tuning import TrialRecord, TuneProgress, quiet_optuna, tune

DEFAULT_LEASE_TTL_S = 120.0
"""A lease not renewed for this long is free for another worker (renewed with every checkpoint)."""

CHECKPOINT_INTERVAL_S = 0.5
"""Finished batches reach the store at most this often (a kill loses at most this much work).
Writing every batch cost 15–20 ms of SQLite commit per batch of one, more than a fast MCA's
evaluation; the trials do not depend on it (every write holds the sampler state after its batches)."""


class StudyCancelled(Exception):
    """Raised from the batch hook to stop a study whose cancel flag is set."""


def worker_id() -> str:
    """host:pid — the lease owner name of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def lease_is_live(job: Mapping[str, Any] | None) -> bool:
    """Whether a job's lease is held by a worker that may still run: not expired, and not a process of
    this host that is gone (``host:pid`` of :func:`worker_id`; a crashed ``kill -9`` run is resumable
    at once, a worker elsewhere only once its lease expires)."""
    if not job or job.get("state") != "leased" or job.get("lease_expires_at") is None:
        return False
    expires = job["lease_expires_at"]
    if (expires if expires.tzinfo else expires.replace(tzinfo=dt.UTC)) < dt.datetime.now(dt.UTC):
        return False
    host, _, pid = str(job.get("lease_owner") or "").rpartition(":")
    if host != socket.gethostname() or not pid.isdigit():
        return True
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@dataclass(frozen=True)
class RunOutcome:
    study_id: str
    status: str          # done | cancelled | failed | lost (lease taken over)
    trials: int
    error: str | None = None


def best_ride_artifact(study: Study, params: Mapping[str, Any],
                       tuning_assumptions: tuple[str, ...] = ()) -> dict[str, Any]:
    """The best trial's ride (:func:`studies.replay.replay`) as the artifact the faces plot and export."""
    ride = replay(study, params)
    return {"k": ride.k, "params": dict(params), "report": ride.report_dict(*tuning_assumptions),
            "series": ride.series(), "ee_pose_columns": list(ride.motion.EE_POSE_COLUMNS)}


def _stop_interrupted(store: Store, study_id: str, owner: str, on_interrupt: str) -> None:
    try:
        if on_interrupt == "requeue":
            store.release_job(study_id, owner)
        else:
            store.finish_job(study_id, owner, "cancelled",
                             f"interrupted after {store.n_trials(study_id)} trials; a resume continues it")
    except LeaseLost:
        pass  # another worker holds it already: nothing of ours to release


def _start(store: Store, study_id: str) -> tuple[Study, Any, dict[str, Any] | None]:
    """(study, sampler, last checkpoint): the sampler restored from the checkpoint, or a fresh one
    that first evaluates the preset's start point (``start_from_preset``)."""
    config = Study.stored(store.get_study(study_id)["config"])
    problem = config.problem()
    ckpt = store.latest_checkpoint(study_id)
    with quiet_optuna():
        if ckpt:
            return config, sampler_from_state(ckpt["sampler_state"]), ckpt
        sampler = make_sampler(config.sampler, problem.space, config.budget, config.seed,
                               **config.sampler_options)
        if config.start_from_preset:
            sampler.enqueue(preset_start_point(problem))
    return config, sampler, None


def _batch_size_fixed(store: Store, study_id: str, owner: str, config: Study,
                      backend: Backend) -> Study:
    """The study with its batch size: a study queued without one takes the backend's parallelism (its
    worker count), recorded with the study before the first batch, so that a resume on any worker
    replays the same batches."""
    if config.batch_size is not None:
        return config
    batch_size = max(1, int(getattr(backend, "workers", 1)))
    store.record_batch_size(study_id, owner, batch_size)
    return config.model_copy(update={"batch_size": batch_size})


def _scorer(config: Study, backend: Backend) -> Backend:
    """The backend a study's candidates are scored on: of a ride set, every candidate on every ride
    (one ``map_many`` per batch, so rides and candidates share the workers), the aggregate ranked."""
    ride_set = config.ride_set()
    return backend if ride_set is None else RideSetBackend(ride_set, backend)


STOP_REQUESTED = threading.Event()
"""Set by the CLI's SIGTERM handler next to the ``KeyboardInterrupt`` it raises: the run then stops
at the next batch boundary even when library code swallowed that interrupt (SQLAlchemy's pool logs
and drops an exception that lands while it returns a connection)."""


@dataclass
class _Checkpointer:
    """The batch hook of a study: collects finished batches and writes them with the sampler state
    after the last one and the best trial so far in one store transaction, under the lease, at most
    every ``interval_s`` (``flush`` writes the rest); raises :class:`StudyCancelled` once cancel is
    requested."""

    store: Store
    study_id: str
    owner: str
    lease_ttl_s: float
    batch: int
    best: StoredTrial | None
    interval_s: float = CHECKPOINT_INTERVAL_S
    _rows: list[dict[str, Any]] = field(default_factory=list)
    _state: dict[str, Any] | None = None
    _written_at: float = -math.inf

    def __call__(self, batch: tuple[TrialRecord, ...], state: dict[str, Any]) -> None:
        records = [StoredTrial.of(r.number, r.evaluation) for r in batch]
        self.best = best_trial([*records, *([self.best] if self.best else [])])
        self._rows += [{**t.row(), "batch": self.batch} for t in records]
        self._state = state
        self.batch += 1
        if STOP_REQUESTED.is_set():
            self.flush()
            raise KeyboardInterrupt
        if time.monotonic() - self._written_at >= self.interval_s:
            self.flush()

    def flush(self) -> None:
        """Write the collected batches (if any), then check for a cancel request."""
        if self._state is not None:
            self.store.write_batch(self.study_id, self.batch - 1, self._rows, self._state, self.owner,
                                   best=self.best.row(), lease_ttl_s=self.lease_ttl_s)
            self._rows, self._state, self._written_at = [], None, time.monotonic()
        if self.store.cancel_requested(self.study_id):
            raise StudyCancelled

    def keep(self) -> None:
        """On an interrupt: write the finished batches (the one in flight is dropped). A write that
        fails (the interrupt hit the last one, the lease is gone) loses only what a resume redoes."""
        try:
            self.flush()
        except Exception:  # noqa: BLE001 - the interrupt is what the caller reports
            pass


def run_study(store: Store, study_id: str, *, backend: Backend | None = None, owner: str | None = None,
              lease_ttl_s: float = DEFAULT_LEASE_TTL_S,
              progress: Callable[[TuneProgress], None] | None = None, leased: bool = False,
              on_interrupt: str = "cancel") -> RunOutcome:
    """Lease (unless ``leased``), resume from the last checkpoint, run to the budget, store the best ride.

    A ``KeyboardInterrupt`` during the run marks the study ``cancelled`` (``on_interrupt="cancel"``)
    or puts it back in the queue (``"requeue"``) and is then re-raised.
    """
    if on_interrupt not in ("cancel", "requeue"):
        raise FieldError("on_interrupt", f"'cancel' or 'requeue', got {on_interrupt!r}")
    owner = owner or worker_id()
    if not leased and store.lease_job(owner, lease_ttl_s, study_id=study_id) != study_id:
        raw = store.get_study(study_id)
        return RunOutcome(study_id, raw["status"], raw["n_trials"], "not available for leasing")
    try:
        config, sampler, ckpt = _start(store, study_id)
    except Exception as exc:  # noqa: BLE001 - a study that cannot start is marked failed
        store.finish_job(study_id, owner, "failed", f"{type(exc).__name__}: {exc}")
        return RunOutcome(study_id, "failed", store.n_trials(study_id), str(exc))
    be = backend or SequentialBackend()
    try:
        config = _batch_size_fixed(store, study_id, owner, config, be)
    except LeaseLost as exc:
        if backend is None:
            be.close()
        return RunOutcome(study_id, "lost", store.n_trials(study_id), str(exc))
    hook = _Checkpointer(store, study_id, owner, lease_ttl_s, ckpt["batch"] + 1 if ckpt else 0,
                         best_trial(store.trials(study_id)), CHECKPOINT_INTERVAL_S)
    assumptions: tuple[str, ...] = (*config.problem().assumptions, *sampler.assumptions)
    try:
        if not sampler.is_finished:
            assumptions = tune(config.problem(), sampler, backend=_scorer(config, be),
                               batch_size=config.batch_size, on_batch=hook, progress=progress).assumptions
        hook.flush()
    except StudyCancelled:
        store.finish_job(study_id, owner, "cancelled")
        return RunOutcome(study_id, "cancelled", store.n_trials(study_id))
    except KeyboardInterrupt:
        hook.keep()
        _stop_interrupted(store, study_id, owner, on_interrupt)
        raise
    except LeaseLost as exc:
        return RunOutcome(study_id, "lost", store.n_trials(study_id), str(exc))
    except Exception as exc:  # noqa: BLE001 - the study fails, the worker goes on
        store.finish_job(study_id, owner, "failed", f"{type(exc).__name__}: {exc}")
        return RunOutcome(study_id, "failed", store.n_trials(study_id), str(exc))
    finally:
        if backend is None:
            be.close()
    return _finish(store, study_id, owner, config, hook.best, assumptions, on_interrupt)


def _finish(store: Store, study_id: str, owner: str, config: Study, best: StoredTrial | None,
            assumptions: tuple[str, ...], on_interrupt: str) -> RunOutcome:
    """Store the best ride and mark the study done. An interrupt here (every trial is stored) stops
    the study like one during the run: a resume only replays the best ride."""
    try:
        if best is not None and best.status == "ok":
            store.put_artifact(study_id, "best_ride", best_ride_artifact(config, best.params, assumptions))
        store.finish_job(study_id, owner, "done")
    except LeaseLost as exc:
        return RunOutcome(study_id, "lost", store.n_trials(study_id), str(exc))
    except KeyboardInterrupt:
        _stop_interrupted(store, study_id, owner, on_interrupt)
        raise
    return RunOutcome(study_id, "done", store.n_trials(study_id))
