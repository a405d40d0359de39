"""One parameter set, several rides: per-ride scores and a robust aggregate cost.

An MCA runs every ride a simulator shows, so a :class:`RideSet` scores a candidate on each of
its tracks with the one cost of :func:`tuner.cost.evaluate` (eq. 5.18 and its extensions) and
folds the per-ride costs with the aggregate the caller names:

- ``"worst"``: the largest per-ride cost (a minimax tune: no ride is given up);
- ``"mean"``: the mean per-ride cost;
- ``"q<p>"`` (e.g. ``"q0.75"``): the p-quantile of the per-ride costs (numpy's linear rule).

The aggregate :class:`~tuner.cost.Evaluation` is what a sampler ranks (so the best trial of a
study is the best aggregate): its cost is the aggregate, ``feasible`` holds when G1 holds on
every ride (the workspace and tilt bounds are safety limits, not averaged), ``MF`` and each bit
of ``G`` are the worst ride's (minimum), each penalty J_k is aggregated like the cost, and
k_S, k_a, e*_f,sh are those of the ride with the highest cost.  A ride that fails fails the
candidate, with the ride named in the reason.

:class:`RideSetBackend` wraps any backend so the existing tuning loop tunes a ride set: each
batch of candidates × rides goes out as one :meth:`~tuner.backends.Backend.map_many` call, so
rides and candidates run in parallel on the pool or Ray workers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mcas.errors import McatuneError
from mcas.errors import names as _names
from mcas.tracks import csv_snapshot
from tuner.backends import Backend
from tuner.cost import (
    PENALTY_KEYS,
    CostWeights,
    Evaluation,
    TuningProblem,
    TuningProblemError,
    failed_evaluation,
)

FEASIBILITY = ("every-ride", "mf")
"""How a ride set's candidate is feasible: G1 on every ride, or always (G1 through MF only)."""

AGGREGATES = ("worst", "mean", "q<p>")
"""Aggregate names: worst ride, mean, or a quantile ``q0.9`` with 0 < p < 1."""

RIDE_SET_ASSUMPTIONS = (
    "ride set: feasible = G1 and drivable on every ride (feasibility 'mf': drivable on every ride); "
    "drivable = every ride's; MF and each G bit = the worst ride's; J_k aggregated like "
    "the cost; k_S, k_a, e*_f,sh = those of the ride with the highest cost; a failed ride fails the "
    "candidate",
)


MF_FIRST_WEIGHTS = CostWeights(P=0, fsh=0, omega=0, omega_dot=0, sc=0, tr=0, Wo=0, MF=1000, MF_target=14,
                               violation=1)
"""Ride-set weights that rank by MF first: w_MF·max(0, 14 − MF) + w_violation·(summed relative excess).

The exponential penalties J_k = e^<x − x_lim>² − 1 of eq. 5.18 overflow on a sharp ride (1e26 on
the 50 km/h double lane change): in any aggregate that ride's penalty then decides alone and the
other rides' MF is traded away.  These weights drop them (G1 stays the hard constraint).  The
violation weight is 1, not the 100 of the single-ride ``default`` preset: summed over a set with a
sharp ride the excesses reach tens, and at 100 they would outweigh a ride gained at MF ≥ 14.
"""


def parse_aggregate(name: str) -> tuple[str, float | None]:
    """("worst" | "mean" | "quantile", p) from an aggregate name; the error lists the valid names."""
    if name in ("worst", "mean"):
        return name, None
    if isinstance(name, str) and name.startswith("q"):
        try:
            p = float(name[1:])
        except ValueError:
            p = math.nan
        if 0 < p < 1:
            return "quantile", p
    raise TuningProblemError(f"expected 'worst', 'mean' or a quantile 'q<p>' with 0 < p < 1 "
                             f"(e.g. 'q0.75'), got {name!r}", field="aggregate")


def aggregate(values: Sequence[float], name: str) -> float:
    """The named aggregate of per-ride values (inf stays inf: an overflowed ride is never averaged away)."""
    kind, p = parse_aggregate(name)
    x = np.asarray(values, dtype=float)
    if kind == "worst":
        return float(np.max(x))
    if np.isinf(x).any() and kind == "mean":
        return math.inf
    if kind == "mean":
        return float(np.mean(x))
    x = np.sort(x)
    h = (x.size - 1) * p  # numpy's linear rule, written out so that an inf neighbour gives inf, not NaN
    lo, hi = math.floor(h), math.ceil(h)
    if math.isinf(x[hi]) and (hi > lo or math.isinf(x[lo])):
        return math.inf
    return float(x[lo] + (h - lo) * (x[hi] - x[lo])) if hi > lo else float(x[lo])


