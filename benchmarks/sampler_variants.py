"""Named sampler configurations the benchmarks compare beside the plain samplers.

``mvmo-sh+ls`` is MVMO-SH with its optional local search on (SPEC §6; off in the product's
default): probability 0.05 per offspring of starting it from the swarm's best, once, for the
rest of the budget.
"""

from __future__ import annotations

from typing import Any

VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "mvmo-sh+ls": ("mvmo-sh", {"local_search_prob": 0.05}),
}


def resolve(name: str) -> tuple[str, dict[str, Any]]:
    """(sampler name, constructor options) for a plain sampler name or a variant."""
    sampler, options = VARIANTS.get(name, (name, {}))
    return sampler, dict(options)
