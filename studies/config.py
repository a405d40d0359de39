"""A study: one pydantic model that is the API body, what the CLI's arguments become, and what the
store keeps (SPEC §6: MCA, track, scale factor, plant, criteria, weights, search space, sampler,
budget, seed).

Every bound is an annotated type here (``Scale``, ``Budget``, ``Seed`` ...), used by every face.
Types are strict (``"budget": true``, ``"budget": "5"`` and ``"scale": "0.4"`` are refused), text
fields refuse NUL characters. :meth:`Study.from_mapping` validates once: the types and bounds by
pydantic, then the checks against the MCA, preset, track, plant and sampler; the first bad field
is raised as a :class:`StudyConfigError` (a :class:`~mcas.errors.FieldError`: ``.field`` and
``.message`` as data). The study's :class:`TuningProblem` is built during that validation, once.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, PrivateAttr, ValidationError
from pydantic_core import PydanticCustomError

from mcas.algorithms.base import make_params
from mcas.errors import FieldError
from mcas.errors import names as _names
from mcas.registry import get_mca
from mcas.tracks import csv_snapshot, get_track, resolve_track
from tuner.cost import CostWeights, TuningProblem, preset_start_point
from tuner.presets import load_tuning_preset
from tuner.ride_set import RideSet
from tuner.sampler import SamplerError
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


class Study(StudyCell):
    """Everything needed to run (and re-run) one study; ``from_mapping`` is its one validation."""

    plant: Label | None = None
    plant_yaml: Annotated[Text, Field(max_length=1 << 20)] | None = None
    start_from_preset: bool = True
    sweep_id: Name | None = None
    _problem: TuningProblem = PrivateAttr()
    _ride_set: RideSet | None = PrivateAttr(None)

    def model_post_init(self, context: Any) -> None:
        """The checks against the MCA, preset, track(s), plant and sampler; builds the problem once."""
        spec = _checked(lambda: get_mca(self.mca), "mca")
        self._set(mca=spec.name)
        self._check_ride_set_fields()
        self._snapshot_files()
        rides = self._ride_sample_times() if self.tracks else \
            [("track", _checked(lambda: resolve_track(self.track, self.track_csv).Ts, "track"))]
        self._set(params=self._checked_params(spec))
        self._problem = self._build_problem()
        for field, Ts in rides:
            self._check_runnable(Ts, field)
        if self.tracks:
            self._build_ride_set()
        if self.sampler_options:
            self._check_sampler_options()

    def _set(self, **values: Any) -> None:
        for name, value in values.items():
            object.__setattr__(self, name, value)  # normalised during validation, frozen after

    def _snapshot_files(self) -> None:
        """A CSV track and a plant file are read now and kept with the study (a resume, or a remote
        worker, never depends on the file again); so is every CSV ride of a ride set."""
        if self.tracks:
            self._snapshot_rides()
        elif self.track_csv is None:
            self._set(track_csv=_checked(lambda: csv_snapshot(self.track), "track"))
        if self.track_csv is not None and len(self.track_csv) > MAX_TRACK_CSV_CHARS:
            raise FieldError("track_csv", f"{len(self.track_csv)} characters; at most {MAX_TRACK_CSV_CHARS}")
        if self.plant_yaml is not None and self.plant is None:
            raise FieldError("plant_yaml", "the text of the plant profile file named by plant")
        if self.plant is not None:
            from mcas.plant.profile import load_plant_profile

            if self.plant_yaml is None:
                self._set(plant_yaml=_checked(lambda: Path(self.plant).read_text(), "plant"))
            _checked(lambda: load_plant_profile(self.plant, text=self.plant_yaml), "plant")

    # -- ride sets ----------------------------------------------------------------------------
    def _check_ride_set_fields(self) -> None:
        """The ride-set fields agree with each other; a ride set's track is its first ride."""
        if not self.tracks:
            for name in RIDE_SET_FIELDS:
                if getattr(self, name) != type(self).model_fields[name].default:
                    raise FieldError(name, "applies to a ride set only: give tracks")
            return
        for i, name in enumerate(self.tracks):
            if name in self.tracks[:i]:
                raise FieldError(f"tracks.{i}", f"{name!r} is listed twice")
        for name in self.tracks_csv:
            if name not in self.tracks:
                raise FieldError(f"tracks_csv.{name}", "not a ride of tracks")
        if "track" in self.model_fields_set and self.track != self.tracks[0]:
            raise FieldError("track", "give either track or tracks (a ride set's track is its first ride)")
        if self.track_csv is not None:
            raise FieldError("track_csv", "a ride set keeps its CSV rides in tracks_csv")
        if (self.aggregate == "quantile") != (self.q is not None):
            raise FieldError("q", "required with aggregate 'quantile', and only with it")
        if self.scales and self.scale is not None:
            raise FieldError("scales", "give either scale or scales")
        self._set(track=self.tracks[0])

    def _snapshot_rides(self) -> None:
        """Each CSV ride of ``tracks`` read once, into ``tracks_csv`` (at most 16 Mi characters in all)."""
        texts = dict(self.tracks_csv)
        for i, name in enumerate(self.tracks):
            if name not in texts:
                text = _checked(lambda n=name: csv_snapshot(n), f"tracks.{i}")
                if text is not None:
                    texts[name] = text
        total = sum(len(t) for t in texts.values())
        if total > MAX_TRACK_CSV_CHARS:
            raise FieldError("tracks_csv", f"{total} characters in all; at most {MAX_TRACK_CSV_CHARS}")
        self._set(tracks_csv={name: texts[name] for name in self.tracks if name in texts})

    def _ride_sample_times(self) -> list[tuple[str, float]]:
        """(field, Ts) of every ride: an unknown name or a bad CSV is refused on its own field."""
        out = []
        for i, name in enumerate(self.tracks):
            field = f"tracks.{i}"
            Ts = _checked(lambda n=name: resolve_track(n, self.tracks_csv.get(n)).Ts, field)
            out.append((field, Ts))
        return out

    def _build_ride_set(self) -> None:
        """The study's :class:`RideSet`; its assumptions join the problem's (what a trial is scored by)."""
        how = f"q{self.q!r}" if self.aggregate == "quantile" else self.aggregate
        rides = tuple((name, self.tracks_csv.get(name)) for name in self.tracks)
        rs = _checked_ride_set(lambda: RideSet(problem=self._problem, rides=rides, aggregate=how,
                                               scales=tuple(self.scales), feasibility=self.feasibility))
        self._problem = dataclasses.replace(self._problem,
                                            assumptions=(*self._problem.assumptions, *rs.assumptions))
        self._ride_set = dataclasses.replace(rs, problem=self._problem)

    def ride_set(self) -> RideSet | None:
        """The ride set a ride-set study scores each candidate on (None for a single-track study)."""
        return self._ride_set

    # -- building -----------------------------------------------------------------------------
    def problem(self) -> TuningProblem:
        """The tuning problem: the preset with this study's scale and overrides applied (built once);
        of a ride set, its first ride's (``ride_set()`` scores every ride)."""
        return self._problem

    def _build_problem(self) -> TuningProblem:
        preset = _checked(lambda: load_tuning_preset(self.mca, self.preset), "preset")
        unknown = sorted(set(self.weights) - set(WEIGHT_NAMES))
        if unknown:
            raise FieldError(f"weights.{unknown[0]}", f"unknown weight; valid: {_names(WEIGHT_NAMES)}")
        weights = CostWeights(**{**preset.weights.as_dict(), **self.weights})
        space = self._space_with_overrides(preset.space) if self.space else preset.space
        fixed, assumptions = dict(preset.fixed), preset.assumptions
        if self.params:
            kept = tuple(p for p in space.params if p.name not in self.params)
            if not kept:
                raise FieldError("params", "holds every searched parameter; nothing is left to tune")
            space, fixed = SearchSpace(kept), {**fixed, **self.params}
            held = ", ".join(f"{k}={v}" for k, v in self.params.items())
            assumptions = (*assumptions, f"held fixed by the study (not searched): {held}")
        if self.scale is not None and "k" in space.names:
            raise FieldError("scale", f"preset {self.mca}/{self.preset} tunes the outer scale k; "
                                      "leave scale empty or choose a fixed-k preset")
        given = self.scale if self.scale is not None else self.scales[0] if self.scales else None
        scale = None if "k" in space.names else (given if given is not None else preset.scale)
        from mcas.plant.profile import load_plant_profile

        plant = load_plant_profile(self.plant, text=self.plant_yaml) if self.plant else None
        track_csv = self.tracks_csv.get(self.track) if self.tracks else self.track_csv
        return _checked(lambda: TuningProblem(
            mca=self.mca, space=space, track=self.track, track_csv=track_csv, plant=plant,
            criteria=preset.criteria, weights=weights, fixed=fixed, scale=scale,
            base_preset=preset.base_preset, assumptions=assumptions), "study")

    def _space_with_overrides(self, space: SearchSpace) -> SearchSpace:
        schema = {f["name"]: f for f in get_mca(self.mca).schema()}
        params = {p.name: p for p in space.params}
        for name, entry in self.space.items():
            where = f"space.{name}"
            if name not in schema and name != "k":
                raise FieldError(where, f"not a parameter of {self.mca} (known: {_names(sorted(schema))})")
            if name in schema:
                lim_lo, lim_hi = schema[name]["limits"]
                if entry.low < lim_lo or entry.high > lim_hi:
                    raise FieldError(where, f"[{entry.low}, {entry.high}] leaves the admissible range "
                                            f"[{lim_lo}, {lim_hi}]")
            params[name] = _checked(lambda e=entry, n=name: Param(n, e.low, e.high, log=e.log), where)
        return SearchSpace(tuple(params.values()))

    def _checked_params(self, spec: Any) -> dict[str, Any]:
        """``params`` checked against the MCA (names, admissible ranges, cross-field rules) and
        normalised to the values the parameter object holds (floats, or true/false)."""
        names = {f["name"] for f in spec.schema()}
        for name in self.params:
            if name == "k":
                raise FieldError("params.k", "the outer scale is not an MCA parameter; use scale")
            if name not in names:
                raise FieldError(f"params.{name}",
                                 f"not a parameter of {spec.name} (known: {_names(sorted(names))})")
            if name in self.space:
                raise FieldError(f"params.{name}", "also given in space; hold it or search it, not both")
        held = _checked(lambda: make_params(spec.params_type, self.params, where="params"), "params")
        return {name: getattr(held, name) for name in self.params}

    def _check_runnable(self, Ts: float, field: str = "track") -> None:
        """Refuse now what would fail every evaluation (``MCASpec.check``: held horizons with Nc > Np,
        or a T_mpc that is not whole track samples) rather than spend the budget on it. Checked on the
        start point; what it holds fixed (T_mpc is never searched) holds for the whole study. When the
        same parameters run on the packaged s-curve, the ride's sample time is at fault: ``track``."""
        spec = get_mca(self.mca)
        params, _ = _checked(lambda: self._problem.mca_params(preset_start_point(self._problem), spec),
                             "params")
        if spec.check is None:
            return
        try:
            spec.check(params, Ts)
        except ValueError as exc:
            try:
                spec.check(params, get_track("s-curve").Ts)
            except ValueError:
                raise FieldError("params", str(exc)) from None
            raise FieldError(field, f"{exc} (or hold an admissible value in params)") from None

    def _check_sampler_options(self) -> None:
        """Known names for this sampler, finite and bounded counts; then the sampler itself is built
        once, so its own checks run now and not in the worker."""
        valid = SETTING_NAMES[self.sampler]
        for name, value in self.sampler_options.items():
            where = f"sampler_options.{name}"
            if name not in valid:
                raise FieldError(where, f"not a setting of sampler {self.sampler!r} "
                                        f"(valid: {_names(valid) or 'none'})")
            if isinstance(value, int) and not isinstance(value, bool):
                if abs(value) > 2**53:
                    raise FieldError(where, f"must be finite, got an integer of {len(str(value))} digits")
                if name in _COUNT_SETTINGS and value > MAX_COUNT_SETTING:
                    raise FieldError(where, f"at most {MAX_COUNT_SETTING}, got {value}")
        _checked(lambda: make_sampler(self.sampler, self._problem.space, self.budget, self.seed,
                                      **self.sampler_options), "sampler_options")

    # -- storage ------------------------------------------------------------------------------
    def as_dict(self) -> dict[str, Any]:
        """The JSON the store keeps (``from_mapping`` of it gives the same study); a single-track
        study's has no ride-set fields."""
        return self.model_dump(mode="json", exclude=None if self.tracks else set(RIDE_SET_FIELDS))

    @classmethod
    def from_mapping(cls, data: Any) -> Study:
        """The one validation of a study (from the API body, the CLI's arguments or the store)."""
        if not isinstance(data, Mapping):
            raise StudyConfigError("study", "expected a mapping of fields")
        try:
            return cls.model_validate(dict(data))
        except ValidationError as exc:
            errors = field_errors(exc)
            raise StudyConfigError(errors[0].field, errors[0].message, errors) from None

    def store_fields(self) -> dict[str, Any]:
        """The study table's searchable columns."""
        several_k = len(self.scales) > 1  # no fixed-k column of the MF table
        return {"mca": self.mca, "scale": None if several_k else self._problem.scale, "preset": self.preset,
                "track": ",".join(self.tracks)[:200] if self.tracks else self.track,
                "sampler": self.sampler, "seed": self.seed, "budget": self.budget,
                "batch_size": self.batch_size, "name": self.name, "sweep_id": self.sweep_id}


