"""The crash-safe study runner (SPEC §7): one leased study, checkpointed every batch.

``run_study`` owns ask/tell for one study.  After every batch the trials, the sampler's
JSON state and the study's progress go to the store in one transaction (and only while
this runner still holds the job's lease).  After a crash at any instant (kill -9) the
study resumes from its last checkpoint: the sampler is restored exactly, so no trial is
lost or duplicated and a seeded study yields the same trials as an uninterrupted one.
Cancel: the flag is checked after each batch — the runner stops asking, the in-flight
batch is finished and stored, and the study is marked ``cancelled``.
Interrupt (Ctrl-C, or SIGTERM where the CLI maps it to one): the batch in flight is dropped
(a batch is stored whole or not at all) and the study keeps its last checkpoint; it is
marked ``cancelled`` (``on_interrupt="cancel"``, an interactive run) or handed back to the
queue at once (``"requeue"``, a worker being stopped); either way a resume is exact.
"""

from __future__ import annotations

import math
import os
import socket
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from studies.config import StudyConfig
from studies.schema import PENALTY_COLUMNS
from studies.store import LeaseLost, Store
from tuner.backends import Backend, SequentialBackend
from tuner.cost import TuningProblem, preset_start_point
from tuner.sampler import rank_key
from tuner.samplers import make_sampler, sampler_from_state
from tuner.tuning import TrialRecord, TuneProgress, quiet_optuna, tune

DEFAULT_LEASE_TTL_S = 120.0
"""A lease not renewed for this long is free for another worker (renewed with every batch)."""


class StudyCancelled(Exception):
    """Raised from the batch hook to stop a study whose cancel flag is set."""


def worker_id() -> str:
    """host:pid — the lease owner name of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def trial_row(record: TrialRecord) -> dict[str, Any]:
    """A tuner trial as a row of the ``trial`` table."""
    ev = record.evaluation
    G = ev.G or (None, None, None, None)

    def num(v: float | None) -> float | None:
        return None if v is None or not math.isfinite(v) else float(v)

    row = {"number": record.number, "params": dict(ev.params), "status": ev.status, "error": ev.error,
           "cost": num(ev.cost), "feasible": ev.feasible, "MF": ev.MF, "G1": G[0], "G2": G[1], "G3": G[2],
           "G4": G[3], "k_S": num(ev.k_S), "k_a": num(ev.k_a), "e_f_sh": num(ev.e_f_sh),
           "runtime_s": num(ev.runtime_s)}
    row.update({name: num(ev.penalties.get(name)) for name in PENALTY_COLUMNS})
    return row


def row_rank(row: Mapping[str, Any]) -> tuple[tuple[int, float], int]:
    cost = row["cost"] if row["cost"] is not None else math.nan
    ok = row["status"] == "ok" and math.isfinite(cost)
    return rank_key(cost, bool(row["feasible"]), ok), row["number"]


@dataclass(frozen=True)
class RunOutcome:
    study_id: str
    status: str          # done | cancelled | failed | lost (lease taken over)
    trials: int
    error: str | None = None


def _best_ride(problem: TuningProblem, params: Mapping[str, Any],
               tuning_assumptions: tuple[str, ...] = ()) -> dict[str, Any]:
    """The best trial's time histories (the artifact the faces plot and export)."""
    import criteria
    from mcas.pipeline import simulate_ride
    from tuner.cost import problem_context

    ctx = problem_context(problem)
    mca_params, k = problem.mca_params(params, ctx.spec)
    m = simulate_ride(ctx.spec, mca_params, ctx.track, k, ctx.plant)
    t0 = time.perf_counter()
    report = criteria.evaluate(m, ctx.profile)
    rep = report.as_dict()
    rep["runtime_s"] = time.perf_counter() - t0
    rep["assumptions"] = list(dict.fromkeys([*m.assumptions, *rep["assumptions"], *tuning_assumptions]))
    series = {name: getattr(m, name).tolist() for name in (
        "t", "a_Sy", "f_x", "f_y", "omega_x", "omega_y", "omega_dot_x", "omega_dot_y", "S_y", "alpha",
        "phi", "theta", "psi")}
    series["f_Vy"] = m.f_Vy.tolist()
    series["ee_pose"] = m.ee_pose.tolist()
    return {"k": k, "params": dict(params), "report": rep, "series": series,
            "ee_pose_columns": list(m.EE_POSE_COLUMNS)}


