"""Pydantic v2 request and response models of the REST API (SPEC §8).

The study bodies are the study model's own fields (``studies.config.StudyCell`` /
``RideSetFields``: strict types, every bound defined there); the bounds that depend on the
server's :class:`ApiSettings` (budget, workers, batch size, sweep cells) are narrowed by
:func:`build_models`, so ``/openapi.json`` states the limits in force.  The checks against the
MCA, preset and sampler run once, in ``Study.submit``; its ``FieldError`` is a 422.

No ``from __future__ import annotations`` here: the request models are classes local to
:func:`build_models`, and FastAPI must see their annotations as objects.
"""

import datetime as dt
import re
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field
from pydantic_core import PydanticCustomError

from mcas.tracks import track_names
from service.api.settings import ApiSettings
from studies.config import (
    MAX_RIDES,
    FiniteFloat,
    Name,
    RideSetFields,
    Scale,
    StudyCell,
    SweepCells,
    SweepMcas,
    SweepScales,
    Text,
    TrackCSV,
)
from studies.trials import RideResult, StoredTrial

StudyStatus = Literal["queued", "running", "done", "failed", "cancelled"]
TrackName = Literal[track_names()]  # type: ignore[valid-type]
"""Built-in tracks only: a track over the API is never a server file path (CSV is uploaded as text)."""
RIDE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")
"""A ride name over the API: a label (the server reads no files), shown in exports as ``ride.<name>.MF``
and in file names, so letters, digits, ``_``, ``-`` and ``.`` only, not starting with ``.`` (no path,
no separator, no space, no control character); at most 100 characters."""


def _ride_name(name: str) -> str:
    if not RIDE_NAME.fullmatch(name):
        raise PydanticCustomError("ride_name", "a ride name uses letters, digits, '_', '-' and '.' (not "
                                  "first), at most 100 characters; got {name}", {"name": repr(name)})
    return name


RideName = Annotated[Text, AfterValidator(_ride_name)]
MAX_PARAMS = 64
"""At most this many entries in a params mapping (the largest MCA has < 40)."""


class Body(BaseModel):
    """Base of every request body: strict types; unknown fields are an error naming them."""

    model_config = ConfigDict(strict=True, extra="forbid")


class SimulateRequest(Body):
    """``POST /api/simulate``: one ride of one MCA, scored by the criteria (like ``mcatune simulate``)."""

    mca: Name = Field(description="MCA name, case-insensitive")
    scale: Scale = 0.4
    preset: Name | None = Field(None, description="parameter preset (default 'default'); not with params")
    params: Annotated[dict[Name, FiniteFloat | bool], Field(max_length=MAX_PARAMS)] | None = Field(
        None, description="parameter values (others keep their defaults); not with preset")
    track: TrackName | None = Field(None, description="built-in track name (default s-curve); "
                                                      "not with track_csv")
    track_csv: Text | None = Field(None, description="track CSV text (t[s],f_y[m/s^2][,omega_x[rad/s]]), "
                                                     "at most the server's max_csv_bytes (413 beyond; GET "
                                                     "/api/health lists it); not with track")
    criteria: Name = Field("default", description="criteria profile")
    series: bool = Field(False, description="include the time histories")


@dataclass(frozen=True)
class ApiModels:
    """The request models built for one :class:`ApiSettings`."""

    StudyRequest: type[BaseModel]
    SweepRequest: type[BaseModel]


def build_models(settings: ApiSettings) -> ApiModels:
    """Request models whose bounds are the settings' limits."""
    Budget = Annotated[int, Field(ge=1, le=settings.max_budget, description="number of evaluations")]
    Workers = Annotated[int, Field(ge=1, le=settings.max_workers,
                                   description="parallel evaluations per batch (the batch size unless "
                                               "batch_size is given); default: the worker's")]
    Batch = Annotated[int, Field(ge=1, le=settings.max_batch_size,
                                 description="evaluations per batch and checkpoint; default: the "
                                             "worker's --workers, recorded with the study when it starts")]
    csv_text = (f"track CSV text (t[s],f_y[m/s^2][,omega_x[rad/s]]), at most {settings.max_csv_bytes} "
                "bytes (413 beyond)")

    class ApiStudy(BaseModel):
        """The study fields whose API bounds are the server's settings."""

        budget: Budget
        workers: Workers | None = None
        batch_size: Batch | None = None
        track: TrackName | None = Field(None, description="built-in track name (GET /api/tracks; default "
                                                          "s-curve); not with track_csv")
        track_csv: Text | None = Field(None, description=f"{csv_text}, stored with the study; not with "
                                                         "track")
        tracks: Annotated[list[RideName], Field(max_length=MAX_RIDES)] = Field(
            [], description=RideSetFields.model_fields["tracks"].description + "; a ride name is "
            "letters, digits, '_', '-' and '.' (not first)")
        tracks_csv: Annotated[dict[RideName, TrackCSV], Field(max_length=MAX_RIDES)] = Field(
            {}, description=RideSetFields.model_fields["tracks_csv"].description)

    class StudyRequest(ApiStudy, StudyCell):
        """``POST /api/studies``: one tuning study, queued for a worker."""

    class SweepRequest(ApiStudy, RideSetFields, SweepCells):
        """``POST /api/sweeps``: MCAs × scale factors, one queued study per cell (Tab. 5.11 grid), on a
        track or a ride set (``tracks``)."""

        mcas: Annotated[SweepMcas, Field(max_length=settings.max_sweep_cells)]
        scales: Annotated[SweepScales, Field(max_length=settings.max_sweep_cells)]

    return ApiModels(StudyRequest=StudyRequest, SweepRequest=SweepRequest)


