"""One trial record from the tuner to the store to the API: :class:`StoredTrial`, a row of the
``trial`` table (SPEC §7), with its feasibility-first rank (``tuner.sampler.rank_key``).

The runner builds it from a tuner evaluation (:meth:`StoredTrial.of`), the store writes and
reads its fields, ``GET /api/studies/{id}/trials`` answers with it, and :func:`best_trial`
is the one ranking of stored trials (feasible < infeasible < failed, then cost, then number).
A ride-set study's trial carries the aggregate in those fields and each ride's scores in
``rides`` (:class:`RideResult`, the ``trial.rides`` JSON column); a single-track trial has none.
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Iterable, Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

from studies.schema import PENALTY_COLUMNS
from tuner.sampler import rank_key


def _finite(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


class RideResult(BaseModel):
    """One ride of a ride-set trial: its cost, feasibility, MF with the G1-G4 bits and scale factors."""

    model_config = ConfigDict(frozen=True, extra="ignore")

    track: str
    status: Literal["ok", "failed"]
    error: str | None = None
    cost: float | None = None
    feasible: bool = False
    MF: int | None = None
    G: list[int] | None = None
    k_S: float | None = None
    k_a: float | None = None
    e_f_sh: float | None = None
    drivable: bool | None = None

    @classmethod
    def of(cls, track: str, ev: Any) -> RideResult:
        """The record of one ride's :class:`~tuner.cost.Evaluation` (non-finite numbers as null)."""
        return cls(track=track, status=ev.status, error=ev.error, cost=_finite(ev.cost), feasible=ev.feasible,
                   MF=ev.MF, G=None if ev.G is None else list(ev.G), k_S=_finite(ev.k_S),
                   k_a=_finite(ev.k_a), e_f_sh=_finite(ev.e_f_sh), drivable=ev.drivable)


class StoredTrial(BaseModel):
    """One evaluated candidate: its parameters, cost F (eq. 5.18), MF with the G1-G4 bits, the
    penalties J_k, the scale factors k_S, k_a, e*_f,sh, whether the robot can drive it, its runtime,
    status and error; of a ride
    set, those of the aggregate and each ride's in ``rides`` (None for a single-track study)."""

    model_config = ConfigDict(frozen=True, extra="ignore")

    number: int
    params: dict[str, Any]
    status: Literal["ok", "failed"]
    error: str | None = None
    cost: float | None = None
    feasible: bool = False
    MF: int | None = None
    G1: int | None = None
    G2: int | None = None
    G3: int | None = None
    G4: int | None = None
    J_P: float | None = None
    J_fsh: float | None = None
    J_omega: float | None = None
    J_omega_dot: float | None = None
    J_sc: float | None = None
    J_tr: float | None = None
    J_Wo: float | None = None
    k_S: float | None = None
    k_a: float | None = None
    e_f_sh: float | None = None
    runtime_s: float | None = None
    rides: list[RideResult] | None = None
    drivable: bool | None = None
    """The robot can drive the ride (every ride of a set); None for failed or older trials."""
    batch: int | None = None
    created_at: dt.datetime | None = None

    @classmethod
    def of(cls, number: int, ev: Any) -> StoredTrial:
        """The record of a tuner :class:`~tuner.cost.Evaluation` (non-finite numbers stored as null)."""
        G = ev.G or (None, None, None, None)
        return cls(number=number, params=dict(ev.params), status=ev.status, error=ev.error,
                   cost=_finite(ev.cost), feasible=ev.feasible, MF=ev.MF, G1=G[0], G2=G[1], G3=G[2],
                   G4=G[3], k_S=_finite(ev.k_S), k_a=_finite(ev.k_a), e_f_sh=_finite(ev.e_f_sh),
                   runtime_s=_finite(ev.runtime_s), drivable=ev.drivable,
                   rides=[RideResult.of(n, r) for n, r in ev.rides] if ev.rides else None,
                   **{name: _finite(ev.penalties.get(name)) for name in PENALTY_COLUMNS})

    @property
    def rank(self) -> tuple[tuple[int, float], int]:
        """Feasibility-first key: (feasible < infeasible < failed, cost), then the trial number."""
        cost = self.cost if self.cost is not None else math.nan
        return rank_key(cost, self.feasible, self.status == "ok" and math.isfinite(cost)), self.number

    def row(self) -> dict[str, Any]:
        """The columns the store writes."""
        return self.model_dump(exclude={"batch", "created_at"})


def trial(row: Mapping[str, Any] | StoredTrial) -> StoredTrial:
    return row if isinstance(row, StoredTrial) else StoredTrial.model_validate(dict(row))


def best_trial(rows: Iterable[Mapping[str, Any] | StoredTrial]) -> StoredTrial | None:
    """The best of stored trials (feasibility first, then cost, then the lowest number); None if none."""
    records = [trial(r) for r in rows]
    return min(records, key=lambda t: t.rank) if records else None
