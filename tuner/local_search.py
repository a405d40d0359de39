"""MVMO-SH's optional local search in ask/tell form (SPEC §6; Rueda & Erlich 2013, "local search").

Rueda & Erlich hand the swarm's best to MATLAB's ``fmincon`` (interior point, finite
differences) for the rest of the budget.  Here the same role is played by scipy's
bounded quasi-Newton L-BFGS-B on the unit cube with forward-difference gradients
(step ``step``; a backward step at the upper bound).  scipy's minimisers are not
ask/tell, so the search is *replayed*: L-BFGS-B is deterministic given the function
values, so :meth:`LocalSearch.propose` re-runs it from ``x0`` over the values cached
so far and stops at the first point whose value is missing — that point and its D
gradient neighbours are what the search asks for next.  They stay queued until all are
issued, so there is one replay per gradient, not per point.  The state is the start
point, the cache and the queue, plain JSON, so a run resumes exactly.

The replays cost O(gradients²) L-BFGS-B steps per search (≈ 0.3 ms each, scipy 1.17):
nothing next to MCA simulations, tens of seconds for a 1000·D run on a microsecond
test function (docs/results/optimiser.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize

from tuner.sampler import rank_key

Point = tuple[float, ...]


class _Need(Exception):
    """Raised inside the replay: these points have no value yet."""

    def __init__(self, points: list[Point]) -> None:
        super().__init__(len(points))
        self.points = points


class _Stop(Exception):
    """Raised inside the replay: a value it needs failed, so the search ends."""


@dataclass(frozen=True)
class LocalSearch:
    """One local search: start point, evaluation cap, gradient step, results and pending points.

    ``values`` maps a point to (cost, feasible, ok); ``issued`` maps a pending trial number
    to the point it evaluates; ``queued`` are points the last replay asked for, not yet issued.
    """

    x0: Point
    max_evals: int
    step: float
    values: Mapping[Point, tuple[float, bool, bool]]
    issued: Mapping[int, Point]
    owner: int = 0
    queued: tuple[Point, ...] = ()

    @classmethod
    def start(cls, x0: Sequence[float], max_evals: int, step: float, owner: int = 0) -> LocalSearch:
        return cls(tuple(float(v) for v in x0), int(max_evals), float(step), {}, {}, int(owner))

    @property
    def spent(self) -> int:
        """Evaluations used or in flight."""
        return len(self.values) + len(self.issued)

    def issue(self, number: int, point: Point) -> LocalSearch:
        queued = list(self.queued)
        if point in queued:
            queued.remove(point)
        return replace(self, issued={**self.issued, int(number): point}, queued=tuple(queued))

    def owns(self, number: int) -> bool:
        return number in self.issued

    def record(self, number: int, cost: float, feasible: bool, ok: bool) -> LocalSearch:
        """Store the result of trial ``number`` (one of ours)."""
        issued = dict(self.issued)
        point = issued.pop(number)
        ok = bool(ok and math.isfinite(cost))
        return replace(self, values={**self.values, point: (float(cost), bool(feasible), ok)}, issued=issued)

    def propose(self) -> tuple[LocalSearch, list[Point], bool]:
        """(search, new points to evaluate next, finished); [] and not finished: waiting on pending points.

        The returned search keeps the points queued, so the next call does not replay.
        """
        if self.queued:
            return self, list(self.queued), False
        points, finished = self._replayed()
        return replace(self, queued=tuple(points)), points, finished

    def _replayed(self) -> tuple[list[Point], bool]:
        pending = set(self.issued.values())
        try:
            _replay(self)
        except _Need as need:
            new = [p for p in need.points if p not in pending]
            if new and self.spent + len(new) > self.max_evals:
                return [], not pending  # budget spent: finished once nothing is in flight
            return new, False
        except _Stop:
            pass  # a needed value failed: the search ends
        return [], not pending  # converged or stopped: finished once nothing is in flight

    def best(self) -> tuple[Point, float, bool] | None:
        """Best evaluated point, feasibility first (None before any success)."""
        good = [(rank_key(c, f), p) for p, (c, f, ok) in self.values.items() if ok]
        if not good:
            return None
        (flag, cost), point = min(good)
        return point, cost, flag == 0

    def to_dict(self) -> dict[str, Any]:
        return {"x0": list(self.x0), "max_evals": self.max_evals, "step": self.step, "owner": self.owner,
                "values": [[list(p), c, f, ok] for p, (c, f, ok) in self.values.items()],
                "issued": [[n, list(p)] for n, p in self.issued.items()],
                "queued": [list(p) for p in self.queued]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LocalSearch:
        values = {tuple(float(v) for v in p): (float(c), bool(f), bool(ok)) for p, c, f, ok in data["values"]}
        issued = {int(n): tuple(float(v) for v in p) for n, p in data["issued"]}
        queued = tuple(tuple(float(v) for v in p) for p in data["queued"])
        return cls(tuple(float(v) for v in data["x0"]), int(data["max_evals"]), float(data["step"]),
                   values, issued, int(data["owner"]), queued)


def gradient_points(x: Point, step: float) -> list[Point]:
    """x and its D forward-difference neighbours (backward where x_j + step > 1)."""
    out = [x]
    for j, xj in enumerate(x):
        moved = xj + step if xj + step <= 1.0 else xj - step
        out.append((*x[:j], moved, *x[j + 1:]))
    return out


def _replay(search: LocalSearch) -> None:
    """Run L-BFGS-B over the cached values; raises _Need at the first missing value."""
    values = search.values
    step = search.step

    def cost_and_gradient(x: np.ndarray) -> tuple[float, np.ndarray]:
        point = tuple(min(max(v, 0.0), 1.0) for v in x.tolist())
        points = gradient_points(point, step)
        missing = [p for p in points if p not in values]
        if missing:
            raise _Need(missing)
        results = [values[p] for p in points]
        if not all(ok for _, _, ok in results):
            raise _Stop
        f0 = results[0][0]
        grad = [(results[j + 1][0] - f0) / (points[j + 1][j] - point[j]) for j in range(len(point))]
        return f0, np.array(grad)

    dim = len(search.x0)
    minimize(cost_and_gradient, np.array(search.x0), jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * dim,
             options={"maxfun": 10 * search.max_evals, "maxiter": 10 * search.max_evals})
