"""Studies over HTTP (SPEC §8): submit (202, queued for a worker), list, inspect, page trials,
fetch the best ride, cancel, resume; sweeps (one queued study per MCA × scale cell); the MF table.

The API never optimises: ``POST /api/studies`` validates the body once, through
``Study.submit`` (whose ``FieldError`` names the field), and stores a queued job;
``mcatune worker`` processes lease it.  :data:`router` holds the routes whose inputs do not
depend on the settings; :func:`write_router` the two submissions, whose bodies carry the
server's limits (``build_models``).
"""

import hashlib
import json
import uuid
from typing import Annotated, Any

import anyio
from fastapi import APIRouter, Depends, Header, HTTPException, Path, Query

from service.api.deps import get_list_cache, get_settings, get_store
from service.api.errors import InputProblem
from service.api.list_cache import ListCache
from service.api.models import (
    ApiModels,
    BestRide,
    CancelResult,
    MFTable,
    Problem,
    Queued,
    StudyDetail,
    StudyList,
    StudyStatus,
    SweepQueued,
    TrialsPage,
)
from service.api.security import require_token
from service.api.settings import ApiSettings
from service.api.uploads import uploaded_track
from service.api.views import study_detail, study_summary
from service.encoding import jsonable
from studies.config import Name, RideName, Study, StudyConfigError, Text
from studies.store import IdempotencyConflict, Store, StoreError

StudyId = Annotated[Text, Path(min_length=1, max_length=64, description="study id (returned on submission)")]
SweepId = Annotated[Name | None, Query(description="only the studies of this sweep")]
Offset = Annotated[int, Query(ge=0, le=2**31 - 1, description="rows to skip")]
Limit = Annotated[int, Query(ge=1, description="rows per page (at most the server's max_page_size)")]
StoreDep = Annotated[Store, Depends(get_store)]
ListCacheDep = Annotated[ListCache, Depends(get_list_cache)]
SettingsDep = Annotated[ApiSettings, Depends(get_settings)]
IdempotencyKey = Annotated[Text | None, Header(alias="Idempotency-Key", min_length=1, max_length=200,
                                               description="a client-chosen unique key: a retried POST "
                                                           "with it returns the first attempt's study; "
                                                           "the key with a different body is a 409")]
NOT_FOUND = {404: {"model": Problem}}
WRITE_ERRORS = {400: {"model": Problem}, 401: {"model": Problem}, 413: {"model": Problem},
                422: {"model": Problem}}
WRITE = {"dependencies": [Depends(require_token)], "responses": {**NOT_FOUND, 401: {"model": Problem}}}

UPLOADED_TRACK = "upload.csv"
"""The track name a study with ``track_csv`` is stored under."""


def track_of_body(body, settings: ApiSettings) -> tuple[str, str | None]:
    """(track, track_csv) of a study body: a built-in name, or the checked CSV text."""
    if body.track_csv is None:
        return body.track or "s-curve", None
    if body.track is not None:
        raise InputProblem("track_csv", "give either track or track_csv, not both")
    uploaded_track(body.track_csv, settings.max_csv_bytes)
    return UPLOADED_TRACK, body.track_csv


def check_rides(body, settings: ApiSettings) -> None:
    """A ride set over the API: built-in names, and CSV rides whose text is in ``tracks_csv`` (each
    checked as an upload); a ``.csv`` name without its text is refused, the server reads no files."""
    for name, text in body.tracks_csv.items():
        uploaded_track(text, settings.max_csv_bytes, name=name, field=f"tracks_csv.{name}")
    for i, name in enumerate(body.tracks):
        if name not in body.tracks_csv and name.lower().endswith(".csv"):
            raise InputProblem(f"tracks.{i}", f"a CSV ride needs its text in tracks_csv[{name!r}] "
                                              "(the server reads no files)")


def track_fields(body, settings: ApiSettings) -> dict[str, Any]:
    """The track fields of a study body: of a ride set its checked rides (a track or track_csv given
    beside them goes to the model, which refuses a conflict), else the resolved (track, track_csv)."""
    if getattr(body, "tracks", None):
        check_rides(body, settings)
        return {}
    name, text = track_of_body(body, settings)
    return {"track": name, "track_csv": text}


