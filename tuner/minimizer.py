"""``tuner.minimize``: the project's samplers on a plain function of a vector, in scipy.optimize's shape.

    res = tuner.minimize(fun, [(-5, 5)] * 4, budget=400, seed=1)   # MVMO (the default sampler)
    res.x, res.fun, res.nfev, res.message

The bounds become a :class:`~tuner.space.SearchSpace` of linear axes ``x0 … x{D-1}``; the sampler
(any name of :data:`tuner.samplers.SAMPLER_NAMES`) is asked and told batch by batch, so
``minimize`` evaluates exactly the points the sampler proposes (:func:`tuner.samplers.optimize`'s loop).
A non-finite value is a failed trial (never the best; MVMO leaves it out of its archive); an
exception in ``fun`` propagates, as in scipy.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.optimize import Bounds, OptimizeResult

from mcas.errors import FieldError
from tuner.sampler import Candidate, Trial, ask_batches, best_trial
from tuner.samplers import DEFAULT_SAMPLER, make_sampler
from tuner.space import Param, SearchSpace


def minimize(
    fun: Callable[..., Any],
    bounds: Bounds | Sequence[tuple[float, float]],
    budget: int,
    seed: int | None = None,
    sampler: str = DEFAULT_SAMPLER,
    x0: Sequence[float] | None = None,
    args: tuple = (),
    vectorized: bool = False,
    batch_size: int = 1,
    options: dict[str, Any] | None = None,
) -> OptimizeResult:
    """Minimise ``fun(x, *args)`` over the box ``bounds`` with ``budget`` evaluations.

    ``x0`` is evaluated first (the sampler's start point).  ``vectorized=True``: ``fun`` receives
    all ``batch_size`` points of a batch at once as an array of shape (D, S) and returns S values
    (scipy's ``differential_evolution`` convention); a batch is asked from one sampler snapshot
    (``batch_size=1``, the default, is the sequential algorithm).  ``options`` go to the sampler
    (e.g. MVMO settings).  Returns an ``OptimizeResult`` with ``x``, ``fun``, ``nfev``, ``nit``
    (batches), ``success``, ``status`` (0 done, 1 no finite value), ``message`` and ``assumptions``.
    """
    space = _space_of(bounds)
    smp = make_sampler(sampler, space, budget, seed, **dict(options or {}))
    if x0 is not None:
        smp.enqueue(dict(zip(space.names, _vector(x0, space.dim, "x0").tolist(), strict=True)))
    names = space.names

    def point(c: Candidate) -> np.ndarray:
        return np.array([c.params[n] for n in names], dtype=float)

    trials: list[Trial] = []
    nit = 0
    for batch in ask_batches(smp, batch_size, "minimize"):
        if vectorized:
            values = np.asarray(fun(np.stack([point(c) for c in batch], axis=1), *args), dtype=float)
            if values.shape != (len(batch),):
                raise FieldError("fun", f"vectorized: must return shape ({len(batch)},), got {values.shape}")
        else:
            values = np.array([float(fun(point(c), *args)) for c in batch])
        results = [c.result(v) if math.isfinite(v) else c.failed(f"non-finite value {v!r}")
                   for c, v in zip(batch, values.tolist(), strict=True)]
        smp.tell(results)
        trials.extend(results)
        nit += 1
    best = best_trial(trials)
    nfev, assumptions = len(trials), smp.assumptions
    if best is None or not best.ok:
        return OptimizeResult(x=None, fun=math.inf, nfev=nfev, nit=nit, success=False, status=1,
                              message="no evaluation returned a finite value", assumptions=assumptions)
    return OptimizeResult(x=np.array([best.params[n] for n in names], dtype=float), fun=best.cost, nfev=nfev,
                          nit=nit, success=True, status=0,
                          message=f"{sampler}: budget of {nfev} evaluations spent", assumptions=assumptions)


def _vector(v: Any, dim: int, field: str) -> np.ndarray:
    arr = np.asarray(v, dtype=float)
    if arr.shape != (dim,):
        raise FieldError(field, f"must have {dim} entries (one per bound), got shape {arr.shape}")
    return arr


def _space_of(bounds: Bounds | Sequence[tuple[float, float]]) -> SearchSpace:
    """Axes x0 … x{D-1} from scipy ``Bounds`` or (low, high) pairs (all finite, low < high)."""
    if isinstance(bounds, Bounds):
        lb, ub = np.broadcast_arrays(np.asarray(bounds.lb, dtype=float), np.asarray(bounds.ub, dtype=float))
        pairs = list(zip(np.atleast_1d(lb).tolist(), np.atleast_1d(ub).tolist(), strict=True))
    else:
        pairs = [tuple(b) for b in bounds]
    if not pairs:
        raise FieldError("bounds", "needs at least one (low, high) pair")
    for i, pair in enumerate(pairs):
        finite = len(pair) == 2 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in pair)
        if not finite or not pair[0] < pair[1]:
            raise FieldError(f"bounds.{i}", f"must be a finite pair low < high, got {pair!r}")
    return SearchSpace(tuple(Param(f"x{i}", float(lo), float(hi)) for i, (lo, hi) in enumerate(pairs)))