# -- responses ------------------------------------------------------------------------------------
class Queued(BaseModel):
    id: str
    status: Literal["queued"] = "queued"


class SweepQueued(BaseModel):
    sweep_id: str
    ids: list[str]
    status: Literal["queued"] = "queued"


class BoundHit(BaseModel):
    """A searched parameter of the best trial on a bound of its search range (``studies.bounds``)."""

    name: str
    bound: Literal["low", "high"]
    value: float
    low: float
    high: float
    log: bool
    source: str = Field(description="where the range comes from: a thesis table (e.g. Tab. 5.13 AT1, with "
                                    "the range it prints), the mcatune default, or the study's space")
    widen: list[float] | None = Field(description="[low, high] one decade (log) or one range width "
                                                  "(linear) past the bound, within the admissible limits; "
                                                  "null at the limit. POST it as space.<name>")
    space: str | None = Field(description="the same as `mcatune tune --space` value, NAME=LO:HI")
    at_limit: bool = Field(description="the bound is the parameter's admissible limit: cannot widen")


class Best(BaseModel):
    number: int | None
    cost: float | None
    MF: int | None
    k_S: float | None
    params: dict[str, Any] | None = None
    rides: list[RideResult] | None = Field(None, description="a ride-set study's best trial per ride "
                                           "(GET /api/studies/{id} only; null for one track)")
    at_bounds: list[BoundHit] | None = Field(None, description="searched parameters of the best trial on a "
                                             "search bound, with the widened range (GET /api/studies/{id} "
                                             "only; [] when none)")
    drivable: bool | None = Field(None, description="the robot (KR 500-1) can drive the best trial's "
                                  "ride(s): reach, axis ranges, speeds, accelerations (GET "
                                  "/api/studies/{id} only; null before the robot check existed)")


class Job(BaseModel):
    state: str | None
    lease_owner: str | None
    lease_expires_at: dt.datetime | None
    cancel_requested: bool | None
    attempts: int | None


class StudyKind(BaseModel):
    """What kind of study (``studies.kind``): its rides and its outer scale k."""

    rides: Literal["track", "csv", "ride-set"] = Field(description="one built-in ride, one CSV ride or a "
                                                                   "ride set")
    n_rides: int
    csv_rides: bool = Field(description="a CSV ride among its rides")
    k: Literal["fixed", "free", "several"] = Field(description="a fixed k (the table's cell), k tuned, or "
                                                               "every ride at several fixed k (scales)")
    scales: list[float]


class StudySummary(BaseModel):
    id: str
    name: str
    status: StudyStatus
    mca: str
    preset: str
    scale: float | None
    track: str
    kind: StudyKind
    sampler: str
    seed: int | None
    budget: int
    batch_size: int | None = Field(description="evaluations per batch; null until the worker that runs "
                                               "the study records the one it uses")
    sweep_id: str | None
    n_trials: int
    progress: float = Field(description="n_trials / budget")
    best: Best | None
    error: str | None
    created_at: dt.datetime
    updated_at: dt.datetime


class StudyDetail(StudySummary):
    job: Job | None
    config: dict[str, Any]


class StudyList(BaseModel):
    total: int
    offset: int
    studies: list[StudySummary]


class TrialsPage(BaseModel):
    study_id: str
    total: int
    offset: int
    trials: list[StoredTrial]


class BestRide(BaseModel):
    """The best trial's ride as the runner stored it (``studies.runner.best_ride_artifact``)."""

    k: float = Field(description="the outer scale factor of the ride")
    params: dict[str, Any] = Field(description="the trial's searched values")
    report: dict[str, Any] = Field(description="the criteria report (as POST /api/simulate), with "
                                               "runtime_s and assumptions")
    series: dict[str, list[Any]] = Field(description="time histories (t, f_Vy, a_Sy, f_x, ... psi) and "
                                                     "ee_pose rows")
    ee_pose_columns: list[str]


