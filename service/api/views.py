"""Store rows → the API's response models (SPEC §8 study status) and the event stream's snapshots."""

from __future__ import annotations

from typing import Any

from mcas.errors import McatuneError
from service.api.models import Best, Job, StudyDetail, StudySummary
from service.encoding import jsonable

SUMMARY_KEYS = tuple(StudySummary.model_fields)
TERMINAL = ("done", "failed", "cancelled")


def _summary_fields(row: dict[str, Any], best_params: dict[str, Any] | None,
                    best_rides: list[dict[str, Any]] | None = None,
                    at_bounds: list[dict[str, Any]] | None = None,
                    best_drivable: bool | None = None) -> dict[str, Any]:
    from studies.kind import study_kind

    out = {k: row[k] for k in SUMMARY_KEYS if k in row}
    out["kind"] = study_kind(row)
    out["batch_size"] = row.get("batch_size") or None  # 0: the worker has not chosen one yet
    out["progress"] = row["n_trials"] / row["budget"] if row["budget"] else 0.0
    out["best"] = None if row["best_number"] is None else Best(
        number=row["best_number"], cost=row["best_cost"], MF=row["best_MF"], k_S=row["best_k_S"],
        params=best_params, rides=best_rides, at_bounds=at_bounds, drivable=best_drivable)
    return out


def study_summary(row: dict[str, Any], best_params: dict[str, Any] | None = None) -> StudySummary:
    """Status, progress n_trials/budget and the best trial so far of one study row."""
    return StudySummary(**_summary_fields(row, best_params))


def study_detail(row: dict[str, Any], best_params: dict[str, Any] | None,
                 best_rides: list[dict[str, Any]] | None = None,
                 best_drivable: bool | None = None) -> StudyDetail:
    """A study row with its job, config and best trial (parameters, whether the robot can drive it, a
    ride set's per-ride results and the parameters on a search bound, ``studies.bounds``)."""
    job = row.get("job")
    at_bounds = None
    if best_params:
        from studies.bounds import bound_hits

        try:
            at_bounds = bound_hits(row["config"], best_params)
        except McatuneError:  # a configuration this version no longer accepts: no bound report
            at_bounds = None
    return StudyDetail(**_summary_fields(row, best_params, best_rides, at_bounds, best_drivable),
                       config=row["config"],
                       job=None if job is None else Job(**{k: job.get(k) for k in Job.model_fields}))


def progress_event(row: dict[str, Any]) -> dict[str, Any]:
    """One server-sent progress snapshot."""
    return jsonable({"id": row["id"], "status": row["status"], "n_trials": row["n_trials"],
                     "budget": row["budget"], "progress": row["n_trials"] / row["budget"],
                     "best_number": row["best_number"], "best_cost": row["best_cost"],
                     "best_MF": row["best_MF"], "best_k_S": row["best_k_S"], "error": row["error"],
                     "updated_at": row["updated_at"]})
