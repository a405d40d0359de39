"""A study: one pydantic model that is the API body, what the CLI's arguments become, and what the
store keeps (SPEC §6: MCA, track, scale factor, plant, criteria, weights, search space, sampler,
budget, seed).

Every bound is an annotated type here (``Scale``, ``Budget``, ``Seed`` ...), used by every face.
Types are strict (``"budget": true``, ``"budget": "5"`` and ``"scale": "0.4"`` are refused), text
fields refuse NUL characters.

A :class:`Study` is a record: what the user asked for, with its ``schema_version``, serialisable,
doing no I/O. :meth:`Study.submit` is the one validation of a new study: the types and bounds by
pydantic, then the rules against the MCA, preset, track, plant and sampler (each rule one function
below, called by every face through ``submit``); the first bad field is raised as a
:class:`StudyConfigError` (a :class:`~mcas.errors.FieldError`: ``.field`` and ``.message`` as
data). :meth:`Study.stored` reads a stored record: migrated (:func:`migrate`), never validated again.
:meth:`Study.resolve` reads the files and builds the :class:`TuningProblem` and ride set, once.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
)
from pydantic_core import PydanticCustomError

from mcas.algorithms.base import make_params
from mcas.errors import FieldError, McatuneError, read_input_file
from mcas.errors import names as _names
from mcas.registry import get_mca
from mcas.tracks import csv_snapshot, get_track, resolve_track
from tuner.cost import CostWeights, TuningProblem, preset_start_point
from tuner.presets import load_tuning_preset
from tuner.ride_set import RideSet
from tuner.samplers import DEFAULT_SAMPLER, SAMPLER_NAMES, SETTING_NAMES, make_sampler
from tuner.space import Param, SearchSpace

MAX_BUDGET = 1_000_000
MAX_BATCH = 256
MAX_SCALE = 1.5
"""Largest outer scale factor k at every face (SPEC §8: 0 < k ≤ 1.5)."""
MAX_COUNT_SETTING = 1000
"""Upper bound of the sampler settings that size memory or loops (particles, archive, population)."""
MAX_TRACK_CSV_CHARS = 16 << 20
"""A CSV track is stored with its study: 16 Mi characters (a 20-minute ride at 1 kHz) at most."""
MAX_PARAMS = 64
"""At most this many entries in a params / weights / space / sampler_options mapping."""
MAX_RIDES = 32
"""At most this many rides in a ride set (``tracks``), and this many outer scales in ``scales``."""
RIDE_SET_FIELDS = ("tracks", "tracks_csv", "aggregate", "q", "feasibility", "scales")
"""The fields of a ride-set study; a single-track study stores none of them (its config is unchanged)."""
_COUNT_SETTINGS = ("archive_size", "m_ini", "m_fin", "n_particles", "independent_steps", "min_good",
                   "crossover_retries", "local_search_max", "popsize")
WEIGHT_NAMES = tuple(CostWeights.__dataclass_fields__)


class StudyConfigError(FieldError):
    """An invalid study; ``field`` names it (``budget``, ``params.gamma``), ``errors`` lists them all."""

    def __init__(self, field: str, message: str, errors: tuple[FieldError, ...] = ()) -> None:
        super().__init__(field, message)
        self.errors = errors or (FieldError(field, message),)


def _no_nul(text: str) -> str:
    if "\x00" in text:
        raise PydanticCustomError("nul_character", "must not contain NUL characters")
    return text


Text = Annotated[str, AfterValidator(_no_nul)]
Name = Annotated[Text, Field(min_length=1, max_length=64)]
Label = Annotated[Text, Field(max_length=200)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Scale = Annotated[float, Field(gt=0, le=MAX_SCALE, allow_inf_nan=False,
                               description=f"outer scale factor k, 0 < k <= {MAX_SCALE}")]
Budget = Annotated[int, Field(ge=1, le=MAX_BUDGET, description="number of evaluations")]
BatchSize = Annotated[int, Field(ge=1, le=MAX_BATCH, description="evaluations per batch and checkpoint")]
Seed = Annotated[int, Field(ge=0, le=2**32 - 1)]
SamplerName = Literal[SAMPLER_NAMES]  # type: ignore[valid-type]
TrackCSV = Annotated[Text, Field(max_length=MAX_TRACK_CSV_CHARS)]


class SpaceOverride(BaseModel):
    """A search-range override of one parameter."""

    model_config = ConfigDict(strict=True, frozen=True, extra="forbid")
    low: FiniteFloat
    high: FiniteFloat
    log: bool = False


Weights = Annotated[dict[Name, Annotated[float, Field(ge=0, allow_inf_nan=False)]],
                    Field(max_length=len(WEIGHT_NAMES),
                          description=f"overrides of the weights w_k of eq. 5.18: {_names(WEIGHT_NAMES)}")]
SamplerOptions = Annotated[
    dict[Name, bool | int | FiniteFloat | Annotated[Text, Field(max_length=64)]
         | Annotated[list[FiniteFloat], Field(max_length=2)] | None],
    Field(max_length=MAX_PARAMS, description="sampler settings, e.g. {\"local_search_prob\": 0.05} for "
                                             "mvmo-sh (an unknown name is refused, listing the valid ones)")]
HeldParams = Annotated[dict[Name, FiniteFloat | bool], Field(
    max_length=MAX_PARAMS, description="MCA parameters held at these values for the whole study (limits "
    "such as S_max, or T_mpc for a ride whose sample time does not divide 0.125 s); a searched one "
    "leaves the search space")]
Space = Annotated[dict[Name, SpaceOverride],
                  Field(max_length=MAX_PARAMS, description="search ranges {param: {low, high, log}}")]
RideName = Annotated[Text, Field(min_length=1, max_length=200)]
Tracks = Annotated[list[RideName], Field(max_length=MAX_RIDES, description=(
    "a ride set: built-in track names (GET /api/tracks) and CSV rides (named here, their text in "
    "tracks_csv; the CLI reads CSV files); each candidate is scored on every ride, the first ride is the "
    "study's track"))]
TracksCSV = Annotated[dict[RideName, TrackCSV], Field(max_length=MAX_RIDES, description=(
    "the CSV text of each CSV ride of tracks, by its name there; stored with the study"))]
Aggregate = Literal["worst", "mean", "quantile"]
Quantile = Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False,
                                  description="the quantile p of aggregate 'quantile', 0 < p < 1")]
Feasibility = Literal["every-ride", "mf"]
RideScales = Annotated[list[Scale], Field(max_length=MAX_RIDES, description=(
    "score every ride at each of these fixed outer scales k instead of one scale (not with scale)"))]


class StudyFields(BaseModel):
    """The fields a study shares with the API's request bodies (types and bounds only)."""

    model_config = ConfigDict(strict=True, frozen=True, extra="forbid")

    preset: Name = Field("default", description="tuning preset, e.g. AT2 (GET /api/mcas lists them)")
    budget: Budget
    sampler: SamplerName = DEFAULT_SAMPLER
    sampler_options: SamplerOptions = {}
    seed: Seed | None = None
    batch_size: BatchSize | None = Field(
        None, description="evaluations per batch and checkpoint; null: the worker decides (its backend's "
                          "worker count), and the size it uses is recorded with the study for exact resumes")
    track: Label = "s-curve"
    track_csv: TrackCSV | None = None
    weights: Weights = {}
    space: Space = {}


