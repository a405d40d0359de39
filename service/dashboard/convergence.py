"""Convergence of a study: the incumbent's cost F (eq. 5.18) and MF (eq. 5.17) vs evaluations.

The incumbent after n evaluations is the best of trials 0 … n−1 by the feasibility-first
ranking the runner uses (``tuner.sampler.rank_key``: feasible < infeasible < failed, then
cost, ties by the lower trial number); its MF is the MF the study reports as best.  The
running maximum of MF is returned as well (the best level reached by any trial so far).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mcas.errors import McatuneError


class TrialDataError(McatuneError):
    """A malformed trial row; the message names the row and the field."""


@dataclass(frozen=True)
class Convergence:
    """Per evaluation n = 1 … N (trial number order): trial and incumbent values; NaN = none."""

    evaluations: np.ndarray
    cost: np.ndarray
    MF: np.ndarray
    incumbent_number: np.ndarray
    best_cost: np.ndarray
    best_MF: np.ndarray
    max_MF: np.ndarray

    def as_dict(self) -> dict[str, Any]:
        def nan_none(a: np.ndarray) -> list[float | None]:
            return [None if not np.isfinite(v) else float(v) for v in a]

        return {"evaluations": self.evaluations.tolist(), "cost": nan_none(self.cost),
                "MF": nan_none(self.MF),
                "incumbent_number": self.incumbent_number.tolist(), "best_cost": nan_none(self.best_cost),
                "best_MF": nan_none(self.best_MF), "max_MF": nan_none(self.max_MF)}


def _column(trials: Sequence[Mapping[str, Any]], name: str, default: Any = None) -> list[Any]:
    try:
        return [row.get(name, default) for row in trials]
    except AttributeError:
        bad = next(i for i, row in enumerate(trials) if not isinstance(row, Mapping))
        raise TrialDataError(f"expected a mapping, got {type(trials[bad]).__name__}",
                             field=f"trials[{bad}]") from None


def _floats(values: list[Any], name: str) -> np.ndarray:
    cells = [np.nan if v is None else v for v in values]
    try:
        return np.asarray(cells, dtype=float).reshape(len(cells))
    except (TypeError, ValueError):
        for i, v in enumerate(cells):  # only to name the offending row
            if isinstance(v, str) or not np.isscalar(v):
                raise TrialDataError(f"expected a number or null, got {v!r}",
                                     field=f"trials[{i}].{name}") from None
        raise


def convergence(trials: Sequence[Mapping[str, Any]]) -> Convergence:
    """Incumbent curves of ``trials`` (rows of ``GET /api/studies/{id}/trials``, any order)."""
    number = _floats(_column(trials, "number"), "number")
    if np.isnan(number).any():
        raise TrialDataError(f"trials[{int(np.flatnonzero(np.isnan(number))[0])}].number: missing")
    order = np.argsort(number, kind="stable")
    cost = _floats(_column(trials, "cost"), "cost")[order]
    mf = _floats(_column(trials, "MF"), "MF")[order]
    ok = (np.asarray(_column(trials, "status", "ok"), dtype=object)[order] == "ok") & np.isfinite(cost)
    feasible = np.asarray([bool(v) for v in _column(trials, "feasible", False)])[order]
    number = number[order]
    cls = np.where(ok, np.where(feasible, 0, 1), 2)
    # rank of every trial in the total order (class, cost, number); the incumbent is the running min
    by_rank = np.lexsort((number, np.where(ok, cost, np.inf), cls))
    rank = np.empty_like(by_rank)
    rank[by_rank] = np.arange(by_rank.size)
    incumbent = by_rank[np.minimum.accumulate(rank)]
    inc_ok = ok[incumbent]
    best_cost = np.where(inc_ok, cost[incumbent], np.nan)
    best_mf = np.where(inc_ok, mf[incumbent], np.nan)
    max_mf = np.fmax.accumulate(np.where(ok, mf, np.nan))
    return Convergence(evaluations=np.arange(1, number.size + 1), cost=np.where(ok, cost, np.nan), MF=mf,
                       incumbent_number=number[incumbent].astype(int), best_cost=best_cost, best_MF=best_mf,
                       max_MF=max_mf)