@dataclass(frozen=True)
class RideSet:
    """A tuning problem scored on several rides: ``rides`` are (track name or CSV path, CSV text or None).

    ``problem`` fixes everything but the ride (MCA, space, weights, k, plant, criteria); its own
    ``track`` is not used.  ``scales`` (optional) scores every ride at each of these fixed outer
    scales k instead of the problem's one (a preset meant for several k); the items are then
    named ``ride@k``.  ``feasibility`` "every-ride" (default): a candidate is feasible when G1 holds on
    every ride and the robot can drive each, and the samplers rank feasible candidates first; "mf":
    every drivable candidate counts as feasible and G1 acts through MF alone (MF < 8 without it), so
    an MF-first cost can trade G1 on one ride against MF on the others instead of taking any
    G1-feasible candidate first.
    """

    problem: TuningProblem
    rides: tuple[tuple[str, str | None], ...]
    aggregate: str = "worst"
    scales: tuple[float, ...] = ()
    feasibility: str = "every-ride"

    def __post_init__(self) -> None:
        if not isinstance(self.problem, TuningProblem):
            raise TuningProblemError(f"expected a TuningProblem, got {type(self.problem).__name__}",
                                     field="problem")
        parse_aggregate(self.aggregate)
        if self.feasibility not in FEASIBILITY:
            raise TuningProblemError(f"expected one of {_names(FEASIBILITY)}, "
                                     f"got {self.feasibility!r}", field="feasibility")
        rides = tuple((str(name), csv) for name, csv in self.rides)
        if not rides:
            raise TuningProblemError("a ride set needs at least one track", field="tracks")
        names = [name for name, _ in rides]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise TuningProblemError(f"{dupes[0]!r} is listed twice", field="tracks")
        object.__setattr__(self, "rides", rides)
        scales = tuple(float(k) for k in self.scales)
        if scales and self.problem.tunes_scale:
            raise TuningProblemError("the problem searches the outer scale k; give no scales", field="scales")
        if any(not (math.isfinite(k) and k > 0) for k in scales) or len(set(scales)) < len(scales):
            raise TuningProblemError(f"expected distinct positive outer scales, got {list(scales)}",
                                     field="scales")
        object.__setattr__(self, "scales", scales)
        items = [(name, csv, k) for k in (scales or (self.problem.scale,)) for name, csv in rides]
        object.__setattr__(self, "_problems", tuple(
            dataclasses.replace(self.problem, track=name, track_csv=csv, scale=k) for name, csv, k in items))
        object.__setattr__(self, "_names", tuple(
            f"{name}@{k:g}" if scales else name for name, _, k in items))

    @classmethod
    def from_tracks(cls, problem: TuningProblem, tracks: Sequence[str], aggregate: str = "worst",
                    scales: Sequence[float] = (), feasibility: str = "every-ride") -> RideSet:
        """A ride set of built-in track names and CSV paths (each CSV file read once, here)."""
        rides = []
        for i, name in enumerate(tracks):
            try:
                rides.append((name, csv_snapshot(name)))
            except McatuneError as exc:
                raise exc.within(f"tracks.{i}") from None
        return cls(problem=problem, rides=tuple(rides), aggregate=aggregate, scales=tuple(scales),
                   feasibility=feasibility)

    @property
    def names(self) -> tuple[str, ...]:
        """The scored items: the ride names (``ride@k`` with several scales)."""
        return self._names  # type: ignore[attr-defined]

    @property
    def problems(self) -> tuple[TuningProblem, ...]:
        """One tuning problem per ride (the base problem with that ride's track)."""
        return self._problems  # type: ignore[attr-defined]

    @property
    def assumptions(self) -> tuple[str, ...]:
        at = f" at k = {', '.join(f'{k:g}' for k in self.scales)}" if self.scales else ""
        feasible = ("" if self.feasibility == "every-ride" else
                    "; feasibility 'mf': every candidate ranks as feasible, G1 acts through MF only")
        return (f"ride set: {len(self.rides)} rides ({', '.join(n for n, _ in self.rides)}){at}, aggregate "
                f"cost '{self.aggregate}'{feasible}", *RIDE_SET_ASSUMPTIONS)


@dataclass(frozen=True)
class RideSetEvaluation:
    """A candidate scored on every ride of a set: the aggregate and the per-ride evaluations."""

    aggregate: Evaluation
    rides: tuple[tuple[str, Evaluation], ...]

    def as_dict(self) -> dict[str, Any]:
        return {**self.aggregate.as_dict(),
                "rides": [{"track": name, **ev.as_dict()} for name, ev in self.rides]}


