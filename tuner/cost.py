"""The auto-tuning cost of one parameter set: F = Σ_k w_k·J_k (thesis 5.5.2, eq. 5.18, Tab. 5.12).

A :class:`TuningProblem` says *what* is tuned (MCA, track, plant, criteria profile,
weights, search space, fixed values, outer scale k); :func:`evaluate` is the pure
worker function params → :class:`Evaluation` that every backend ships to its
workers.  It never raises: an exception, a NaN or a solver failure becomes an
evaluation with ``status="failed"`` and its reason.

The heavy, read-only objects of a problem (MCA spec, track, plant, criteria
profile) are resolved once per process and kept in a small bounded cache keyed by
the problem's resolution inputs (:func:`problem_context`, an ``lru_cache`` of
``CONTEXT_CACHE_SIZE`` entries; :func:`clear_context_cache` empties it).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from functools import lru_cache
from typing import Any

import criteria
from criteria.profile import SCALE_CRITERIA, CriteriaProfile
from mcas.algorithms.base import PLANT_GEOMETRY_PARAMS, MCASpec, make_params
from mcas.errors import McatuneError
from mcas.errors import names as _names
from mcas.pipeline import simulate_ride
from mcas.plant.profile import PlantProfile, load_plant_profile
from mcas.registry import get_mca
from mcas.tracks import csv_snapshot, resolve_track
from mcas.tracks.track import Track
from tuner.space import SearchSpace

SCALE_PARAM = "k"
"""Name of the outer scale factor k (Fig. 5.11) when it is part of the search space (AT1-style)."""

PENALTY_KEYS = ("P", "fsh", "omega", "omega_dot", "sc", "tr", "Wo")
"""The index set k of eq. 5.18, in the order of Tab. 5.12."""

FIXED_K_SCALE_CRITERION = "k_S1"
"""What C4* and J_sc judge in a study at a fixed outer scale k (sweep cell, ``tune --scale``, Tab. 5.11):
k_S1 = k_S/k ∈ [0.9, 1], the thesis's internal range (5.3.3 around eq. 5.15), so a cell at k must
deliver k within 10 % and an MCA cannot pass C4* by rescaling the ride inside itself.  A study
that searches k (AT1-style) judges k_S ∈ [k_S_min, k_S_max] (Tab. 5.9).  Overridable per problem
(``TuningProblem.scale_criterion``)."""

CONTEXT_CACHE_SIZE = 4
"""Problems whose resolved track/plant/spec/profile a process keeps (least recently used dropped)."""

COST_ASSUMPTIONS = (
    f"cost: a study at a fixed outer scale k judges C4* and J_sc on {FIXED_K_SCALE_CRITERION} = k_S/k in "
    "[0.9, 1] (FIXED_K_SCALE_CRITERION: the thesis's internal range, 5.3.3 around eq. 5.15), so a cell "
    "at k must deliver k within 10 %; a study that searches k (AT1-style) judges k_S in [k_S_min, k_S_max]",
    f"cost: plant geometry ({', '.join(sorted(PLANT_GEOMETRY_PARAMS))}) comes from the plant profile "
    "and is never a search variable",
    "cost: F = sum over k in {P, fsh, omega, omega_dot, sc, tr, Wo} of w_k*J_k (eq. 5.18); terms with "
    "w_k = 0 are left out (so an overflowed J_k = inf with weight 0 does not turn F into NaN)",
    "cost: feasible = G1 (C1*: workspace box and tilt bound) and drivable (the robot check: reach, axis "
    "ranges, speeds and accelerations; off only where the plant profile says require_drivable: false, "
    "the thesis comparison), the hard constraint of the archive ranking",
    "cost: optional MF-first term w_MF*max(0, MF_target - MF) (not in eq. 5.18; weight 0 in the thesis "
    "presets, 1000 in the generated default and frontier presets, so a sweep cell maximises the "
    "well-tuned index first and the thesis's penalties rank parameter sets within one MF level)",
    "cost: optional scale term w_kS*(1 - k_S) (not in eq. 5.18; only the frontier preset uses it)",
    "cost: optional violation term w_violation * sum of the relative excesses of the criterion components "
    "over their limits (criteria.margins; not in eq. 5.18; weight 0 in the thesis presets) - it grades "
    "the MF plateaus that the e^<x - x_lim>^2 - 1 penalties leave flat",
    "cost: a penalty that overflows (J_k = inf) gives F = inf with status ok; samplers rank it like "
    "a failed trial",
    "cost: any exception, NaN cost or solver failure gives status 'failed' with its reason; the run "
    "goes on",
)


class TuningProblemError(McatuneError):
    """An invalid tuning problem; the message names the field."""


@dataclass(frozen=True)
class CostWeights:
    """The weights w_k of eq. 5.18 (Tab. 5.13, C.1, C.2 "weighting parameters")."""

    P: float = 256.0
    fsh: float = 64.0
    omega: float = 64.0
    omega_dot: float = 64.0
    sc: float = 4.0
    tr: float = 1.0
    Wo: float = 64.0
    MF: float = 0.0
    """Weight of the MF shortfall max(0, MF_target − MF) (mcatune extension of eq. 5.18; 0 = printed)."""
    MF_target: float = 15.0
    """The well-tuned index the MF term asks for (15; the frontier search asks for 14)."""
    kS: float = 0.0
    """Weight of the scale shortfall 1 − k_S (the frontier search: largest k_S; 0 = as printed)."""
    violation: float = 0.0
    """Weight of the summed relative criterion excess (:mod:`criteria.margins`; 0 = as printed)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _weight(getattr(self, f.name), f"weights.{f.name}"))

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], where: str = "weights") -> CostWeights:
        """Weights from {P, fsh, omega, omega_dot, sc, tr, Wo}; missing keys keep the defaults."""
        if not isinstance(data, Mapping):
            raise TuningProblemError(f"expected a mapping of {_names(PENALTY_KEYS)}, got {data!r}",
                                     field=f"{where}")
        valid = [*PENALTY_KEYS, "MF", "MF_target", "kS", "violation"]
        unknown = sorted(set(data) - set(valid))
        if unknown:
            raise TuningProblemError(f"unknown weight; valid: {_names(valid)}", field=f"{where}.{unknown[0]}")
        return cls(**{k: _weight(v, f"{where}.{k}") for k, v in data.items()})

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def _weight(v: Any, where: str) -> float:
    """A weight w_k: a finite number >= 0; the error names ``where``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise TuningProblemError(f"must be a finite number >= 0, got {v!r}", field=f"{where}")
    return float(v)


def weighted_cost(weights: CostWeights, penalties: Mapping[str, float], MF: int | None = None,
                  k_S: float | None = None, violation: float | None = None) -> float:
    """F = Σ_k w_k·J_k (eq. 5.18) over ``penalties`` {J_P, ..., J_Wo}; w_k = 0 terms are skipped.

    mcatune extensions (weight 0 = the thesis's cost): w_MF·max(0, MF_target − MF),
    w_kS·(1 − k_S) and w_violation·(summed relative criterion excess).
    """
    total = 0.0
    if weights.MF and MF is not None:
        total += weights.MF * max(0.0, weights.MF_target - int(MF))
    if weights.kS and k_S is not None:
        total += weights.kS * (1.0 - float(k_S))
    if weights.violation and violation is not None:
        total += weights.violation * float(violation)
    for key in PENALTY_KEYS:
        w = getattr(weights, key)
        if w:
            total += w * float(penalties[f"J_{key}"])
    return total


@dataclass(frozen=True)
class TuningProblem:
    """One tuning task: MCA × track × plant × criteria profile × weights × search space.

    ``space`` holds MCA parameter names and optionally ``"k"`` (the outer scale, AT1-style);
    when k is not searched, ``scale`` fixes it (sweep-style).  ``fixed`` overrides MCA
    parameters that are not searched; everything else comes from the MCA preset
    ``base_preset``.  ``track`` is a built-in track name or a CSV path; a CSV file is read once,
    here, into ``track_csv`` (so workers, remote ones included, never open the file); ``plant``
    None is the packaged Robocoaster profile; ``criteria`` a packaged criteria profile name.
    """

    mca: str
    space: SearchSpace
    track: str = "s-curve"
    track_csv: str | None = None
    plant: PlantProfile | None = None
    criteria: str = "default"
    weights: CostWeights = field(default_factory=CostWeights)
    fixed: tuple[tuple[str, float], ...] = ()
    scale: float | None = 0.4
    base_preset: str = "default"
    assumptions: tuple[str, ...] = ()
    scale_criterion: str | None = None
    """What C4*/J_sc judge (``criteria.profile.SCALE_CRITERIA``); None = the named default:
    ``FIXED_K_SCALE_CRITERION`` at a fixed k, the criteria profile's own (k_S) when k is searched."""

    def __post_init__(self) -> None:
        try:
            spec = get_mca(self.mca)
        except McatuneError as exc:
            raise TuningProblemError(f"{exc}", field="mca") from None
        object.__setattr__(self, "mca", spec.name)
        if not isinstance(self.space, SearchSpace):
            raise TuningProblemError(f"expected a SearchSpace, got {type(self.space).__name__}",
                                     field="space")
        if not isinstance(self.track, str) or not self.track:
            raise TuningProblemError(f"expected a track name or CSV path, got {self.track!r}", field="track")
        if self.track_csv is None:
            try:
                object.__setattr__(self, "track_csv", csv_snapshot(self.track))
            except McatuneError as exc:
                raise TuningProblemError(exc.message, field="track") from None
        elif not isinstance(self.track_csv, str):
            raise TuningProblemError(f"expected CSV text, got {type(self.track_csv).__name__}",
                                     field="track_csv")
        if self.plant is not None and not isinstance(self.plant, PlantProfile):
            raise TuningProblemError(
                f"plant: expected a PlantProfile or None, got {type(self.plant).__name__}")
        if not isinstance(self.criteria, str):
            raise TuningProblemError(f"expected a criteria profile name, got {self.criteria!r}",
                                     field="criteria")
        if not isinstance(self.weights, CostWeights):
            object.__setattr__(self, "weights", CostWeights.from_mapping(self.weights))
        fixed = self.fixed.items() if isinstance(self.fixed, Mapping) else self.fixed
        object.__setattr__(self, "fixed", tuple(sorted((str(k), v) for k, v in fixed)))
        for name in self.space.names:
            if name in PLANT_GEOMETRY_PARAMS:
                raise TuningProblemError("plant geometry (a fact of the robot, from the plant "
                                         "profile), never a search variable", field=f"space.{name}")
            spec.check_parameter_name(name, f"space.{name}", also=(SCALE_PARAM,))
        for name, _ in self.fixed:
            if name in PLANT_GEOMETRY_PARAMS:
                raise TuningProblemError("plant geometry comes from the plant profile, not a study's fixed "
                                         "values", field=f"fixed.{name}")
            spec.check_parameter_name(name, f"fixed.{name}")
            if name in self.space.names:
                raise TuningProblemError("is also in the search space", field=f"fixed.{name}")
        searched_k = SCALE_PARAM in self.space.names
        if searched_k and self.scale is not None:
            raise TuningProblemError("must be None when 'k' is in the search space (AT1-style)",
                                     field="scale")
        if not searched_k:
            s = self.scale
            if isinstance(s, bool) or not isinstance(s, (int, float)) or not (math.isfinite(s) and s > 0):
                raise TuningProblemError(f"fixed outer scale k must be a positive number, got {s!r}",
                                         field="scale")
            object.__setattr__(self, "scale", float(s))
        if self.scale_criterion is None:
            chosen = (criteria.get_profile(self.criteria).scale_criterion if searched_k
                      else FIXED_K_SCALE_CRITERION)
            object.__setattr__(self, "scale_criterion", chosen)
        if self.scale_criterion not in SCALE_CRITERIA:
            raise TuningProblemError(f"must be one of {_names(SCALE_CRITERIA)}, "
                                     f"got {self.scale_criterion!r}", field="scale_criterion")
        object.__setattr__(self, "assumptions", tuple(self.assumptions))

    @property
    def tunes_scale(self) -> bool:
        """True when the outer scale k is searched (AT1-style) rather than fixed."""
        return SCALE_PARAM in self.space.names

    def split(self, params: Mapping[str, Any]) -> tuple[dict[str, Any], float]:
        """(MCA parameter overrides, outer scale k) for a candidate ``params`` of the search space."""
        values = dict(self.fixed)
        values.update({k: v for k, v in params.items() if k != SCALE_PARAM})
        k = params[SCALE_PARAM] if self.tunes_scale else self.scale
        return values, float(k)

    def mca_params(self, params: Mapping[str, Any], spec: MCASpec | None = None) -> tuple[Any, float]:
        """(MCA parameter object, k): base preset with fixed values and ``params`` applied."""
        spec = get_mca(self.mca) if spec is None else spec
        values, k = self.split(params)
        return make_params(spec.params_type, values, base=spec.preset(self.base_preset),
                           where=f"{spec.name} params"), k


def preset_start_point(problem: TuningProblem) -> dict[str, float]:
    """The base preset's values of the searched parameters, clipped into their ranges.

    A study enqueues it as its first candidate (SPEC §6 step 1: "or an enqueued start point"),
    so tuning starts from the MCA's tuned default instead of a random point; a searched outer
    scale k starts at its lower bound.
    """
    spec = get_mca(problem.mca)
    base = spec.preset(problem.base_preset)
    out = {}
    for p in problem.space.params:
        v = p.low if p.name == SCALE_PARAM else float(getattr(base, p.name))
        out[p.name] = min(max(v, p.low), p.high)
    return out


@dataclass(frozen=True)
class ProblemContext:
    """The resolved, read-only objects one problem needs in a worker process."""

    spec: MCASpec
    track: Track
    plant: PlantProfile
    profile: CriteriaProfile
    base: Any


def study_profile(name: str, scale_criterion: str | None) -> CriteriaProfile:
    """The criteria profile ``name`` with C4*/J_sc judging ``scale_criterion`` (None: the profile's own).

    Switching it is an override, so it is listed in the profile's assumptions.
    """
    prof = criteria.get_profile(name)
    if scale_criterion is None or scale_criterion == prof.scale_criterion:
        return prof
    return prof.with_overrides(scale_criterion=scale_criterion)


@lru_cache(maxsize=CONTEXT_CACHE_SIZE)
def _context(mca: str, track: str, track_csv: str | None, plant: PlantProfile | None, profile: str,
             base_preset: str, scale_criterion: str | None = None) -> ProblemContext:
    spec = get_mca(mca)
    return ProblemContext(spec=spec, track=resolve_track(track, track_csv),
                          plant=load_plant_profile() if plant is None else plant,
                          profile=study_profile(profile, scale_criterion), base=spec.preset(base_preset))


def problem_context(problem: TuningProblem) -> ProblemContext:
    """The cached :class:`ProblemContext` of ``problem`` (resolved once per process)."""
    return _context(problem.mca, problem.track, problem.track_csv, problem.plant, problem.criteria,
                    problem.base_preset, problem.scale_criterion)


def clear_context_cache() -> None:
    """Drop every cached :class:`ProblemContext` of this process."""
    _context.cache_clear()


@dataclass(frozen=True)
class Evaluation:
    """The scores of one parameter set (one trial's payload, SPEC §7 trial columns).

    ``params`` are the searched values as evaluated; ``k`` the outer scale used;
    ``penalties`` {J_P, J_fsh, J_omega, J_omega_dot, J_sc, J_tr, J_Wo}.  For a failed
    evaluation the scores are NaN / None and ``error`` holds the reason.
    """

    params: dict[str, float]
    cost: float
    feasible: bool
    MF: int | None
    G: tuple[int, int, int, int] | None
    penalties: dict[str, float]
    k: float
    k_S: float
    k_a: float
    e_f_sh: float
    status: str
    error: str | None
    runtime_s: float
    k_S1: float = math.nan
    """k_S1 = k_S/k, what the MCA itself adds to the outer scale (eq. 5.15)."""
    rides: tuple[tuple[str, Evaluation], ...] = ()
    """The per-ride evaluations an aggregate was folded from (``tuner.ride_set.combine``); () for one ride."""
    drivable: bool | None = None
    """The robot can drive the ride (KRSS check, ``mcas.plant.robot_check``); None when not evaluated."""
    drivable_required: bool = True
    """The plant profile's ``require_drivable``: an undrivable ride is infeasible whatever its G1."""

    @property
    def ok(self) -> bool:
        """True for a successful evaluation with a finite cost."""
        return self.status == "ok" and math.isfinite(self.cost)

    def as_dict(self) -> dict[str, Any]:
        return {"params": dict(self.params), "cost": self.cost, "feasible": self.feasible, "MF": self.MF,
                "G": None if self.G is None else list(self.G), "penalties": dict(self.penalties),
                "k": self.k, "k_S": self.k_S, "k_S1": self.k_S1, "k_a": self.k_a, "e_f_sh": self.e_f_sh,
                "status": self.status, "error": self.error, "runtime_s": self.runtime_s,
                "drivable": self.drivable,
                **({"rides": [{"track": n, **ev.as_dict()} for n, ev in self.rides]} if self.rides else {})}


def failed_evaluation(params: Mapping[str, Any], error: str, k: float = math.nan,
                      runtime_s: float = 0.0) -> Evaluation:
    """An evaluation that did not produce scores, with its reason."""
    nan = math.nan
    return Evaluation(params=dict(params), cost=nan, feasible=False, MF=None, G=None, penalties={}, k=k,
                      k_S=nan, k_a=nan, e_f_sh=nan, status="failed", error=str(error), runtime_s=runtime_s)


def interrupt_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The ``KeyboardInterrupt`` an exception stands for, if any.

    A Ctrl-C or SIGTERM that lands while a compiled function hands back its result comes out as
    ``SystemError: ... returned a result with an exception set`` with the interrupt as its cause.
    That is a stop of the run, not a failure of the candidate: stored as a failed trial it would
    make the resumed run differ from an uninterrupted one.
    """
    seen: set[int] = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        if isinstance(link, KeyboardInterrupt):
            return link
        seen.add(id(link))
        link = link.__cause__ or link.__context__
    return None


def evaluate(problem: TuningProblem, params: Mapping[str, Any]) -> Evaluation:
    """Simulate and score one candidate: F = Σ w_k·J_k (eq. 5.18), feasible = G1 (eq. 5.16) and drivable.

    Pure (same inputs → same scores) and never raising: every failure is returned as
    ``status="failed"`` with ``"<ExceptionType>: <message>"`` as its reason.
    """
    t0 = time.perf_counter()
    params = dict(params)
    k = math.nan
    try:
        ctx = problem_context(problem)
        values, k = problem.split(params)
        mca_params = make_params(ctx.spec.params_type, values, base=ctx.base, where=f"{ctx.spec.name} params")
        motion = simulate_ride(ctx.spec, mca_params, ctx.track, k, ctx.plant)
        report = criteria.evaluate(motion, ctx.profile)
        pen = report.penalties.as_dict()
        cost = weighted_cost(problem.weights, pen, report.MF, report.quantities.k_S, report.violation)
    except Exception as exc:  # noqa: BLE001 - a failing evaluation becomes a failed trial
        interrupt = interrupt_behind(exc)
        if interrupt is not None:
            raise interrupt from None
        return failed_evaluation(params, f"{type(exc).__name__}: {exc}", k, time.perf_counter() - t0)
    runtime = time.perf_counter() - t0
    if math.isnan(cost):
        bad = [name for name, v in pen.items() if math.isnan(v)]
        return failed_evaluation(params, f"cost is NaN (NaN penalties: {bad})", k, runtime)
    q = report.quantities
    robot = motion.robot
    return Evaluation(params=params, cost=float(cost), feasible=bool(report.G[0]) and not robot.blocks,
                      MF=int(report.MF), G=tuple(int(g) for g in report.G),
                      penalties={n: float(v) for n, v in pen.items()},
                      k=float(k), k_S=float(q.k_S), k_a=float(q.k_a), e_f_sh=float(q.e_f_sh),
                      status="ok", error=None, runtime_s=runtime, k_S1=float(q.k_S1),
                      drivable=robot.feasible, drivable_required=robot.required)
