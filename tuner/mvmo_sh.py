"""MVMO-SH, the swarm-hybrid MVMO of Rueda & Erlich (2013-2015), as an ask/tell sampler (SPEC §6).

NP particles, each an MVMO search with its own archive (:class:`tuner.mvmo_core.Particle`).
After an independent phase the particles are ranked by their best solution
(feasibility-first); a fraction g of good particles, g = g_ini − ff(g_ini − g_fin)
(0.7 → 0.2), keep their own best as parent; each bad particle takes the
multi-parent crossover of the good group,

    x = x_onep + β(x_best − x_worst),   β = 2(rand − 0.5(1 − 0.99·ff²)),

(x_best / x_worst the first / last of the good group, x_onep a random intermediate
good particle), redrawing β until the child lies in [0, 1], and is then mutated
as in MVMO.  The optional local search (off by default, ``local_search_prob = 0``)
starts from the swarm's best with that probability per offspring and runs a bounded
quasi-Newton search through ask/tell (:mod:`tuner.local_search`); its final best
enters the archive of the particle that owned the start point.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from mcas.errors import names
from tuner.local_search import LocalSearch
from tuner.mvmo import coerce_settings
from tuner.mvmo_core import (
    MVMO_ASSUMPTIONS,
    MVMOSettings,
    MVMOSettingsError,
    Particle,
    changed_settings,
    crossover,
    offspring,
)
from tuner.sampler import Sampler, Trial
from tuner.space import SearchSpace


@dataclass(frozen=True)
class SwarmSettings:
    """The MVMO-SH swarm controls (defaults documented in ``MVMO_SH_ASSUMPTIONS``)."""

    n_particles: int = 5
    good_ini: float = 0.7
    good_fin: float = 0.2
    independent_steps: int = 2
    min_good: int = 3
    crossover_retries: int = 100
    local_search_prob: float = 0.0
    local_search_max: int = 1
    local_search_evals: int | None = None
    local_search_step: float = 1e-7

    def __post_init__(self) -> None:
        for name, smallest in (("n_particles", 1), ("independent_steps", 0), ("crossover_retries", 0),
                               ("local_search_max", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < smallest:
                raise MVMOSettingsError(f"must be an integer >= {smallest}, got {v!r}", field=name)
        if isinstance(self.min_good, bool) or not isinstance(self.min_good, (int, np.integer)) \
                or self.min_good < 3:
            raise MVMOSettingsError(
                f"must be an integer >= 3 (best, intermediate, worst), got {self.min_good!r}",
                field="min_good")
        for name in ("good_ini", "good_fin"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 < v <= 1:
                raise MVMOSettingsError(f"must be in (0, 1], got {v!r}", field=name)
        p = self.local_search_prob
        if not isinstance(p, (int, float)) or isinstance(p, bool) or not 0 <= p <= 1:
            raise MVMOSettingsError(f"must be in [0, 1], got {p!r}", field="local_search_prob")
        n = self.local_search_evals
        if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2):
            raise MVMOSettingsError(f"must be None or an integer >= 2, got {n!r}", field="local_search_evals")
        h = self.local_search_step
        if not isinstance(h, (int, float)) or isinstance(h, bool) or not 0 < h < 0.5:
            raise MVMOSettingsError(f"must be in (0, 0.5), got {h!r}", field="local_search_step")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


SWARM_FIELDS = frozenset(f.name for f in fields(SwarmSettings))

MVMO_SH_ASSUMPTIONS = MVMO_ASSUMPTIONS + (
    "mvmo-sh: trial number i belongs to particle i mod NP (round-robin); NP = 5 by default",
    "mvmo-sh: independent phase = the first independent_steps (2) offspring of every particle "
    "(Rueda & Erlich reference code: FE <= 2*NP)",
    "mvmo-sh: good group GP = round(NP*g); if GP < 3 or no particle is bad, all particles are good "
    "(reference code rule)",
    "mvmo-sh: beta is drawn once per child and redrawn per out-of-range component; after "
    "crossover_retries (100) redraws the component is clipped to [0, 1]",
    "mvmo-sh: for a bad particle the crossover child is both parent and mapping mean x_bar "
    "(reference code); s and d stay the particle's own",
    "mvmo-sh: particles are ranked from one snapshot per ask(n)",
    "mvmo-sh: optional local search, off by default (local_search_prob = 0): scipy L-BFGS-B on the unit "
    "cube with forward-difference gradients (step local_search_step = 1e-7) in place of Rueda & Erlich's "
    "fmincon interior point; it starts from the swarm's best with probability local_search_prob per "
    "offspring, at most local_search_max (1) times, with local_search_evals evaluations (None = the rest "
    "of the budget); driven through ask/tell by replaying the deterministic optimiser over the cached "
    "values; integer variables are evaluated snapped, so their differences are 0 and it leaves them "
    "alone; a failed evaluation ends it; only its final best enters the owning particle's archive; "
    "while it runs, the trial numbers "
    "it takes are turns skipped by their round-robin particle and the swarm fills the rest of a batch",
)


def good_count(ff: float, n_particles: int, swarm: SwarmSettings) -> int:
    """GP = round(NP·(g_ini − ff(g_ini − g_fin))); all particles when GP < min_good or GP = NP."""
    g = swarm.good_ini - ff * (swarm.good_ini - swarm.good_fin)
    gp = int(np.floor(n_particles * g + 0.5))
    return n_particles if gp < swarm.min_good or gp >= n_particles else gp


SINGLE_PARTICLE_SETTINGS = ("restart_patience", "crossover_prob", "early_particles", "early_share")
"""MVMOSettings fields that only the single-particle ``mvmo`` uses (its restart, archive crossover and
early particles); MVMO-SH has its own swarm crossover and particles."""


def reject_single_particle_settings(settings: MVMOSettings) -> None:
    """A clear error, naming the field, for a single-particle-only setting changed for MVMO-SH."""
    default = MVMOSettings()
    for name in SINGLE_PARTICLE_SETTINGS:
        if getattr(settings, name) != getattr(default, name):
            raise MVMOSettingsError("is a setting of sampler 'mvmo' only, not of 'mvmo-sh'", field=name)


class MVMOSHSampler(Sampler):
    """MVMO-SH over ``n_particles`` MVMO particles; keyword overrides are MVMO or swarm fields."""

    name = "mvmo-sh"

    def __init__(
        self,
        space: SearchSpace,
        budget: int,
        seed: int | None = None,
        settings: MVMOSettings | Mapping[str, Any] | None = None,
        swarm: SwarmSettings | Mapping[str, Any] | None = None,
        start: Mapping[str, Any] | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__(space, budget, seed)
        swarm_over = {k: v for k, v in overrides.items() if k in SWARM_FIELDS}
        mvmo_over = {k: v for k, v in overrides.items() if k not in SWARM_FIELDS}
        self.settings = coerce_settings(settings, mvmo_over)
        reject_single_particle_settings(self.settings)
        if swarm is None:
            swarm = SwarmSettings()
        elif isinstance(swarm, Mapping):
            unknown = sorted(set(swarm) - SWARM_FIELDS)
            if unknown:
                raise MVMOSettingsError(f"unknown swarm setting(s) {names(unknown)}; "
                                        f"valid: {names(sorted(SWARM_FIELDS))}")
            swarm = SwarmSettings(**swarm)
        self.swarm = SwarmSettings(**{**swarm.to_dict(), **swarm_over})
        n_p = self.swarm.n_particles
        self.particles = tuple(Particle.start(space.dim, self.settings, self._rng) for _ in range(n_p))
        self.local: LocalSearch | None = None
        self.local_searches = 0
        if start is not None:
            self.enqueue(start)

    @property
    def assumptions(self) -> tuple[str, ...]:
        return MVMO_SH_ASSUMPTIONS + changed_settings("mvmo-sh", self.settings, self.swarm)

    def ranking(self) -> list[int]:
        """Particle indices, best first (feasibility-first key of each archive best; ties by index)."""
        keys = [p.archive.best_key for p in self.particles]
        return sorted(range(len(keys)), key=lambda i: (keys[i], i))

    @property
    def best_x(self) -> np.ndarray | None:
        best = self.particles[self.ranking()[0]].archive
        return best.best_x.copy() if len(best) else None

    def _ask(self, k: int, first_number: int) -> list[np.ndarray]:
        order = self.ranking()  # one snapshot for the whole batch
        particles = list(self.particles)
        out: list[np.ndarray] = []
        waiting = False  # the local search has nothing new until pending results come back
        number = first_number
        while len(out) < k:
            if self.local is not None and not waiting:
                self.local, points, finished = self.local.propose()
                if finished:
                    owner = self.local.owner
                    particles[owner] = self._finish_local_search(particles[owner])
                    continue
                for p in points[: k - len(out)]:
                    self.local = self.local.issue(number, p)
                    out.append(np.array(p))
                    number += 1
                waiting = not points
                continue
            if self.local is None and self._start_local_search(order, number):
                continue
            child, particles[number % self.swarm.n_particles] = self._offspring(order, particles, number)
            out.append(child)
            number += 1
        self.particles = tuple(particles)
        return out

    def _offspring(self, order: list[int], particles: list[Particle], number: int) -> tuple[Any, Particle]:
        """The next MVMO offspring of particle number mod NP (own best, or crossover when bad)."""
        n_p = self.swarm.n_particles
        i = number % n_p
        ff = number / self.budget
        gp = good_count(ff, n_p, self.swarm)
        independent = number < self.swarm.independent_steps * n_p
        rank = order.index(i)
        group_ready = len(self.particles[order[gp - 1]].archive) > 0  # good group all archived
        if independent or rank < gp or not group_ready:
            return offspring(self._rng, particles[i], self.settings, ff)
        best, worst = self.particles[order[0]], self.particles[order[gp - 1]]
        onep = self.particles[order[1 + int(self._rng.integers(gp - 2))]]
        x = crossover(self._rng, onep.archive.best_x, best.archive.best_x, worst.archive.best_x, ff,
                      self.swarm.crossover_retries)
        return offspring(self._rng, particles[i], self.settings, ff, parent=x, xbar=x)

    def _start_local_search(self, order: list[int], number: int) -> bool:
        """With probability local_search_prob (never when 0: no RNG draw), start from the swarm's best."""
        sw = self.swarm
        if sw.local_search_prob <= 0 or self.local_searches >= sw.local_search_max:
            return False
        owner = order[0]
        if not len(self.particles[owner].archive) or self._rng.random() >= sw.local_search_prob:
            return False
        left = self.budget - number
        evals = left if sw.local_search_evals is None else min(left, sw.local_search_evals)
        start = self.particles[owner].archive.best_x
        self.local = LocalSearch.start(start, evals, sw.local_search_step, owner)
        self.local_searches += 1
        return True

    def _finish_local_search(self, owner: Particle) -> Particle:
        best = self.local.best()
        self.local = None
        return owner if best is None else owner.record(best[0], best[1], best[2])

    def _tell(self, trials: list[Trial]) -> None:
        particles = list(self.particles)
        for t in trials:
            if self.local is not None and self.local.owns(t.number):
                self.local = self.local.record(t.number, t.cost, t.feasible, t.ok)
                continue
            i = t.number % self.swarm.n_particles
            particles[i] = particles[i].record(t.x, t.cost, t.feasible, t.ok)
        self.particles = tuple(particles)

    def _config(self) -> dict[str, Any]:
        return {"settings": self.settings.to_dict(), "swarm": self.swarm.to_dict()}

    def _algorithm_state(self) -> dict[str, Any]:
        return {"particles": [p.to_dict() for p in self.particles], "local_searches": self.local_searches,
                "local": None if self.local is None else self.local.to_dict()}

    def _load_algorithm_state(self, state: Mapping[str, Any]) -> None:
        self.particles = tuple(Particle.from_dict(p) for p in state["particles"])
        self.local_searches = int(state.get("local_searches", 0))
        self.local = None if state.get("local") is None else LocalSearch.from_dict(state["local"])