class RideSetFields(StudyFields):
    """The study fields plus a ride set: what a sweep's cells share (a sweep may tune on a ride set)."""

    tracks: Tracks = []
    tracks_csv: TracksCSV = {}
    aggregate: Aggregate = Field("worst", description="cost of a ride set over its rides: the worst "
                                 "ride's, the mean, or the quantile q")
    q: Quantile | None = None
    feasibility: Feasibility = Field("every-ride", description="a ride set's candidate is feasible when "
                                     "G1 holds on every ride, or ('mf') always, G1 acting through MF only")


class StudyCell(RideSetFields):
    """One MCA of a study (a sweep has one per MCA × scale cell)."""

    mca: Name = Field(description="MCA name, case-insensitive (GET /api/mcas)")
    scale: Scale | None = Field(None, description="fixed outer scale k (default: the preset's)")
    params: HeldParams = {}
    name: Label = ""
    scales: RideScales = []


def _listed_once(key: Callable[[Any], Any]) -> AfterValidator:
    """A list's check that each entry (compared by ``key``) comes once: a repeat is a FieldError on its
    index (``mcas.1``), like a ride listed twice in ``tracks``."""
    def check(values: list, info: ValidationInfo) -> list:
        keys = [key(v) for v in values]
        for i, k in enumerate(keys):
            if k in keys[:i]:
                raise FieldError(f"{info.field_name}.{i}", f"{values[i]!r} is listed twice")
        return values

    return AfterValidator(check)