class SimulateResult(BaseModel):
    """One scored ride, as ``mcatune simulate --json``: names, parameters, the criteria report
    (``criteria.CriteriaReport.as_dict``) with its runtime, and the time histories when asked."""

    mca: str
    scale: float
    preset: str
    track: str
    params: dict[str, Any] = Field(description="every parameter of the MCA as simulated")
    MF: int = Field(description="the well-tuned index MF (0-15)")
    level: str
    G: list[int] = Field(description="the bits G1..G4")
    bits: dict[str, Any] = Field(description="C1*..C5* component bits and their combination")
    table_row: dict[str, int] = Field(description="the bits as a Tab. B.11 row")
    k_S: float | None
    k_S1: float | None
    k_a: float | None
    e_f_sh: float | None
    e_f_sh_surge: float | None
    max_omega: dict[str, Any]
    max_omega_dot: dict[str, Any]
    performance_indicator: dict[str, Any]
    good_criterion: dict[str, Any]
    normalized_good_criterion: dict[str, Any]
    penalties: dict[str, Any]
    margins: dict[str, Any]
    violation: float | None
    profile: str = Field(description="the criteria profile")
    scale_criterion: Literal["k_S1", "k_S"] = Field(description="what C4* judged: k_S1 = k_S/k in [0.9, 1], "
                                                                "as every fixed-k study and the table")
    other_scale_criterion: dict[str, Any] = Field(description="{scale_criterion, MF, level, G, C4} under the "
                                                              "other scale criterion")
    robot: dict[str, Any] = Field(description="the KRSS check of the ride: the KR 500-1's axes (degrees, "
                                  "deg/s, deg/s^2) against their ranges, speeds, accelerations and the "
                                  "reach (docs/INTERFACES.md, simulate --json)")
    drivable: bool = Field(description="the robot can drive the ride")
    feasible: bool = Field(description="what the tuner ranks on: G1 and drivable")
    assumptions: list[str]
    runtime_s: float
    series: dict[str, Any] | None = Field(None, description="only with series: true: time histories, "
                                                            "ee_pose rows, ee_pose_columns and the "
                                                            "robot's axes_deg (A1..A6, degrees)")


class Analysis(BaseModel):
    """The best trial's frequency-domain analysis (linear MCAs) and perceived-vs-physical errors."""

    study_id: str
    mca: str
    scale: float
    track: str
    trial: int | None
    MF: int
    level: str
    linear: bool
    reason: str | None = Field(description="why there is no frequency analysis (a non-linear MCA)")
    frequency: dict[str, Any] | None = Field(description="Bode data, Sinacori point, Zaichik levels")
    perception: dict[str, Any]
    assumptions: list[str]


class TableCell(BaseModel):
    """The best finished study of one MCA at one fixed outer scale k."""

    MF: int
    study_id: str
    k_S: float | None
    k_S1: float | None = Field(description="k_S / k: what the MCA delivers of the requested k (eq. 5.15)")
    cost: float | None
    status: StudyStatus
    n_trials: int
    budget: int
    drivable: bool | None = Field(None, description="the robot can drive the best ride (false: the study "
                                  "found no drivable candidate); null before the robot check existed")


class KFreeStudy(BaseModel):
    """A study without a fixed-k cell: it tunes k (``k: free``) or scores every ride at several k."""

    mca: str
    preset: str
    study_id: str
    k: Literal["free", "several"]
    scales: list[float] = Field(description="the fixed k of a study at several k; [] when k is tuned")
    MF: int
    k_S: float | None = Field(description="the global scale k_S = k*k_S1 of the best trial")
    cost: float | None
    status: StudyStatus
    n_trials: int
    budget: int


class MFTable(BaseModel):
    """Best MF per MCA x scale factor (Tab. 5.11 layout) and the thesis's table."""

    track: str = Field(description="the track (or comma-joined ride set) of the studies in the table")
    ride_set: bool = Field(description="the track is a ride set: a cell's MF is its worst ride's")
    tracks: list[str] = Field(description="every track or ride set with a fixed-k study (of the sweep)")
    scales: list[str] = Field(description="the fixed outer scales k, as '0.40'")
    mcas: list[str]
    cells: dict[str, dict[str, TableCell]] = Field(description="MCA -> scale -> best study")
    k_free: list[KFreeStudy] = Field(description="the studies on the track without a fixed-k column (k tuned "
                                                 "or several fixed k): the best per MCA and tuning preset")
    thesis: dict[str, Any] = Field(description="the thesis's manually tuned Tab. 5.11")


class CancelResult(BaseModel):
    id: str
    status: StudyStatus
    cancel_requested: bool


class ParamSchema(BaseModel):
    name: str
    default: float | bool | None
    unit: str
    bounds: list[float | None] = Field(description="default tuning range")
    log: bool
    limits: list[float | None] = Field(description="admissible range, finite (an open end is 10^3 x the "
                                                   "widest tuning bound); infinite only for true/false")
    doc: str


class McaInfo(BaseModel):
    name: str
    family: str
    thesis: str
    description: str
    causal: bool
    params: list[ParamSchema]
    presets: dict[str, dict[str, float | bool | None]]
    tuning_presets: list[str]


class TrackInfo(BaseModel):
    name: str
    description: str
    Ts: float
    duration_s: float
    n_samples: int
    peak_f_y: float | None = None
    """Peak |f_y| of the ride (m/s^2)."""
    peak_jerk: float | None = None
    """Peak lateral jerk |df_y/dt| of the ride (m/s^3)."""


class Health(BaseModel):
    status: Literal["ok", "degraded"]
    database: str
    version: str
    assumptions: list[str]


class Problem(BaseModel):
    """Every 4xx/5xx body: ``detail`` (FastAPI-style) and a one-line ``message`` naming the field."""

    detail: Any
    message: str
