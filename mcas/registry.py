"""The registry of MCAs: one name -> MCASpec (names case-insensitive, SPEC §8)."""

from __future__ import annotations

from importlib import import_module

from mcas.algorithms.base import MCASpec
from mcas.errors import McatuneError

MCA_MODULES = (
    "mcas.algorithms.clrn",
    "mcas.algorithms.clg",
    "mcas.algorithms.adrn",
    "mcas.algorithms.adsk",
    "mcas.algorithms.ops",
    "mcas.algorithms.oprn",
    "mcas.algorithms.opt",
    "mcas.algorithms.optym",
    "mcas.algorithms.optnon",
    "mcas.algorithms.zyro",
    "mcas.algorithms.mpc",
    "mcas.algorithms.exmpcfk",
)
"""Modules that define an MCA ``SPEC``, in the thesis's order of presentation."""

MCAS: dict[str, MCASpec] = {spec.name: spec for spec in (import_module(m).SPEC for m in MCA_MODULES)}


def mca_names() -> list[str]:
    return list(MCAS)


def get_mca(name: str) -> MCASpec:
    """Look an MCA up by name, case-insensitively; unknown names list the known ones."""
    for key, spec in MCAS.items():
        if key.lower() == str(name).lower():
            return spec
    raise McatuneError(f"unknown MCA {name!r}; known: {', '.join(MCAS)}")