SweepMcas = Annotated[list[Name], Field(min_length=1, description='MCA names, each once (case-insensitive), '
                                                                  'or ["all"]'), _listed_once(str.lower)]
SweepScales = Annotated[list[Scale], Field(min_length=1, description="outer scale factors k, each once"),
                        _listed_once(float)]


class SweepCells(BaseModel):
    """The cells of a sweep, MCAs × outer scales (the Tab. 5.11 grid), as every face takes them (the API's
    sweep body, the CLI's ``--mcas`` and ``--scales``)."""

    model_config = ConfigDict(strict=True, frozen=True, extra="forbid")

    mcas: SweepMcas
    scales: SweepScales

    @classmethod
    def parse(cls, mcas: list[str], scales: list[float]) -> SweepCells:
        try:
            return cls(mcas=mcas, scales=scales)
        except ValidationError as exc:
            errors = field_errors(exc)
            raise StudyConfigError(errors[0].field, errors[0].message, errors) from None


SCHEMA_VERSION = 1
"""Version of the study record the store keeps (``Study.schema_version``); :func:`migrate` brings an
older record to it. 0: a record stored before records carried a version (no ``schema_version`` key)."""


class Study(StudyCell):
    """What the user asked for: the pure, serialisable study record (no file I/O, nothing built).

    A new study is :meth:`submitted <submit>`: types and bounds by pydantic, then the rules of
    :meth:`resolve` with ``check=True`` (the files are read into the record there). A stored record
    is read with :meth:`stored`: migrated to :data:`SCHEMA_VERSION`, never validated again, so a
    record accepted under older rules still lists, shows and resumes. :meth:`resolve` builds what a
    run needs (problem, ride set) from a record; :meth:`problem` and :meth:`ride_set` are its results.
    """

    schema_version: Literal[SCHEMA_VERSION] = SCHEMA_VERSION  # type: ignore[valid-type]
    plant: Label | None = None
    plant_yaml: Annotated[Text, Field(max_length=1 << 20)] | None = None
    start_from_preset: bool = True
    sweep_id: Name | None = None
    _resolved: ResolvedStudy | None = PrivateAttr(None)

    # -- reading --------------------------------------------------------------------------------
    @classmethod
    def parse(cls, data: Any) -> Study:
        """The record of new input, types and bounds checked (pydantic); nothing read or built."""
        if not isinstance(data, Mapping):
            raise StudyConfigError("study", "expected a mapping of fields")
        try:
            return cls.model_validate(dict(data))
        except ValidationError as exc:
            errors = field_errors(exc)
            raise StudyConfigError(errors[0].field, errors[0].message, errors) from None

    @classmethod
    def submit(cls, data: Any) -> Study:
        """The one validation of a new study (the API body, the CLI's arguments): :meth:`parse`, then
        every rule against the MCA, preset, track(s), plant and sampler; returns the record to store
        (its CSV and plant files read into it), resolved."""
        record = cls.parse(data)
        try:
            return record.resolve(check=True).study
        except FieldError as exc:
            raise StudyConfigError(exc.field, exc.message) from None

    @classmethod
    def stored(cls, config: Mapping[str, Any]) -> Study:
        """A record as the store keeps it: migrated to :data:`SCHEMA_VERSION` (:func:`migrate`), not
        validated (its rules were checked when it was submitted, under the rules of that day)."""
        data = migrate(config)
        data["space"] = {name: SpaceOverride.model_construct(**entry)
                         for name, entry in data["space"].items()}
        fields = {name: data[name] for name in cls.model_fields if name in data}
        return cls.model_construct(_fields_set=set(fields), **fields)

    def as_dict(self) -> dict[str, Any]:
        """The JSON the store keeps (:meth:`stored` of it gives the same record); a single-track
        study's has no ride-set fields."""
        return self.model_dump(mode="json", exclude=None if self.tracks else set(RIDE_SET_FIELDS))

    # -- resolving ------------------------------------------------------------------------------
    def resolve(self, *, check: bool = False) -> ResolvedStudy:
        """What a run needs from this record: the files read (a CSV track, a plant file, CSV rides;
        kept in the record so a resume never reads them again), the tuning problem and ride set built.
        ``check``: the rules of a new study too (the rules below), each raising a FieldError on
        its field; a stored record is built without them."""
        if self._resolved is not None and not check:
            return self._resolved
        record = self._with_files(check)
        if check:
            check_study(record)
        problem = build_problem(record)
        if check:
            check_runnable(record, problem)
        ride_set = None
        if record.tracks:
            problem, ride_set = build_ride_set(record, problem)
        if check and record.sampler_options:
            check_sampler_options(record, problem)
        resolved = ResolvedStudy(study=record, problem=problem, ride_set=ride_set)
        record._resolved = resolved
        if record is not self:
            self._resolved = resolved
        return resolved

    def _with_files(self, check: bool) -> Study:
        """This record with its MCA name normalised and its files read into it (a copy when any of
        that changes it)."""
        spec = _checked(lambda: get_mca(self.mca), "mca")
        update: dict[str, Any] = {}
        if spec.name != self.mca:
            update["mca"] = spec.name
        if check:
            check_ride_set_fields(self)
        if self.tracks:
            update["track"] = self.tracks[0]
            texts = _ride_texts(self)
            if texts != self.tracks_csv:
                update["tracks_csv"] = texts
        elif self.track_csv is None:
            text = _checked(lambda: csv_snapshot(self.track), "track")
            if text is not None:
                update["track_csv"] = text
        if self.plant is not None and self.plant_yaml is None:
            update["plant_yaml"] = _checked(lambda: read_input_file(self.plant), "plant")
        if check:
            update["params"] = checked_params(self, spec)
        update = {k: v for k, v in update.items() if getattr(self, k) != v}
        return self.model_copy(update=update) if update else self

    def problem(self) -> TuningProblem:
        """The tuning problem: the preset with this study's scale and overrides applied (built once);
        of a ride set, its first ride's (``ride_set()`` scores every ride)."""
        return self.resolve().problem

    def ride_set(self) -> RideSet | None:
        """The ride set a ride-set study scores each candidate on (None for a single-track study)."""
        return self.resolve().ride_set

    def store_fields(self) -> dict[str, Any]:
        """The study table's searchable columns."""
        several_k = len(self.scales) > 1  # no fixed-k column of the MF table
        scale = None if several_k else self.problem().scale
        return {"mca": self.mca, "scale": scale, "preset": self.preset,
                "track": ",".join(self.tracks)[:200] if self.tracks else self.track,
                "sampler": self.sampler, "seed": self.seed, "budget": self.budget,
                "batch_size": self.batch_size, "name": self.name, "sweep_id": self.sweep_id}


