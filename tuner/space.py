"""Search space: named, bounded parameters and the normalised unit cube (SPEC §6).

MVMO works in x ∈ [0, 1]^D with x = (X − lb)/(ub − lb) (Erlich et al. 2010, the
"normalised" variables of thesis 5.5.1); log-scaled variables are normalised in
log space, x = (ln X − ln lb)/(ln ub − ln lb), and integer variables are rounded
to the nearest integer when mapped back (and snapped to that integer's unit
coordinate so an optimiser's archive holds the point that was really evaluated).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from mcas.errors import McatuneError, names

UNIT_TOLERANCE = 1e-9
"""How far outside [0, 1] a unit coordinate may stray (round-off) before it is an error."""


BOUND_TOLERANCE = 1e-3
"""A value is *on a bound* when its unit coordinate is within this of 0 or 1 (0.1 % of the range; of
the log range for a log variable): MVMO's boundary snap puts a variable exactly there, so a best
trial resting on one says the optimum may lie outside the range (mcatune decision)."""


class SearchSpaceError(McatuneError):
    """Invalid parameter definition or parameter values; the message names the parameter."""


@dataclass(frozen=True)
class Param:
    """One tuned parameter with bounds [low, high], optionally log-scaled and/or integer."""

    name: str
    low: float
    high: float
    log: bool = False
    integer: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise SearchSpaceError(f"Param.name must be a non-empty string, got {self.name!r}")
        for field_name in ("low", "high"):
            value = getattr(self, field_name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SearchSpaceError(
                    f"param {self.name!r}: {field_name} must be a finite number, got {value!r}"
                )
        if not self.low < self.high:
            raise SearchSpaceError(f"param {self.name!r}: low ({self.low}) must be < high ({self.high})")
        if self.log and self.low <= 0:
            raise SearchSpaceError(f"param {self.name!r}: log scale needs low > 0, got low={self.low}")
        if self.integer and (self.low != round(self.low) or self.high != round(self.high)):
            raise SearchSpaceError(
                f"param {self.name!r}: integer parameter needs integer bounds, got [{self.low}, {self.high}]"
            )

    @property
    def _span(self) -> tuple[float, float]:
        if self.log:
            return math.log(self.low), math.log(self.high)
        return float(self.low), float(self.high)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "low": self.low, "high": self.high, "log": self.log,
                "integer": self.integer}


@dataclass(frozen=True)
class SearchSpace:
    """An ordered tuple of parameters; the order fixes the axes of the unit cube."""

    params: tuple[Param, ...]

    def __post_init__(self) -> None:
        params = tuple(self.params)
        object.__setattr__(self, "params", params)
        if not params:
            raise SearchSpaceError("SearchSpace.params must hold at least one Param")
        seen: set[str] = set()
        for p in params:
            if not isinstance(p, Param):
                raise SearchSpaceError(f"expected Param, got {type(p).__name__} ({p!r})",
                                       field="SearchSpace.params")
            if p.name in seen:
                raise SearchSpaceError(f"param {p.name!r}: duplicate parameter name")
            seen.add(p.name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    @property
    def dim(self) -> int:
        return len(self.params)

    @cached_property
    def _cached_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        lo, hi = np.array([p._span for p in self.params], dtype=float).T
        is_log = np.array([p.log for p in self.params])
        is_int = np.array([p.integer for p in self.params])
        for a in (lo, hi, is_log, is_int):
            a.setflags(write=False)
        return lo, hi, is_log, is_int

    def _bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(lo, hi, is_log, is_int) in unit-cube span order (computed once per space, read-only)."""
        return self._cached_bounds

    @cached_property
    def _any_integer(self) -> bool:
        return any(p.integer for p in self.params)

    def values_array(self, values: Mapping[str, Any]) -> np.ndarray:
        """Parameter values in axis order as a float array (checks names, not bounds)."""
        missing = [n for n in self.names if n not in values]
        if missing:
            raise SearchSpaceError(f"param {missing[0]!r}: missing from values (missing: {missing})")
        extra = sorted(set(values) - set(self.names))
        if extra:
            raise SearchSpaceError(f"param {extra[0]!r}: not in the search space (unknown: {names(extra)})")
        out = np.empty(self.dim)
        for i, p in enumerate(self.params):
            v = values[p.name]
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise SearchSpaceError(f"param {p.name!r}: value must be a number, got {v!r}")
            out[i] = float(v)
        return out

    def to_unit(self, values: Mapping[str, Any]) -> np.ndarray:
        """Normalise parameter values to x ∈ [0, 1]^D (log variables in log space)."""
        X = self.values_array(values)
        for p, v in zip(self.params, X, strict=True):
            if not (math.isfinite(v) and p.low <= v <= p.high):
                raise SearchSpaceError(f"param {p.name!r}: value {v!r} outside [{p.low}, {p.high}]")
        lo, hi, is_log, _ = self._bounds()
        X = np.where(is_log, np.log(np.where(is_log, X, 1.0)), X)
        return np.clip((X - lo) / (hi - lo), 0.0, 1.0)

    def bound_hits(self, values: Mapping[str, Any],
                   tol: float = BOUND_TOLERANCE) -> tuple[tuple[Param, str], ...]:
        """(parameter, ``"low"`` or ``"high"``) of each value of ``values`` (others ignored) whose unit
        coordinate is within ``tol`` of 0 or 1 (:data:`BOUND_TOLERANCE`); values outside the range count
        as on the nearer bound."""
        hits = []
        for p in self.params:
            v = values.get(p.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                continue
            a, b = p._span
            x = ((math.log(v) if v > 0 else -math.inf) if p.log else float(v)) - a
            x /= b - a
            if x <= tol:
                hits.append((p, "low"))
            elif x >= 1.0 - tol:
                hits.append((p, "high"))
        return tuple(hits)

    def _check_unit(self, x: Any) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.dim,):
            raise SearchSpaceError(f"unit vector x must have shape ({self.dim},), got {x.shape}")
        lo_x, hi_x = x.min(), x.max()  # NaN propagates into both
        if lo_x >= 0.0 and hi_x <= 1.0:
            return x
        bad = ~np.isfinite(x) | (x < -UNIT_TOLERANCE) | (x > 1 + UNIT_TOLERANCE)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise SearchSpaceError(
                f"param {self.params[i].name!r}: unit coordinate x[{i}]={x[i]!r} outside [0, 1]"
            )
        return np.clip(x, 0.0, 1.0)

    def from_unit(self, x: Any) -> dict[str, float | int]:
        """Map x ∈ [0, 1]^D back to parameter values (integers rounded, python scalars)."""
        return self._values(self._unit_list(x))

    def snap(self, x: Any) -> np.ndarray:
        """The unit vector of the point actually evaluated: integer axes snapped to their integer."""
        return np.array(self.unit_point(x)[0])

    def unit_point(self, x: Any) -> tuple[tuple[float, ...], dict[str, float | int]]:
        """(snapped unit coordinates, parameter values) of the point evaluated for unit vector ``x``.

        The per-candidate hot path of every sampler: plain Python on the axes, since D is small.
        """
        xl = self._unit_list(x)
        values = self._values(xl)
        if self._any_integer:
            for j, (name, _, _, a, width, log, integer) in enumerate(self._axes):
                if integer:
                    v = values[name]
                    xl[j] = min(max(((math.log(v) if log else v) - a) / width, 0.0), 1.0)
        return tuple(xl), values

    @cached_property
    def _axes(self) -> tuple[tuple[str, float, float, float, float, bool, bool], ...]:
        """Per axis (name, low, high, span start a, span width, log, integer)."""
        return tuple((p.name, p.low, p.high, p._span[0], p._span[1] - p._span[0], p.log, p.integer)
                     for p in self.params)

    def _unit_list(self, x: Any) -> list[float]:
        """``x`` as a list of unit coordinates; round-off just outside [0, 1] is clipped."""
        if isinstance(x, np.ndarray):
            xl = x.tolist() if x.shape == (self.dim,) else []  # any other shape: the error below
        else:
            try:
                xl = [float(v) for v in x]
            except (TypeError, ValueError):
                xl = []
        if len(xl) == self.dim:
            total = sum(xl)
            if total == total and min(xl) >= 0.0 and max(xl) <= 1.0:  # total != total: a NaN
                return xl
        return self._check_unit(x).tolist()

    def _values(self, xl: list[float]) -> dict[str, float | int]:
        out: dict[str, float | int] = {}
        for (name, low, high, a, width, log, integer), xi in zip(self._axes, xl, strict=True):
            if xi <= 0.0:
                v = low
            elif xi >= 1.0:
                v = high
            else:
                v = a + xi * width
                v = min(max(math.exp(v) if log else v, low), high)
            out[name] = int(round(v)) if integer else v
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"params": [p.to_dict() for p in self.params]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SearchSpace:
        if not isinstance(data, Mapping) or "params" not in data:
            raise SearchSpaceError("expected a mapping with key 'params'", field="SearchSpace.from_dict")
        params = []
        for i, entry in enumerate(data["params"]):
            if not isinstance(entry, Mapping):
                raise SearchSpaceError(f"expected a mapping, got {entry!r}", field=f"params[{i}]")
            unknown = sorted(set(entry) - {"name", "low", "high", "log", "integer"})
            if unknown:
                raise SearchSpaceError(f"params[{i}] ({entry.get('name')!r}): unknown keys {unknown}")
            for key in ("name", "low", "high"):
                if key not in entry:
                    raise SearchSpaceError(f"params[{i}] ({entry.get('name')!r}): missing key {key!r}")
            params.append(Param(**entry))
        return cls(tuple(params))
