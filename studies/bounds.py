"""Which searched parameters of a trial rest on a bound of the study's search range, and how to widen it.

A best trial with a parameter on its search bound may have a better optimum outside the range
(and a second seed lands on the same corner: the same cost).  :func:`bound_hits` names each such
parameter with the side it sits on and a widened range: one decade further for a log-scaled
variable, one range width further for a linear one, clipped to the parameter's admissible limits
(the outer scale k to (0, 1.5]).  The widened range is what ``mcatune tune --space NAME=LO:HI`` (the
API's ``"space": {NAME: {low, high, log}}``) takes; a bound that is already the admissible limit
gets none.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from typing import Any

from tuner.cost import SCALE_PARAM
from tuner.space import BOUND_TOLERANCE, Param

WIDEN_DECADES = 1.0
"""How far a widened log range reaches past the bound it replaces (decades; mcatune decision)."""


def _limits(mca: str) -> dict[str, tuple[float, float]]:
    from mcas.registry import get_mca
    from studies.config import MAX_SCALE

    out = {f["name"]: (float(f["limits"][0]), float(f["limits"][1])) for f in get_mca(mca).schema()}
    out[SCALE_PARAM] = (0.0, float(MAX_SCALE))
    return out


def widened(p: Param, side: str, limits: tuple[float, float]) -> tuple[float, float] | None:
    """[low, high] of ``p`` pushed past its ``side`` bound (module docstring), or None at the limit."""
    lim_lo, lim_hi = limits
    if side == "low":
        low = max(p.low / 10.0 ** WIDEN_DECADES if p.log else p.low - (p.high - p.low), lim_lo)
        return None if low >= p.low or (p.log and low <= 0) else (low, p.high)
    high = min(p.high * 10.0 ** WIDEN_DECADES if p.log else p.high + (p.high - p.low), lim_hi)
    return None if high <= p.high else (p.low, high)


def space_option(name: str, rng: tuple[float, float]) -> str:
    """The ``--space`` value of a range, ``NAME=LO:HI`` (the CLI keeps the preset's log/linear scaling)."""
    return f"{name}={rng[0]:.4g}:{rng[1]:.4g}"


def range_sources(mca: str, preset: str, overridden: Collection[str] = ()) -> dict[str, str]:
    """Where each search range of a tuning preset comes from: the preset's ``source`` (a thesis table,
    e.g. Tab. 5.13 AT1, or the mcatune default), with the range the thesis prints when the preset maps
    it to another normalisation; ``--space`` for the ``overridden`` names."""
    from tuner.presets import load_tuning_preset

    p = load_tuning_preset(mca, preset)
    printed = dict(p.thesis_ranges)
    out = {}
    for param in p.space.params:
        extra = (f", printed [{printed[param.name][0]:g}, {printed[param.name][1]:g}] in the thesis's "
                 "normalisation" if param.name in printed else "")
        out[param.name] = f"{p.source or f'preset {p.name}'}{extra}"
    return {**out, **{name: "--space (the study's own range)" for name in overridden}}


def bound_hits(config: Mapping[str, Any], params: Mapping[str, Any],
               tol: float = BOUND_TOLERANCE) -> list[dict[str, Any]]:
    """One {name, bound, value, low, high, log, source, widen, space, at_limit} per searched parameter
    of ``params`` (a trial's values) on a bound of the search range of the study ``config``."""
    from studies.config import Study

    study = Study.stored(config)  # a stored record, as stored
    space = study.problem().space
    limits = _limits(study.mca)
    hits = space.bound_hits(params, tol)
    sources = range_sources(study.mca, study.preset, set(study.space)) if hits else {}
    out = []
    for p, side in hits:
        rng = widened(p, side, limits.get(p.name, (-math.inf, math.inf)))
        out.append({"name": p.name, "bound": side, "value": float(params[p.name]), "low": p.low,
                    "high": p.high, "log": p.log, "source": sources.get(p.name, ""),
                    "widen": None if rng is None else list(rng),
                    "space": None if rng is None else space_option(p.name, rng), "at_limit": rng is None})
    return out


def bound_lines(hits: list[dict[str, Any]], n_searched: int, command: str = "mcatune tune ...") -> list[str]:
    """The text of :func:`bound_hits` for the CLI: what is on a bound and the ``command`` with the
    ``--space`` options that widen it."""
    if not hits:
        return []
    names = ", ".join(h["name"] for h in hits)
    lines = [f"bound hits: {len(hits)} of {n_searched} searched parameters on a search bound ({names}): "
             "the optimum may lie outside the ranges, and another seed may end on the same corner"]
    widen = [h["space"] for h in hits if h["space"]]
    if widen:
        lines.append(f"  widen them: {command} " + " ".join(f"--space {w}" for w in widen))
    fixed = [h["name"] for h in hits if h["at_limit"]]
    if fixed:
        lines.append(f"  at the admissible limit already (cannot widen): {', '.join(fixed)}")
    return lines