@dataclasses.dataclass(frozen=True)
class ResolvedStudy:
    """A study record with what it resolves to: the tuning problem and (of a ride set) the ride set."""

    study: Study
    problem: TuningProblem
    ride_set: RideSet | None = None


def migrate(config: Mapping[str, Any]) -> dict[str, Any]:
    """A stored record brought to :data:`SCHEMA_VERSION`, explicitly, one version step at a time.

    0 → 1: a record from before records carried a version. Its fields are those of today's record
    or fewer (the record only ever gained fields: ``start_from_preset``, ``sampler_options``,
    ``track_csv``, ``plant_yaml``, ``params``, the ride-set fields); a missing field takes the
    meaning it had when the record was stored: the first records' studies started from a random
    point (``start_from_preset`` false), every other missing field its default (an empty mapping,
    no snapshot: a CSV track or plant file of such a record is read when the study is resolved)."""
    data = dict(config)
    version = data.get("schema_version", 0)
    if not isinstance(version, int) or not 0 <= version <= SCHEMA_VERSION:
        raise FieldError("schema_version", f"a record of version {version!r}; this mcatune reads "
                                           f"versions 0 to {SCHEMA_VERSION}")
    if version == 0:
        data.setdefault("start_from_preset", False)
        data["schema_version"] = 1
    defaults = {name: f.get_default(call_default_factory=True) for name, f in Study.model_fields.items()
                if not f.is_required()}
    return {**defaults, **data}


