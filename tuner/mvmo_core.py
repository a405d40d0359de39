"""MVMO building blocks shared by single-particle MVMO and MVMO-SH (SPEC §6, thesis 5.5.1).

Mean-variance mapping optimisation (Erlich et al. 2010; thesis 5.5.1) works in the
normalised cube x ∈ [0, 1]^D.  An offspring is the archive best with m variables
re-drawn through the *mapping function* built from the mean and variance of the
n-best archive, so new values concentrate around the archive mean as the archive
variance shrinks:

    h(x̄, s1, s2, u) = x̄(1 − e^{−u·s1}) + (1 − x̄)e^{−(1−u)·s2}
    x_new = h(u) + (1 − h(1) + h(0))·u − h(0)          (monotone, [0,1] onto [0,1])

Everything here is a plain function on numpy arrays or a frozen dataclass; the
random generator is always passed in, never global.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from mcas.errors import McatuneError, names
from tuner.sampler import is_real, rank_key


class MVMOSettingsError(McatuneError):
    """Invalid MVMO setting; the message names the field."""


@dataclass(frozen=True)
class MVMOSettings:
    """MVMO control parameters (SPEC §6 defaults: the 2013 demo / CEC settings).

    ``m_ini=None`` means min(D, ⌊D/2⌋ + 1) for a problem of dimension D.  The fields after
    ``m_fin`` are the Rueda–Erlich reference-code options (off in the SPEC §6 defaults):
    ``fs_power`` the exponent of the fs* schedule (2: quadratic, 1: linear); ``m_ini_share`` /
    ``m_fin_share`` set m_ini / m_fin to round(share·D) (at least 1) instead of the integers;
    ``d_ini_spread`` draws each d_j uniformly in d_ini·[1 − spread, 1 + spread];
    ``fs_random_prob`` the probability per mutated variable of the widened scale
    1 + 0.25·fs*·(1 − rand) in place of fs*·(1 + rand); ``snap_prob`` the probability of snapping a
    mapped value > 1 − snap_band to 1 and one < snap_band to 0.  ``restart_patience`` (single-particle
    ``mvmo`` only; 0 = off) restarts the search with an empty archive once the archive best has not
    improved by more than ``restart_tol`` (relative) for restart_patience·FE_max evaluations; the
    schedules then run over the remaining budget.  ``broad_share`` (0 = off) re-draws all D variables
    (m = D) while ff < broad_share: a broad early phase around the archive mean.  ``early_particles``
    (single-particle ``mvmo`` only; 1 = off) runs that many independent particles round-robin for the
    first ``early_share``·FE_max trial numbers, then continues the one with the best archive.
    ``crossover_prob`` (single-particle ``mvmo`` only; 0 = off) is the probability per offspring of
    MVMO-SH's crossover inside the archive: the child x_best + β(x_best − x_r), x_r a random other
    archive member, is both parent and mapping mean of the mutation (moves along archive directions).
    """

    archive_size: int = 5
    fs_ini: float = 1.0
    fs_fin: float = 20.0
    delta_d0: float = 0.25
    d_ini: float = 1.0
    m_ini: int | None = None
    m_fin: int = 1
    fs_power: float = 2.0
    m_ini_share: float | None = None
    m_fin_share: float | None = None
    d_ini_spread: float = 0.0
    fs_random_prob: float = 0.0
    snap_prob: float = 0.0
    snap_band: float = 0.02
    restart_patience: float = 0.0
    restart_tol: float = 1e-3
    broad_share: float = 0.0
    early_particles: int = 1
    early_share: float = 0.0
    crossover_prob: float = 0.0

    def __post_init__(self) -> None:
        if not _is_int(self.archive_size) or self.archive_size < 1:
            raise MVMOSettingsError(f"must be an integer >= 1, got {self.archive_size!r}",
                                    field="archive_size")
        for name in ("fs_ini", "fs_fin", "d_ini"):
            v = getattr(self, name)
            if not is_real(v) or not v > 0:
                raise MVMOSettingsError(f"must be a positive finite number, got {v!r}", field=name)
        if not is_real(self.delta_d0) or not 0 < self.delta_d0 < 1:
            raise MVMOSettingsError(f"must be in (0, 1), got {self.delta_d0!r}", field="delta_d0")
        if not _is_int(self.m_fin) or self.m_fin < 1:
            raise MVMOSettingsError(f"must be an integer >= 1, got {self.m_fin!r}", field="m_fin")
        if self.m_ini is not None and (not _is_int(self.m_ini) or self.m_ini < self.m_fin):
            raise MVMOSettingsError(
                f"must be None or an integer >= m_fin ({self.m_fin}), got {self.m_ini!r}", field="m_ini")
        if not is_real(self.fs_power) or not self.fs_power > 0:
            raise MVMOSettingsError(f"must be a positive finite number, got {self.fs_power!r}",
                                    field="fs_power")
        for name in ("m_ini_share", "m_fin_share"):
            v = getattr(self, name)
            if v is not None and (not is_real(v) or not 0 < v <= 1):
                raise MVMOSettingsError(f"must be None or in (0, 1], got {v!r}", field=name)
        for name in ("d_ini_spread", "fs_random_prob", "snap_prob", "crossover_prob"):
            v = getattr(self, name)
            if not is_real(v) or not 0 <= v <= (0.99 if name == "d_ini_spread" else 1):
                raise MVMOSettingsError(f"must be in [0, 1], got {v!r}", field=name)
        if not is_real(self.snap_band) or not 0 <= self.snap_band < 0.5:
            raise MVMOSettingsError(f"must be in [0, 0.5), got {self.snap_band!r}", field="snap_band")
        if not _is_int(self.early_particles) or self.early_particles < 1:
            raise MVMOSettingsError(f"must be an integer >= 1, got {self.early_particles!r}",
                                    field="early_particles")
        for name in ("restart_patience", "restart_tol", "broad_share", "early_share"):
            v = getattr(self, name)
            if not is_real(v) or not 0 <= v < 1:
                raise MVMOSettingsError(f"must be in [0, 1), got {v!r}", field=name)

    def m_range(self, dim: int) -> tuple[int, int]:
        """(m_ini, m_fin) clipped to the problem dimension D (shares: round(share·D), at least 1)."""
        if self.m_ini_share is not None or self.m_fin_share is not None:
            m_ini = self.m_ini_share and max(1, round_half_up(self.m_ini_share * dim))
            m_fin = self.m_fin_share and max(1, round_half_up(self.m_fin_share * dim))
            return min(dim, m_ini or dim // 2 + 1), min(dim, m_fin or self.m_fin)
        m_ini = min(dim, dim // 2 + 1) if self.m_ini is None else min(dim, self.m_ini)
        return m_ini, min(self.m_fin, m_ini)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MVMOSettings:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise MVMOSettingsError(f"unknown MVMO setting(s) {names(unknown)}; "
                                    f"valid: {names(sorted(known))}")
        return cls(**dict(data))

    def with_overrides(self, **overrides: Any) -> MVMOSettings:
        return self.from_dict({**self.to_dict(), **overrides})


MVMO_ASSUMPTIONS = (
    "mvmo: mean and variance per variable are taken over the distinct archive values (Erlich's "
    "mv_noneq); s_j keeps its previous value while the variance is 0",
    "mvmo: ff = FE/FE_max with FE = the candidate's trial number (evaluations issued before it)",
    "mvmo: m_ini = min(D, floor(D/2) + 1) unless m_ini or m_ini_share is set (m_x_share: round(share*D), "
    "at least 1); m*, m rounded half up",
    "mvmo: sequential-plus-random selection: the pointer starts at the last variable and steps down "
    "one variable per offspring, plus m-1 distinct random others",
    "mvmo: ask(n) draws all n offspring from one archive snapshot (deviation from the sequential "
    "algorithm, for parallel workers); d_j and the pointer still advance per offspring",
    "mvmo: failed trials (status failed or non-finite cost) never enter the archive; while the "
    "archive is empty offspring are uniform random points",
    "mvmo: results of a batch are archived in trial-number order (deterministic regardless of "
    "completion order)",
)


def changed_settings(label: str, *settings: Any) -> tuple[str, ...]:
    """One assumption line naming the settings (frozen dataclasses) that differ from their defaults."""
    changed = [f"{f.name}={getattr(s, f.name)!r}" for s in settings for f in fields(s)
               if getattr(s, f.name) != f.default]
    return (f"{label}: settings changed from the SPEC §6 defaults: {', '.join(changed)}",) if changed else ()


# ------------------------------------------------------------------ mapping function
def mapping_h(xbar: np.ndarray, s1: np.ndarray, s2: np.ndarray, u: np.ndarray) -> np.ndarray:
    """h(x̄, s1, s2, u) = x̄(1 − e^{−u·s1}) + (1 − x̄)e^{−(1−u)·s2} (Erlich et al. 2010)."""
    xbar, s1, s2, u = (np.asarray(a, dtype=float) for a in (xbar, s1, s2, u))
    return xbar * (1.0 - np.exp(-u * s1)) + (1.0 - xbar) * np.exp(-(1.0 - u) * s2)


def mapped_value(u: np.ndarray, xbar: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """x_new = h(u) + (1 − h(1) + h(0))·u − h(0): maps u ∈ [0,1] monotonically onto [0,1]."""
    h0 = mapping_h(xbar, s1, s2, 0.0)
    h1 = mapping_h(xbar, s1, s2, 1.0)
    x = mapping_h(xbar, s1, s2, u) + (1.0 - h1 + h0) * np.asarray(u, dtype=float) - h0
    return np.clip(x, 0.0, 1.0)  # round-off only: the formula stays in [0, 1]


def mapped_scalar(u: float, xbar: float, s1: float, s2: float) -> float:
    """:func:`mapped_value` for one variable on Python floats (the per-offspring fast path)."""
    h0 = (1.0 - xbar) * math.exp(-s2)
    h1 = xbar * (1.0 - math.exp(-s1)) + (1.0 - xbar)
    hu = xbar * (1.0 - math.exp(-u * s1)) + (1.0 - xbar) * math.exp(-(1.0 - u) * s2)
    return min(max(hu + (1.0 - h1 + h0) * u - h0, 0.0), 1.0)


# ------------------------------------------------------------------ schedules (step 5)
def round_half_up(v: float) -> int:
    return int(math.floor(v + 0.5))


def fs_schedule(ff: float, settings: MVMOSettings) -> float:
    """fs* = fs_ini + ff^p(fs_fin − fs_ini), ff = FE/FE_max, p = fs_power (SPEC §6: 2)."""
    ramp = ff * ff if settings.fs_power == 2.0 else ff ** settings.fs_power
    return settings.fs_ini + ramp * (settings.fs_fin - settings.fs_ini)


def m_schedule(ff: float, m_ini: int, m_fin: int, rand: float) -> int:
    """m* = round(m_ini − ff(m_ini − m_fin)); m = round(m_fin + rand·(m* − m_fin)) (m may rise)."""
    m_star = round_half_up(m_ini - ff * (m_ini - m_fin))
    return max(1, round_half_up(m_fin + rand * (m_star - m_fin)))


# ------------------------------------------------------------------ archive (step 3-4)
def distinct_mean_variance(values: Sequence[Sequence[float]]) -> tuple[list[float], list[float]]:
    """Per column of a (k, D) array-like: mean and population variance of its distinct values.

    Plain Python on the columns: the archive is tiny (n = 5 rows), where one numpy call costs
    more than the whole column (measured in benchmarks/overhead.py).
    """
    rows = values.tolist() if isinstance(values, np.ndarray) else values
    means: list[float] = []
    variances: list[float] = []
    for col in zip(*rows, strict=True):
        distinct = sorted(set(col))
        n = len(distinct)
        if n == 1:
            means.append(float(distinct[0]))
            variances.append(0.0)
            continue
        mu = sum(distinct) / n
        means.append(mu)
        variances.append(sum([(v - mu) * (v - mu) for v in distinct]) / n)
    return means, variances


Key = tuple[int, float]


@dataclass(frozen=True)
class Archive:
    """The n best solutions, sorted feasibility-first then by cost (SPEC §6 step 3).

    Rows are tuples of unit coordinates; ``x``, ``cost`` and ``feasible`` give numpy views.
    """

    rows: tuple[tuple[float, ...], ...]
    keys: tuple[Key, ...]  # (0 feasible | 1 infeasible, cost), ascending
    capacity: int
    dim: int

    @classmethod
    def empty(cls, capacity: int, dim: int) -> Archive:
        return cls((), (), int(capacity), int(dim))

    def __len__(self) -> int:
        return len(self.keys)

    @property
    def x(self) -> np.ndarray:
        return np.array(self.rows, dtype=float).reshape(len(self.rows), self.dim)

    @property
    def cost(self) -> np.ndarray:
        return np.array([k[1] for k in self.keys], dtype=float)

    @property
    def feasible(self) -> np.ndarray:
        return np.array([k[0] == 0 for k in self.keys], dtype=bool)

    @property
    def best_x(self) -> np.ndarray:
        return np.array(self.rows[0], dtype=float)

    @property
    def best_key(self) -> Key:
        """Feasibility-first key of the best member ((2, inf) when empty)."""
        return self.keys[0] if self.keys else (2, math.inf)

    def insert(self, x: Sequence[float], cost: float, feasible: bool) -> tuple[Archive, bool]:
        """Insert when not full or better than the worst kept; returns (archive, changed)."""
        key = rank_key(cost, feasible)
        keys = self.keys
        if len(keys) >= self.capacity and not key < keys[-1]:
            return self, False  # the common case late in a run
        pos = bisect_right(keys, key)  # ties keep the older member first
        row = tuple(x.tolist()) if isinstance(x, np.ndarray) else tuple(map(float, x))
        cap = self.capacity
        rows = (*self.rows[:pos], row, *self.rows[pos:])[:cap]
        return Archive(rows, (*keys[:pos], key, *keys[pos:])[:cap], cap, self.dim), True

    def to_dict(self) -> dict[str, Any]:
        return {"x": [list(r) for r in self.rows], "cost": [k[1] for k in self.keys],
                "feasible": [k[0] == 0 for k in self.keys], "capacity": self.capacity}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], dim: int) -> Archive:
        rows = tuple(tuple(float(v) for v in r) for r in data["x"])
        keys = tuple((0 if f else 1, float(c)) for c, f in zip(data["cost"], data["feasible"], strict=True))
        return cls(rows, keys, int(data["capacity"]), int(dim))


# ------------------------------------------------------------------ one particle
@dataclass(frozen=True)
class Particle:
    """State of one MVMO search: archive, archive mean x̄, shapes s, d-factors d, pointer.

    ``mean``, ``s`` and ``d`` are tuples of floats, one entry per variable.
    """

    archive: Archive
    mean: tuple[float, ...]
    s: tuple[float, ...]
    d: tuple[float, ...]
    pointer: int = 0

    @classmethod
    def start(cls, dim: int, settings: MVMOSettings, rng: np.random.Generator | None = None) -> Particle:
        """Step 1: d_j = d_ini (or uniform in d_ini·[1 ± d_ini_spread], drawn from ``rng``), s_j = 0."""
        d = (float(settings.d_ini),) * dim
        if settings.d_ini_spread > 0:
            if rng is None:
                raise MVMOSettingsError("d_ini_spread > 0 needs a random generator")
            spread = settings.d_ini_spread
            d = tuple(settings.d_ini * (1.0 + spread * (2.0 * rng.random(dim) - 1.0)))
        return cls(Archive.empty(settings.archive_size, dim), (0.5,) * dim, (0.0,) * dim, d, 0)

    def record(self, x: Sequence[float], cost: float, feasible: bool, ok: bool = True) -> Particle:
        """Steps 3-4: archive the result; on change refresh x̄_j, v_j and s_j = −ln(v_j) (v_j > 0)."""
        if not ok or not math.isfinite(cost):
            return self
        archive, changed = self.archive.insert(x, cost, feasible)
        if not changed:
            return self
        mean, var = distinct_mean_variance(archive.rows)
        s = tuple(-math.log(v) if v > 0 else sj for v, sj in zip(var, self.s, strict=True))
        return Particle(archive, tuple(mean), s, self.d, self.pointer)

    def to_dict(self) -> dict[str, Any]:
        return {"archive": self.archive.to_dict(), "mean": list(self.mean), "s": list(self.s),
                "d": list(self.d), "pointer": self.pointer}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Particle:
        mean = tuple(float(v) for v in data["mean"])
        return cls(Archive.from_dict(data["archive"], len(mean)), mean, tuple(float(v) for v in data["s"]),
                   tuple(float(v) for v in data["d"]), int(data["pointer"]))


def select_variables(rng: np.random.Generator, pointer: int, dim: int, m: int) -> tuple[list[int], int]:
    """Sequential-plus-random selection: the pointer steps down one variable, plus m−1 random others."""
    first = (pointer - 1) % dim
    k = min(m, dim) - 1
    if k <= 0:
        return [first], first
    # m−1 distinct others, uniformly: the k smallest of dim−1 random keys (one RNG call)
    keys = rng.random(dim - 1).tolist()
    picks = sorted(range(dim - 1), key=keys.__getitem__)[:k]
    return [first, *(j + (j >= first) for j in picks)], first  # skip the pointer's variable


def mutate(
    rng: np.random.Generator,
    parent: Sequence[float],
    xbar: Sequence[float],
    s: Sequence[float],
    d: Sequence[float],
    idx: Sequence[int],
    fs_star: float,
    delta_d0: float,
    settings: MVMOSettings | None = None,
) -> tuple[list[float], list[float]]:
    """Step 7 for the variables ``idx``: d-factor update, shape pair, fs*(1+rand) scaling, mapping.

    Returns (child, d_new) as lists.  Variables with s_j = 0 get x_j = u (uniform).  ``settings``
    switch on the reference-code options (randomised fs, boundary snap); they draw extra
    random numbers only when on.
    """
    idx = list(idx)
    r_u, r_delta, r_swap, r_scale = rng.random((4, len(idx))).tolist()  # one RNG call for all draws
    p_wide = settings.fs_random_prob if settings is not None else 0.0
    p_snap = settings.snap_prob if settings is not None else 0.0
    r_wide = rng.random(len(idx)).tolist() if p_wide > 0 else None
    r_snap = rng.random(len(idx)).tolist() if p_snap > 0 else None
    child = [float(v) for v in parent]
    d_new = [float(v) for v in d]
    # D is small (tens): a clear loop on Python floats beats numpy calls on tiny arrays here
    for i, j in enumerate(idx):
        sj = float(s[j])
        if sj > 0:
            delta = (1.0 + delta_d0) + 2.0 * delta_d0 * (r_delta[i] - 0.5)
            dj = d_new[j] * delta if sj > d_new[j] else d_new[j] / delta
            s1, s2 = (dj, sj) if r_swap[i] < 0.5 else (sj, dj)
            if r_wide is not None and r_wide[i] < p_wide:
                scale = 1.0 + 0.25 * fs_star * (1.0 - r_scale[i])
            else:
                scale = fs_star * (1.0 + r_scale[i])
            child[j] = mapped_scalar(r_u[i], float(xbar[j]), s1 * scale, s2 * scale)
            d_new[j] = dj
        else:
            child[j] = r_u[i]
        if r_snap is not None and r_snap[i] < p_snap:
            band = settings.snap_band
            child[j] = 1.0 if child[j] > 1.0 - band else (0.0 if child[j] < band else child[j])
    return child, d_new


def offspring(
    rng: np.random.Generator,
    particle: Particle,
    settings: MVMOSettings,
    ff: float,
    parent: Sequence[float] | None = None,
    xbar: Sequence[float] | None = None,
) -> tuple[list[float] | np.ndarray, Particle]:
    """Steps 5-7: one offspring of ``particle`` at progress ff ∈ [0, 1].

    ``parent`` defaults to the archive best and ``xbar`` to the archive mean; MVMO-SH
    passes the crossover child for bad particles.  An empty archive gives a uniform
    random point.  Returns (child, particle with updated d and pointer).
    """
    dim = len(particle.s)
    if parent is None and not len(particle.archive):
        return rng.random(dim), particle
    xbar = particle.mean if xbar is None else xbar
    if ff < settings.broad_share:  # every variable re-drawn: the parent does not matter
        m = dim
    else:
        m_ini, m_fin = settings.m_range(dim)
        m = m_schedule(ff, m_ini, m_fin, rng.random())
    parent = particle.archive.rows[0] if parent is None else parent
    idx, pointer = select_variables(rng, particle.pointer, dim, m)
    child, d = mutate(rng, parent, xbar, particle.s, particle.d, idx, fs_schedule(ff, settings),
                      settings.delta_d0, settings)
    return child, Particle(particle.archive, particle.mean, particle.s, tuple(d), pointer)


def crossover(
    rng: np.random.Generator,
    x_onep: Sequence[float],
    x_best: Sequence[float],
    x_worst: Sequence[float],
    ff: float,
    retries: int,
) -> list[float]:
    """x = x_onep + β(x_best − x_worst), β = 2(rand − 0.5(1 − 0.99ff²)), redrawn until in [0, 1].

    One β for the point, then a fresh β per component still outside, up to ``retries`` times; the
    rest is clipped.  Plain Python on floats (D is small; numpy calls cost more than the loop).
    """
    shift = 0.5 * (1.0 - 0.99 * ff * ff)
    onep = [float(v) for v in x_onep]
    diff = [float(b) - float(w) for b, w in zip(x_best, x_worst, strict=True)]
    beta = 2.0 * (rng.random() - shift)
    child = [o + beta * d for o, d in zip(onep, diff, strict=True)]
    for _ in range(retries):
        out = [j for j, v in enumerate(child) if v < 0.0 or v > 1.0]
        if not out:
            break
        for j, r in zip(out, rng.random(len(out)).tolist(), strict=True):
            child[j] = onep[j] + 2.0 * (r - shift) * diff[j]
    return [min(max(v, 0.0), 1.0) for v in child]


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)
