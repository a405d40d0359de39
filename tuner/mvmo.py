"""Single-particle MVMO as an ask/tell sampler (SPEC §6 steps 1-7; thesis 5.5.1, Erlich et al. 2010).

Loop: start from one random x (or an enqueued start point); archive the n best
(feasibility-first); from the archive compute per-variable mean x̄_j and shape
s_j = −ln(v_j); each offspring is the archive best (with ``crossover_prob``, sometimes MVMO-SH's
crossover inside the archive) with m variables re-drawn through the mapping function (see
:mod:`tuner.mvmo_core`).

Two variants share this code: ``mvmo`` runs :data:`DEFAULT_SETTINGS` (the Rueda–Erlich
reference-code settings plus the archive crossover, chosen on benchmarks/tuning_problems.py),
``mvmo-classic`` SPEC §6's
settings (:class:`MVMOSettings` defaults, the thesis's MVMO).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from tuner.mvmo_core import MVMO_ASSUMPTIONS, MVMOSettings, Particle, changed_settings, crossover, offspring
from tuner.sampler import Sampler, Trial, rank_key
from tuner.space import SearchSpace

DEFAULT_SETTINGS = MVMOSettings(archive_size=25, fs_ini=0.5, fs_power=1.0, m_ini_share=1 / 6, m_fin_share=0.5,
                                d_ini_spread=0.5, fs_random_prob=0.5, snap_prob=0.2, crossover_prob=0.7)
"""The default MVMO (sampler ``mvmo``): the Rueda–Erlich CEC reference-code settings — archive
n = 25, fs* rising linearly 0.5 → 20, m rising round(D/6) → round(D/2), random d_ini, half the
mutations with the widened scale, boundary snap with probability 0.2 — plus MVMO-SH's crossover
inside the archive in 70 % of the offspring (``crossover_prob``).  Measured against SPEC §6's
settings, CMA-ES and TPE in benchmarks/tuning_problems.py (docs/results/optimiser.md)."""

CROSSOVER_RETRIES = 100
"""Redraws of β per component outside [0, 1] (MVMO-SH's default ``crossover_retries``)."""

CROSSOVER_ASSUMPTION = (
    "mvmo: crossover (crossover_prob > 0): with that probability an offspring starts from MVMO-SH's "
    "crossover x_best + beta*(x_best - x_r), x_r a uniformly drawn other archive member, "
    "beta = 2(rand - 0.5(1 - 0.99ff^2)) redrawn per component outside [0, 1] (100 times, then clipped); "
    "that point is parent and mapping mean x_bar of the usual m-variable mutation, with the archive's s and d"
)

EARLY_ASSUMPTION = (
    "mvmo: early particles (early_particles > 1, early_share > 0): trial number i < early_share*FE_max "
    "belongs to particle i mod early_particles (the start point to the first); at the first ask past that "
    "the particle with the best archive (ties: the first) continues, results still pending enter its archive"
)

RESTART_ASSUMPTION = (
    "mvmo: restart (restart_patience > 0): once the archive best has not improved by more than restart_tol "
    "(relative; a better feasibility tier always counts) for restart_patience*FE_max trial numbers, and at "
    "least that many evaluations are left, the particle restarts empty (new d, s = 0, uniform offspring "
    "until archived) and ff = (FE - FE_restart)/(FE_max - FE_restart); results still pending from before "
    "enter the new archive; best_x is the current search's archive best"
)

DEFAULT_ASSUMPTION = (
    "mvmo: the default variant runs the Rueda-Erlich reference-code settings plus the archive crossover "
    "(tuner.mvmo.DEFAULT_SETTINGS), not SPEC §6's; sampler 'mvmo-classic' is SPEC §6's MVMO "
    "(the thesis's settings)"
)


def coerce_settings(settings: MVMOSettings | Mapping[str, Any] | None, overrides: Mapping[str, Any],
                    base: MVMOSettings | None = None) -> MVMOSettings:
    """An :class:`MVMOSettings` from an instance, a mapping or None (= ``base``, default SPEC §6's),
    plus field overrides."""
    if settings is None:
        settings = base or MVMOSettings()
    elif isinstance(settings, Mapping):
        settings = MVMOSettings.from_dict(settings)
    return settings.with_overrides(**overrides) if overrides else settings


def particle_offspring(rng: np.random.Generator, particle: Particle, settings: MVMOSettings, ff: float
                       ) -> tuple[list[float] | np.ndarray, Particle]:
    """One offspring of single-particle MVMO at progress ff: with probability ``crossover_prob`` the
    mutation starts from MVMO-SH's crossover inside the archive (:data:`CROSSOVER_ASSUMPTION`), else
    from the archive best (:func:`~tuner.mvmo_core.offspring`).  Shared by :class:`MVMOSampler` and
    the Optuna sampler :class:`tuner.optuna.MVMOSampler`."""
    rows = particle.archive.rows
    p = settings.crossover_prob
    if p > 0 and len(rows) >= 2 and rng.random() < p:
        best, other = rows[0], rows[1 + int(rng.integers(len(rows) - 1))]
        x = crossover(rng, best, best, other, ff, CROSSOVER_RETRIES)
        return offspring(rng, particle, settings, ff, parent=x, xbar=x)
    return offspring(rng, particle, settings, ff)


class MVMOSampler(Sampler):
    """Single-particle MVMO; ``budget`` is FE_max of the schedules ff = FE/FE_max.

    ``start`` (parameter values) is evaluated first (SPEC §6 step 1); keyword
    overrides are :class:`MVMOSettings` fields applied on top of :data:`DEFAULT_SETTINGS`,
    e.g. ``MVMOSampler(space, 500, archive_size=7)``.
    """

    name = "mvmo"
    base_settings: ClassVar[MVMOSettings] = DEFAULT_SETTINGS

    def __init__(
        self,
        space: SearchSpace,
        budget: int,
        seed: int | None = None,
        settings: MVMOSettings | Mapping[str, Any] | None = None,
        start: Mapping[str, Any] | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(space, budget, seed)
        self.settings = coerce_settings(settings, overrides, self.base_settings)
        self.particle = Particle.start(space.dim, self.settings, self._rng)
        # restart bookkeeping (restart_patience > 0): schedule origin, the search's best key, the trial
        # number of its last improvement, restarts so far
        self.restart: dict[str, Any] = {"origin": 0, "best": None, "improved": 0, "count": 0}
        # early phase (early_particles > 1): the other independent particles, until the best one is kept
        n_early = self.settings.early_particles if self.settings.early_share > 0 else 1
        self.early = [Particle.start(space.dim, self.settings, self._rng) for _ in range(n_early - 1)]
        if start is not None:
            self.enqueue(start)

    @property
    def assumptions(self) -> tuple[str, ...]:
        variant = (DEFAULT_ASSUMPTION,) if self.base_settings == DEFAULT_SETTINGS else ()
        st = self.settings
        extra = ((RESTART_ASSUMPTION,) if st.restart_patience > 0 else ()) + (
            (CROSSOVER_ASSUMPTION,) if st.crossover_prob > 0 else ()) + (
            (EARLY_ASSUMPTION,) if st.early_particles > 1 and st.early_share > 0 else ())
        return MVMO_ASSUMPTIONS + variant + extra + changed_settings(self.name, st)

    @property
    def best_x(self) -> np.ndarray | None:
        """Unit coordinates of the archive best (None before the first successful trial)."""
        return self.particle.archive.best_x.copy() if len(self.particle.archive) else None

    def _early_index(self, number: int) -> int | None:
        """The early-phase particle of trial ``number`` (0 = self.particle), None once one is kept."""
        if not self.early:
            return None
        return number % (len(self.early) + 1) if number < self.settings.early_share * self.budget else None

    def _keep_best_early(self) -> None:
        """End of the early phase: continue the particle with the best archive (ties: the first)."""
        group = [self.particle, *self.early]
        self.particle = min(group, key=lambda p: p.archive.best_key)
        self.early = []

    def _ask(self, k: int, first_number: int) -> list[np.ndarray]:
        out = []
        origin = self.restart["origin"]
        for number in range(first_number, first_number + k):  # d_j and pointer are sequential
            ff = (number - origin) / (self.budget - origin)
            i = self._early_index(number)
            if i is None and self.early:
                self._keep_best_early()
            if i:
                child, self.early[i - 1] = particle_offspring(self._rng, self.early[i - 1], self.settings, ff)
            else:
                child, self.particle = particle_offspring(self._rng, self.particle, self.settings, ff)
            out.append(child)
        return out

    def _tell(self, trials: list[Trial]) -> None:
        for t in trials:
            i = self._early_index(t.number)
            if i:
                self.early[i - 1] = self.early[i - 1].record(t.x, t.cost, t.feasible, t.ok)
            else:
                self.particle = self.particle.record(t.x, t.cost, t.feasible, t.ok)
        if self.settings.restart_patience > 0:
            self._restart_when_stalled(trials)

    def _restart_when_stalled(self, trials: list[Trial]) -> None:
        """Track the search's best; restart empty after restart_patience·FE_max stalled trial numbers."""
        st, tol = self.restart, self.settings.restart_tol
        for t in trials:
            if not t.ok:
                continue
            key = rank_key(t.cost, t.feasible)
            best = st["best"]
            if best is None or key[0] < best[0] or (
                    key[0] == best[0] and key[1] < best[1] - tol * abs(best[1])):
                st["best"], st["improved"] = list(key), t.number
        patience = self.settings.restart_patience * self.budget
        stalled = trials[-1].number - st["improved"] >= patience
        if stalled and self.budget - self._issued >= patience:
            self.particle = Particle.start(self.space.dim, self.settings, self._rng)
            st.update(origin=self._issued, best=None, improved=self._issued, count=st["count"] + 1)

    def _config(self) -> dict[str, Any]:
        return {"settings": self.settings.to_dict()}

    def _algorithm_state(self) -> dict[str, Any]:
        state: dict[str, Any] = {"particle": self.particle.to_dict()}
        if self.settings.restart_patience > 0:  # absent when off: existing states are unchanged
            state["restart"] = dict(self.restart)
        if self.settings.early_particles > 1 and self.settings.early_share > 0:
            state["early"] = [p.to_dict() for p in self.early]
        return state

    def _load_algorithm_state(self, state: Mapping[str, Any]) -> None:
        self.particle = Particle.from_dict(state["particle"])
        if "early" in state:
            self.early = [Particle.from_dict(p) for p in state["early"]]
        if "restart" in state:
            r = state["restart"]
            self.restart = {"origin": int(r["origin"]), "best": None if r["best"] is None else
                            [int(r["best"][0]), float(r["best"][1])], "improved": int(r["improved"]),
                            "count": int(r["count"])}


class MVMOClassicSampler(MVMOSampler):
    """SPEC §6's MVMO (the thesis's settings: :class:`MVMOSettings` defaults), kept to reproduce it."""

    name = "mvmo-classic"
    base_settings: ClassVar[MVMOSettings] = MVMOSettings()