def config_from_body(body, cell: dict[str, Any], track: dict[str, Any]) -> Study:
    """The study of a body (``workers`` is the batch size unless ``batch_size`` is given; neither: the
    worker's parallelism, see :func:`studies.runner.run_study`): the body's own fields, the ``cell``
    (mca, scale ... of one sweep cell) and the track fields (:func:`track_fields`)."""
    sweep = {"mcas", "scales"} if "mcas" in type(body).model_fields else set()
    fields = body.model_dump(exclude={"workers", *sweep}, exclude_none=True)
    return Study.submit({**fields, **cell, "batch_size": body.batch_size or body.workers,
                                     **track})


def body_hash(body) -> str:
    """SHA-256 of a request body as canonical JSON (sorted keys, defaults filled in): the same
    request in another key order or spacing hashes the same."""
    canonical = json.dumps(body.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()


def get_or_404(store: Store, study_id: str) -> dict[str, Any]:
    try:
        return store.get_study(study_id)
    except StoreError:
        raise HTTPException(404, f"study_id: unknown study {study_id!r}") from None


async def page_limit(settings: SettingsDep, limit: Limit = 100) -> int:
    """``limit`` of a paged list, at most ``max_page_size``."""
    if limit > settings.max_page_size:
        raise InputProblem("limit", f"at most {settings.max_page_size} rows per page, got {limit}")
    return limit


PageLimit = Annotated[int, Depends(page_limit)]


def write_router(models: ApiModels) -> APIRouter:
    """``POST /api/studies`` and ``POST /api/sweeps``, their bodies bounded by the server's settings."""
    r = APIRouter(prefix="/api", tags=["studies"], dependencies=[Depends(require_token)],
                  responses=WRITE_ERRORS)
    StudyRequest, SweepRequest = models.StudyRequest, models.SweepRequest

    @r.post("/studies", status_code=202, response_model=Queued, responses={409: {"model": Problem}})
    def create_study(body: StudyRequest, store: StoreDep, settings: SettingsDep,
                     idempotency_key: IdempotencyKey = None) -> Queued:
        """Validate and queue one tuning study; a ``mcatune worker`` runs it. Answers 202 {id, status}.
        A retry with the same ``Idempotency-Key`` header answers the study the first attempt queued;
        the key with a different body (compared as canonical JSON) answers 409."""
        config = config_from_body(body, {}, track_fields(body, settings))
        try:
            sid = store.create_study(config.store_fields(), config.as_dict(), idempotency_key=idempotency_key,
                                     request_hash=body_hash(body))
        except IdempotencyConflict as exc:
            raise HTTPException(409, "Idempotency-Key: key reused with a different request (it queued "
                                     f"study {exc.study_id})") from None
        return Queued(id=sid)

    @r.post("/sweeps", status_code=202, response_model=SweepQueued)
    def create_sweep(body: SweepRequest, store: StoreDep, settings: SettingsDep) -> SweepQueued:
        """MCAs × scale factors (the Tab. 5.11 grid): every cell validated, then one queued study each."""
        from mcas.registry import mca_names

        names = mca_names() if [m.lower() for m in body.mcas] == ["all"] else list(body.mcas)
        if len(names) * len(body.scales) > settings.max_sweep_cells:
            raise InputProblem("mcas", f"{len(names)} MCAs x {len(body.scales)} scales = "
                                       f"{len(names) * len(body.scales)} studies exceed the limit of "
                                       f"{settings.max_sweep_cells}")
        sweep_id, track = str(uuid.uuid4()), track_fields(body, settings)
        configs = []
        for i, m in enumerate(names):
            for j, k in enumerate(body.scales):
                cell = {"mca": m, "scale": k, "sweep_id": sweep_id}
                try:
                    configs.append(config_from_body(body, cell, track))
                except StudyConfigError as exc:
                    where = {"mca": f"mcas.{i}", "scale": f"scales.{j}"}.get(exc.field, exc.field)
                    raise StudyConfigError(where, exc.message) from None
        ids = [store.create_study(c.store_fields(), c.as_dict()) for c in configs]
        return SweepQueued(sweep_id=sweep_id, ids=ids)

    return r


router = APIRouter(prefix="/api", tags=["studies"])


@router.get("/studies", response_model=StudyList)
async def list_studies(store: StoreDep, cache: ListCacheDep, limit: PageLimit,
                       status: StudyStatus | None = None, sweep_id: SweepId = None,
                       offset: Offset = 0) -> StudyList:
    """Studies in creation order, optionally of one status or sweep; paged.  (``async``: the store
    is read in one thread-pool call, and pollers of the same page share it for ``list_cache_s``.)"""
    key = (store.url, status, sweep_id, offset, limit)
    page = cache.get(key)
    if page is None:
        rows, total = await anyio.to_thread.run_sync(
            lambda: store.study_page(sweep_id=sweep_id, status=status, offset=offset, limit=limit))
        page = StudyList(total=total, offset=offset, studies=[study_summary(row) for row in rows])
        cache.put(key, page)
    return page


@router.get("/studies/{study_id}", response_model=StudyDetail, responses=NOT_FOUND)
def get_study(study_id: StudyId, store: StoreDep) -> StudyDetail:
    """Status, progress (n_trials / budget), the best trial so far with its parameters (and, of a ride
    set, its per-ride results), job and config."""
    row = get_or_404(store, study_id)
    best = store.trial(study_id, row["best_number"]) if row["best_number"] is not None else None
    return study_detail(row, best["params"] if best else None, best["rides"] if best else None,
                        best.get("drivable") if best else None)


@router.get("/studies/{study_id}/trials", response_model=TrialsPage, responses=NOT_FOUND)
def trials(study_id: StudyId, store: StoreDep, limit: PageLimit, offset: Offset = 0) -> TrialsPage:
    """Trials in number order: params, cost, MF, G bits, penalties, k_S, k_a, e*_f,sh, status, error."""
    row = get_or_404(store, study_id)
    return TrialsPage(study_id=study_id, total=row["n_trials"], offset=offset,
                      trials=store.trials_page(study_id, offset, limit))


@router.get("/studies/{study_id}/best/timeseries", response_model=BestRide, responses=NOT_FOUND)
def best_timeseries(study_id: StudyId, store: StoreDep) -> BestRide:
    """The best trial's ride: {k, params, report, series {t, f_y, ...}, ee_pose_columns}; 404 before."""
    get_or_404(store, study_id)
    ride = store.get_artifact(study_id, "best_ride")
    if ride is None:
        raise HTTPException(404, f"study_id: study {study_id!r} has no best ride yet "
                                 "(it is stored when the study finishes)")
    return BestRide.model_validate(ride)


@router.post("/studies/{study_id}/cancel", response_model=CancelResult, **WRITE)
def cancel(study_id: StudyId, store: StoreDep) -> CancelResult:
    """Cancel: a queued study at once, a running one after its current batch (status then 'cancelled')."""
    try:
        status = store.request_cancel(study_id)
    except StoreError:
        raise HTTPException(404, f"study_id: unknown study {study_id!r}") from None
    return CancelResult(id=study_id, status=status, cancel_requested=status not in ("done", "failed"))


@router.post("/studies/{study_id}/resume", status_code=202, response_model=Queued,
             **{**WRITE, "responses": {**WRITE["responses"], 409: {"model": Problem}}})
def resume(study_id: StudyId, store: StoreDep) -> Queued:
    """Queue a cancelled or failed study again: a worker continues it from its last checkpoint,
    with the same trials a seeded uninterrupted run gives (409 for any other status)."""
    try:
        before = store.resume_stopped(study_id)
    except StoreError:
        raise HTTPException(404, f"study_id: unknown study {study_id!r}") from None
    if before not in ("cancelled", "failed"):
        raise HTTPException(409, f"study_id: study {study_id!r} is {before}; only a cancelled or "
                                 "failed study can be resumed")
    return Queued(id=study_id)


TableTrack = Annotated[RideName | None, Query(description="only the studies on this track or ride set "
                                                           "(default: the sweep's, else s-curve)")]


@router.get("/table", response_model=MFTable)
def table(store: StoreDep, sweep_id: SweepId = None, track: TableTrack = None) -> Any:
    """Best MF per MCA × scale factor (Tab. 5.11 layout) of the studies on one track (default: the
    sweep's own, else the s-curve of Tab. 5.11), and the thesis's table."""
    from studies.table import best_mf_table, thesis_table

    out = best_mf_table(store, sweep_id, track)
    out["thesis"] = thesis_table()
    return jsonable(out)