def build_problem(study: Study) -> TuningProblem:
    """The study's tuning problem: its preset with the study's scale, weights, ranges and held values."""
    preset = _checked(lambda: load_tuning_preset(study.mca, study.preset), "preset")
    weights = CostWeights(**{**preset.weights.as_dict(), **study.weights})
    space = _space_with_overrides(study, preset.space) if study.space else preset.space
    fixed, assumptions = dict(preset.fixed), preset.assumptions
    if study.params:
        space = SearchSpace(tuple(p for p in space.params if p.name not in study.params))
        fixed = {**fixed, **study.params}
        held = ", ".join(f"{k}={v}" for k, v in study.params.items())
        assumptions = (*assumptions, f"held fixed by the study (not searched): {held}")
    given = study.scale if study.scale is not None else study.scales[0] if study.scales else None
    scale = None if "k" in space.names else (given if given is not None else preset.scale)
    from mcas.plant.profile import load_plant_profile

    plant = _checked(lambda: load_plant_profile(study.plant, text=study.plant_yaml), "plant") \
        if study.plant else None
    track_csv = study.tracks_csv.get(study.track) if study.tracks else study.track_csv
    return _checked(lambda: TuningProblem(
        mca=study.mca, space=space, track=study.track, track_csv=track_csv, plant=plant,
        criteria=preset.criteria, weights=weights, fixed=fixed, scale=scale,
        base_preset=preset.base_preset, assumptions=assumptions), "study")


def _space_with_overrides(study: Study, space: SearchSpace) -> SearchSpace:
    params = {p.name: p for p in space.params}
    for name, entry in study.space.items():
        params[name] = _checked(lambda e=entry, n=name: Param(n, e.low, e.high, log=e.log), f"space.{name}")
    return SearchSpace(tuple(params.values()))


def build_ride_set(study: Study, problem: TuningProblem) -> tuple[TuningProblem, RideSet]:
    """The study's :class:`RideSet`; its assumptions join the problem's (what a trial is scored by)."""
    how = f"q{study.q!r}" if study.aggregate == "quantile" else study.aggregate
    rides = tuple((name, study.tracks_csv.get(name)) for name in study.tracks)
    rs = _checked(lambda: RideSet(problem=problem, rides=rides, aggregate=how, scales=tuple(study.scales),
                                  feasibility=study.feasibility), "")
    problem = dataclasses.replace(problem, assumptions=(*problem.assumptions, *rs.assumptions))
    return problem, dataclasses.replace(rs, problem=problem)


def _ride_texts(study: Study) -> dict[str, str]:
    """Each CSV ride of ``tracks`` read once, into ``tracks_csv`` (in the order of ``tracks``)."""
    texts = dict(study.tracks_csv)
    for i, name in enumerate(study.tracks):
        if name not in texts:
            text = _checked(lambda n=name: csv_snapshot(n), f"tracks.{i}")
            if text is not None:
                texts[name] = text
    return {name: texts[name] for name in study.tracks if name in texts}


# -- the rules of a new study: each checked here, once, for every face -------------------------
def check_ride_set_fields(study: Study) -> None:
    """The ride-set fields agree with each other (a single-track study gives none of them)."""
    if not study.tracks:
        for name in RIDE_SET_FIELDS:
            if getattr(study, name) != type(study).model_fields[name].default:
                raise FieldError(name, "applies to a ride set only: give tracks")
        return
    for i, name in enumerate(study.tracks):
        if name in study.tracks[:i]:
            raise FieldError(f"tracks.{i}", f"{name!r} is listed twice")
    for name in study.tracks_csv:
        if name not in study.tracks:
            raise FieldError(f"tracks_csv.{name}", "not a ride of tracks")
    if "track" in study.model_fields_set and study.track != study.tracks[0]:
        raise FieldError("track", "give either track or tracks (a ride set's track is its first ride)")
    if study.track_csv is not None:
        raise FieldError("track_csv", "a ride set keeps its CSV rides in tracks_csv")
    if (study.aggregate == "quantile") != (study.q is not None):
        raise FieldError("q", "required with aggregate 'quantile', and only with it")
    if study.scales and study.scale is not None:
        raise FieldError("scales", "give either scale or scales")