def _stop_interrupted(store: Store, study_id: str, owner: str, on_interrupt: str) -> None:
    try:
        if on_interrupt == "requeue":
            store.release_job(study_id, owner)
        else:
            store.finish_job(study_id, owner, "cancelled",
                             f"interrupted after {store.n_trials(study_id)} trials; a resume continues it")
    except LeaseLost:
        pass  # another worker holds it already: nothing of ours to release


def run_study(store: Store, study_id: str, *, backend: Backend | None = None, owner: str | None = None,
              lease_ttl_s: float = DEFAULT_LEASE_TTL_S,
              progress: Callable[[TuneProgress], None] | None = None, leased: bool = False,
              on_interrupt: str = "cancel") -> RunOutcome:
    """Lease (unless ``leased``), resume from the last checkpoint, run to the budget, store the best ride.

    A ``KeyboardInterrupt`` during the run marks the study ``cancelled`` (``on_interrupt="cancel"``)
    or puts it back in the queue (``"requeue"``) and is then re-raised.
    """
    if on_interrupt not in ("cancel", "requeue"):
        raise ValueError(f"on_interrupt: 'cancel' or 'requeue', got {on_interrupt!r}")
    owner = owner or worker_id()
    if not leased and store.lease_job(owner, lease_ttl_s, study_id=study_id) != study_id:
        raw = store.get_study(study_id)
        return RunOutcome(study_id, raw["status"], raw["n_trials"], "not available for leasing")
    raw = store.get_study(study_id)
    try:
        config = StudyConfig.from_mapping(raw["config"])
        problem = config.problem()
        ckpt = store.latest_checkpoint(study_id)
        with quiet_optuna():
            if ckpt:
                sampler = sampler_from_state(ckpt["sampler_state"])
            else:
                sampler = make_sampler(config.sampler, problem.space, config.budget, config.seed,
                                       **config.sampler_options)
                if config.start_from_preset:
                    sampler.enqueue(preset_start_point(problem))
    except Exception as exc:  # noqa: BLE001 - a study that cannot start is marked failed
        store.finish_job(study_id, owner, "failed", f"{type(exc).__name__}: {exc}")
        return RunOutcome(study_id, "failed", raw["n_trials"], str(exc))

    rows = store.trials(study_id)
    best = min(rows, key=row_rank) if rows else None
    batch_no = [ckpt["batch"] + 1 if ckpt else 0]

    def on_batch(batch: tuple[TrialRecord, ...], state: dict[str, Any]) -> None:
        nonlocal best
        new_rows = [trial_row(r) for r in batch]
        cand = min(new_rows, key=row_rank)
        if best is None or row_rank(cand) < row_rank(best):
            best = cand
        store.write_batch(study_id, batch_no[0], new_rows, state, owner, best=best, lease_ttl_s=lease_ttl_s)
        batch_no[0] += 1
        if store.cancel_requested(study_id):
            raise StudyCancelled

    be = backend or SequentialBackend()
    assumptions: tuple[str, ...] = (*problem.assumptions, *sampler.assumptions)
    try:
        if not sampler.is_finished:
            result = tune(problem, sampler, backend=be, batch_size=config.batch_size, on_batch=on_batch,
                          progress=progress)
            assumptions = result.assumptions
    except StudyCancelled:
        store.finish_job(study_id, owner, "cancelled")
        return RunOutcome(study_id, "cancelled", store.n_trials(study_id))
    except KeyboardInterrupt:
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
    try:
        if best is not None and best["status"] == "ok":
            store.put_artifact(study_id, "best_ride", _best_ride(problem, best["params"], assumptions))
        store.finish_job(study_id, owner, "done")
    except LeaseLost as exc:
        return RunOutcome(study_id, "lost", store.n_trials(study_id), str(exc))
    return RunOutcome(study_id, "done", store.n_trials(study_id))