def combine(params: Mapping[str, Any], rides: Sequence[tuple[str, Evaluation]], how: str,
            feasibility: str = "every-ride") -> Evaluation:
    """The aggregate evaluation of one candidate from its per-ride evaluations (module docstring)."""
    runtime = sum(ev.runtime_s for _, ev in rides)
    k = next((ev.k for _, ev in rides if math.isfinite(ev.k)), math.nan)
    for name, ev in rides:
        if ev.status != "ok":
            return dataclasses.replace(failed_evaluation(params, f"ride {name}: {ev.error}", k, runtime),
                                       rides=tuple(rides))
    evs = [ev for _, ev in rides]
    costs = [ev.cost for ev in evs]
    worst = evs[int(np.argmax(costs))]
    G = tuple(min(ev.G[i] for ev in evs) for i in range(4)) if all(ev.G for ev in evs) else None
    penalties = {f"J_{key}": aggregate([ev.penalties[f"J_{key}"] for ev in evs], how) for key in PENALTY_KEYS}
    drivable = None if any(ev.drivable is None for ev in evs) else all(ev.drivable for ev in evs)
    blocked = any(ev.drivable is False and ev.drivable_required for ev in evs)
    return Evaluation(params=dict(params), cost=aggregate(costs, how),
                      feasible=not blocked if feasibility == "mf" else all(ev.feasible for ev in evs),
                      MF=min(ev.MF for ev in evs), G=G, penalties=penalties, k=k, k_S=worst.k_S,
                      k_a=worst.k_a, e_f_sh=worst.e_f_sh, status="ok", error=None, runtime_s=runtime,
                      rides=tuple(rides), drivable=drivable)


def evaluate_rides(ride_set: RideSet, params_list: Sequence[Mapping[str, Any]],
                   backend: Backend) -> list[RideSetEvaluation]:
    """Score each parameter set on every ride: all candidates × rides in one ``backend.map_many`` call."""
    n = len(ride_set.problems)
    items = [(r, dict(p)) for p in params_list for r in range(n)]
    evs = backend.map_many(ride_set.problems, items)
    out = []
    for j, params in enumerate(params_list):
        per_ride = tuple(zip(ride_set.names, evs[j * n:(j + 1) * n], strict=True))
        agg = combine(params, per_ride, ride_set.aggregate, ride_set.feasibility)
        out.append(RideSetEvaluation(aggregate=agg, rides=per_ride))
    return out


class RideSetBackend(Backend):
    """A backend that evaluates ``ride_set.problem`` candidates on every ride and returns the aggregates.

    Hand it to :func:`tuner.tuning.tune` with ``ride_set.problem``: the loop, the samplers and the
    ranking stay the same; ``inner`` does the work (rides × candidates in parallel).  ``close``
    closes ``inner`` only when ``own_inner``.
    """

    name = "ride-set"

    def __init__(self, ride_set: RideSet, inner: Backend, own_inner: bool = False) -> None:
        self.ride_set = ride_set
        self.inner = inner
        self.workers = inner.workers
        self.own_inner = own_inner

    def map(self, problem: TuningProblem, params_list: Sequence[Mapping[str, Any]]) -> list[Evaluation]:
        if problem != self.ride_set.problem:
            raise TuningProblemError("a RideSetBackend evaluates its ride set's problem only",
                                     field="problem")
        return [r.aggregate for r in evaluate_rides(self.ride_set, params_list, self.inner)]

    def close(self) -> None:
        if self.own_inner:
            self.inner.close()

    def describe(self) -> str:
        return f"{self.inner.describe()}, {len(self.ride_set.rides)} rides per candidate"


@dataclass(frozen=True)
class RideSetTuneResult:
    """A ride-set tune: the tuning loop's result (aggregate trials) and the best candidate per ride."""

    result: Any  # tuner.tuning.TuneResult
    best: RideSetEvaluation | None

    def as_dict(self) -> dict[str, Any]:
        r = self.result
        return {"best": None if self.best is None else self.best.as_dict(), "evaluations": r.evaluations,
                "budget": r.budget, "sampler": r.sampler, "seed": r.seed, "backend": r.backend,
                "wall_s": r.wall_s, "assumptions": list(r.assumptions)}


def tune_rides(ride_set: RideSet, backend: Backend, sampler: str = "mvmo", budget: int = 100,
               seed: int | None = None, sampler_options: Mapping[str, Any] | None = None,
               start_from_preset: bool = True, **tune_options: Any) -> RideSetTuneResult:
    """:func:`tuner.tuning.tune` on the ride set (``tune_options`` as there: batch_size, progress, ...),
    starting from the base preset like a study does (:func:`tuner.cost.preset_start_point`); the
    best aggregate is scored again on every ride (evaluation is pure: these are its trial's scores)."""
    from tuner.cost import preset_start_point
    from tuner.samplers import make_sampler
    from tuner.tuning import quiet_optuna, tune

    problem = dataclasses.replace(ride_set.problem,
                                  assumptions=(*ride_set.problem.assumptions, *ride_set.assumptions))
    rs = dataclasses.replace(ride_set, problem=problem)
    with quiet_optuna():
        smp = make_sampler(sampler, problem.space, budget, seed, **dict(sampler_options or {}))
    if start_from_preset:
        smp.enqueue(preset_start_point(problem))
    result = tune(problem, smp, backend=RideSetBackend(rs, backend), **tune_options)
    best = None
    if result.best is not None:
        best = evaluate_rides(rs, [result.best.evaluation.params], backend)[0]
    return RideSetTuneResult(result=result, best=best)