def check_study(study: Study) -> None:
    """The rules of a new study against its files, preset, weights and search ranges (the record's
    files already read into it)."""
    if study.track_csv is not None and len(study.track_csv) > MAX_TRACK_CSV_CHARS:
        raise FieldError("track_csv", f"{len(study.track_csv)} characters; at most {MAX_TRACK_CSV_CHARS}")
    total = sum(len(t) for t in study.tracks_csv.values())
    if total > MAX_TRACK_CSV_CHARS:
        raise FieldError("tracks_csv", f"{total} characters in all; at most {MAX_TRACK_CSV_CHARS}")
    if study.plant_yaml is not None and study.plant is None:
        raise FieldError("plant_yaml", "the text of the plant profile file named by plant")
    if study.plant is not None:
        from mcas.plant.profile import load_plant_profile

        _checked(lambda: load_plant_profile(study.plant, text=study.plant_yaml), "plant")
    preset = _checked(lambda: load_tuning_preset(study.mca, study.preset), "preset")
    unknown = sorted(set(study.weights) - set(WEIGHT_NAMES))
    if unknown:
        raise FieldError(f"weights.{unknown[0]}", f"unknown weight; valid: {_names(WEIGHT_NAMES)}")
    spec = get_mca(study.mca)
    limits = {f["name"]: f["limits"] for f in spec.schema()}
    for name, entry in study.space.items():
        where = f"space.{name}"
        spec.check_parameter_name(name, where, also=("k",))
        if name in limits:
            lim_lo, lim_hi = limits[name]
            if entry.low < lim_lo or entry.high > lim_hi:
                raise FieldError(where, f"[{entry.low}, {entry.high}] leaves the admissible range "
                                        f"[{lim_lo}, {lim_hi}]")
    searched = {*preset.space.names, *study.space}
    if study.params and not searched - set(study.params):
        raise FieldError("params", "holds every searched parameter; nothing is left to tune")
    if study.scale is not None and "k" in searched:
        raise FieldError("scale", f"preset {study.mca}/{study.preset} tunes the outer scale k; "
                                  "leave scale empty or choose a fixed-k preset")


def checked_params(study: Study, spec: Any) -> dict[str, Any]:
    """``params`` checked against the MCA (names, admissible ranges, cross-field rules) and
    normalised to the values the parameter object holds (floats, or true/false)."""
    for name in study.params:
        if name == "k":
            raise FieldError("params.k", "the outer scale is not an MCA parameter; use scale")
        spec.check_parameter_name(name, f"params.{name}")
        if name in study.space:
            raise FieldError(f"params.{name}", "also given in space; hold it or search it, not both")
    held = _checked(lambda: make_params(spec.params_type, study.params, where="params"), "params")
    return {name: getattr(held, name) for name in study.params}


def check_runnable(study: Study, problem: TuningProblem) -> None:
    """Refuse now what would fail every evaluation (``MCASpec.check``: held horizons with Nc > Np,
    or a T_mpc that is not whole track samples) rather than spend the budget on it. Checked on the
    start point on every ride; what it holds fixed (T_mpc is never searched) holds for the whole
    study. When the same parameters run on the packaged s-curve, the ride's sample time is at fault
    (``track``, ``tracks.<i>``)."""
    spec = get_mca(study.mca)
    params, _ = _checked(lambda: problem.mca_params(preset_start_point(problem), spec), "params")
    rides = [(f"tracks.{i}", name, study.tracks_csv.get(name)) for i, name in enumerate(study.tracks)] \
        if study.tracks else [("track", study.track, study.track_csv)]
    for field, name, text in rides:
        Ts = _checked(lambda n=name, t=text: resolve_track(n, t).Ts, field)
        if spec.check is None:
            continue
        try:
            spec.check(params, Ts)
        except McatuneError as exc:
            try:
                spec.check(params, get_track("s-curve").Ts)
            except McatuneError:
                raise FieldError("params", str(exc)) from None
            raise FieldError(field, f"{exc} (or hold an admissible value in params)") from None