StudyConfig = Study
"""The name the runner, the store and the tests have long used for :class:`Study`."""


def _checked(make: Any, field: str) -> Any:
    """``make()``, a lower layer's ValueError/OSError raised as a :class:`FieldError` on ``field``
    (a FieldError it raised itself keeps its own, finer field)."""
    try:
        return make()
    except FieldError:
        raise
    except (SamplerError, ValueError, OSError, TypeError) as exc:
        raise FieldError(field, str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None


def _checked_ride_set(make: Any) -> RideSet:
    """``make()``; the ride set's own errors (``"scales: ..."``) as a :class:`FieldError` on their field."""
    try:
        return make()
    except ValueError as exc:
        field, sep, message = str(exc).partition(": ")
        if not (sep and field in RIDE_SET_FIELDS):
            field, message = "tracks", str(exc)
        raise FieldError(field, message) from None


def field_errors(exc: ValidationError, drop: int = 0) -> tuple[FieldError, ...]:
    """A pydantic ``ValidationError`` (or FastAPI's ``RequestValidationError``) as FieldErrors, one per
    field: each error's ``loc`` (its first ``drop`` parts left out, e.g. FastAPI's ``body``; union
    members such as ``float`` too) is the field; a FieldError raised in a validator keeps its own.
    Of a union's errors on one field, a broken constraint (``finite_number``) wins over the members
    whose type did not match."""
    found: dict[str, list[tuple[bool, str]]] = {}
    own: dict[str, FieldError] = {}
    for e in exc.errors():
        inner = (e.get("ctx") or {}).get("error")
        if isinstance(inner, FieldError):
            own.setdefault(inner.field, inner)
            found.setdefault(inner.field, [])
            continue
        loc = ".".join(str(p) for p in e.get("loc", ())[drop:] if not _is_union_member(p)) or "study"
        found.setdefault(loc, []).append((e.get("type", "").endswith("_type"), e.get("msg", "invalid")))
    out = []
    for field, errors in found.items():
        if field in own:
            out.append(own[field])
            continue
        constraint = [msg for is_type, msg in errors if not is_type]
        out.append(FieldError(field, constraint[0] if constraint else
                              "; ".join(dict.fromkeys(msg for _, msg in errors))))
    return tuple(out)


_TYPE_TAGS = frozenset({"float", "int", "bool", "str", "none", "dict", "list"})


def _is_union_member(part: Any) -> bool:
    """pydantic names the member of a union in ``loc`` (``params.q1.float``); a field never has such a
    name (nor a bracket: ``list[constrained-float]``)."""
    return isinstance(part, str) and (part in _TYPE_TAGS or "[" in part)
