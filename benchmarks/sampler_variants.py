"""Named sampler configurations the benchmarks compare beside the plain samplers.

``mvmo-sh+ls`` is MVMO-SH with its optional local search on (SPEC §6; off in the product's
default): probability 0.05 per offspring of starting it from the swarm's best, once, for the
rest of the budget.  ``mvmo-sh+ls200`` caps that search at 200 evaluations (the setting the README
suggests for MCA tuning).  ``mvmo+restart`` is the default MVMO with ``restart_patience = 0.2``: an
empty-archive restart after 20 % of the budget without a 0.1 % improvement (off in the product);
``mvmo+restart0.1`` restarts after 10 %.  ``mvmo-ref`` is the default MVMO without its archive crossover
(the default before it); ``mvmo+xoP`` sets ``crossover_prob = P``; ``mvmo+broadS`` a broad early phase
(``broad_share = S``); ``mvmo+twin0.3``, ``mvmo+tri0.3``, ``mvmo+pN-S`` N independent early particles for the
first S of the budget (the variants tried for the default, docs/results/optimiser.md).
"""

from __future__ import annotations

from typing import Any

VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "mvmo-ref": ("mvmo", {"crossover_prob": 0.0}),
    "mvmo-sh+ls": ("mvmo-sh", {"local_search_prob": 0.05}),
    "mvmo-sh+ls200": ("mvmo-sh", {"local_search_prob": 0.05, "local_search_evals": 200}),
    "mvmo+restart": ("mvmo", {"restart_patience": 0.2}),
    "mvmo+restart0.1": ("mvmo", {"restart_patience": 0.1}),
    "mvmo+twin0.3": ("mvmo", {"early_particles": 2, "early_share": 0.3}),
    "mvmo+tri0.3": ("mvmo", {"early_particles": 3, "early_share": 0.3}),
    "mvmo+broad0.2": ("mvmo", {"broad_share": 0.2}),
    "mvmo+broad0.33": ("mvmo", {"broad_share": 1 / 3}),
    "mvmo+tri0.2": ("mvmo", {"early_particles": 3, "early_share": 0.2}),
    "mvmo+p8-0.3": ("mvmo", {"early_particles": 8, "early_share": 0.3}),
    "mvmo+xo0.3": ("mvmo", {"crossover_prob": 0.3}),
    "mvmo+xo0.5": ("mvmo", {"crossover_prob": 0.5}),
    "mvmo+xo0.7": ("mvmo", {"crossover_prob": 0.7}),
    "mvmo+xo0.9": ("mvmo", {"crossover_prob": 0.9}),
    "mvmo+p5-0.4": ("mvmo", {"early_particles": 5, "early_share": 0.4}),
    "mvmo+p4-0.5": ("mvmo", {"early_particles": 4, "early_share": 0.5}),
    "mvmo+tri0.3+broad0.1": ("mvmo", {"early_particles": 3, "early_share": 0.3, "broad_share": 0.1}),
}


def resolve(name: str) -> tuple[str, dict[str, Any]]:
    """(sampler name, constructor options) for a plain sampler name or a variant."""
    sampler, options = VARIANTS.get(name, (name, {}))
    return sampler, dict(options)