def check_sampler_options(study: Study, problem: TuningProblem) -> None:
    """Known names for this sampler, finite and bounded counts; then the sampler itself is built
    once, so its own checks run now (each on ``sampler_options.<name>``) and not in the worker."""
    valid = SETTING_NAMES[study.sampler]
    for name, value in study.sampler_options.items():
        where = f"sampler_options.{name}"
        if name not in valid:
            raise FieldError(where, f"not a setting of sampler {study.sampler!r} "
                                    f"(valid: {_names(valid) or 'none'})")
        if isinstance(value, int) and not isinstance(value, bool):
            if abs(value) > 2**53:
                raise FieldError(where, f"must be finite, got an integer of {len(str(value))} digits")
            if name in _COUNT_SETTINGS and value > MAX_COUNT_SETTING:
                raise FieldError(where, f"at most {MAX_COUNT_SETTING}, got {value}")
    _checked(lambda: make_sampler(study.sampler, problem.space, study.budget, study.seed,
                                  **study.sampler_options), "sampler_options")


def _checked(make: Any, field: str) -> Any:
    """``make()``; a lower layer's error placed under ``field`` (``sampler_options`` +
    ``archive_size``); a :class:`FieldError` already names its full path and passes unchanged.
    Only the error family is caught: anything else is a bug and reaches the face as one."""
    try:
        return make()
    except FieldError:
        raise
    except McatuneError as exc:
        raise exc.within(field) from None


def field_errors(exc: ValidationError, drop: int = 0) -> tuple[FieldError, ...]:
    """A pydantic ``ValidationError`` (or FastAPI's ``RequestValidationError``) as FieldErrors, one per
    field: each error's ``loc`` (its first ``drop`` parts left out, e.g. FastAPI's ``body``; union
    members such as ``float`` too) is the field; a FieldError raised in a validator keeps its own.
    Of a union's errors on one field, a broken constraint (``finite_number``) wins over the members
    whose type did not match; when every member's type failed, one line says what is expected:
    ``expected a number or true/false, got 'abc'``."""
    found: dict[str, list[tuple[bool, str]]] = {}
    inputs: dict[str, tuple[Any, list[str]]] = {}
    own: dict[str, FieldError] = {}
    for e in exc.errors():
        inner = (e.get("ctx") or {}).get("error")
        if isinstance(inner, FieldError):
            own.setdefault(inner.field, inner)
            found.setdefault(inner.field, [])
            continue
        loc = ".".join(str(p) for p in e.get("loc", ())[drop:] if not _is_union_member(p)) or "study"
        kind = e.get("type", "")
        found.setdefault(loc, []).append((kind.endswith("_type"), e.get("msg", "invalid")))
        inputs.setdefault(loc, (e.get("input"), []))[1].append(kind)
    out = []
    for field, errors in found.items():
        if field in own:
            out.append(own[field])
            continue
        constraint = [msg for is_type, msg in errors if not is_type]
        messages = list(dict.fromkeys(msg for _, msg in errors))
        out.append(FieldError(field, constraint[0] if constraint else messages[0] if len(messages) == 1
                              else _expected(*inputs[field])))
    return tuple(out)


_EXPECTED = {"float_type": "a number", "int_type": "an integer", "bool_type": "true/false",
             "string_type": "text", "dict_type": "a mapping", "list_type": "a list", "none_type": "null"}


def _expected(value: Any, kinds: list[str]) -> str:
    """One line for a value no member of a union takes: what each member expects, and the value."""
    wanted = list(dict.fromkeys(_EXPECTED.get(k, k.removesuffix("_type")) for k in kinds))
    head = ", ".join(wanted[:-1])
    return f"expected {head + ' or ' if head else ''}{wanted[-1]}, got {value!r}"


_TYPE_TAGS = frozenset({"float", "int", "bool", "str", "none", "dict", "list"})


def _is_union_member(part: Any) -> bool:
    """pydantic names the member of a union in ``loc`` (``params.q1.float``); a field never has such a
    name (nor a bracket: ``list[constrained-float]``)."""
    return isinstance(part, str) and (part in _TYPE_TAGS or "[" in part)
