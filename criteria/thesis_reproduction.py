"""How far the thesis's own parameter values reproduce its criteria tables (Tab. B.11-B.22).

Every MCA's ``thesis`` preset (Tab. B.4-B.10) is simulated on the default track at the
outer scale factors k = 0.4 … 1.0 of the tables, scored with the Tab. 5.9 criteria, and each
of the 13 table columns (x_E … k_a and MF, ``criteria.report.TABLE_COLUMNS``) is compared with
the printed one: 12 MCAs × 7 k × 13 columns = 1,092 bits.  The MF column counts as one bit
(equal or not); ``component bits`` are the 12 columns without it (1,008).

The printed bits are packaged data (``data/thesis_bits_B11_B22.json``, transcribed from the
dissertation); the comparison never reads anything outside the package.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

from criteria.profile import CriteriaProfile
from criteria.report import TABLE_COLUMNS, bits_table_row, evaluate
from mcas.errors import FieldError, names
from mcas.pipeline import simulate_ride
from mcas.plant.profile import PlantProfile
from mcas.registry import get_mca, mca_names
from mcas.tracks import get_track
from mcas.tracks.track import Track

THESIS_SCALES = ("0.40", "0.50", "0.60", "0.70", "0.80", "0.90", "1.00")
"""The outer scale factors k of Tab. B.11-B.22 (keys of the packaged bits)."""

COMPONENT_COLUMNS = TABLE_COLUMNS[:-1]
"""The 12 criterion-component columns of a Tab. B.11 row (without MF)."""


@cache
def _packaged_bits() -> str:
    return resources.files("criteria").joinpath("data/thesis_bits_B11_B22.json").read_text()


def thesis_bits() -> dict[str, Any]:
    """The packaged Tab. B.11-B.22: {"source", "columns", "groups", "note", "bits": {mca: {k: row}}}."""
    return json.loads(_packaged_bits())


@dataclass(frozen=True)
class CellComparison:
    """One (MCA, k) row: our Tab. B.11 row beside the printed one, and the quantities behind ours."""

    mca: str
    scale: str
    ours: Mapping[str, int]
    thesis: Mapping[str, int]
    quantities: Mapping[str, Any]
    assumptions: tuple[str, ...] = ()

    @property
    def mismatched(self) -> tuple[str, ...]:
        """Columns (of the 13, MF included) where our row differs from the printed one."""
        return tuple(c for c in TABLE_COLUMNS if int(self.ours[c]) != int(self.thesis[c]))

    @property
    def agree(self) -> int:
        """Agreeing columns of the 13 (MF counts as one)."""
        return len(TABLE_COLUMNS) - len(self.mismatched)

    @property
    def MF_equal(self) -> bool:
        return int(self.ours["MF"]) == int(self.thesis["MF"])

    def as_dict(self) -> dict[str, Any]:
        return {"mca": self.mca, "k": self.scale, "ours": dict(self.ours), "thesis": dict(self.thesis),
                "agree": self.agree, "MF_equal": self.MF_equal, "mismatched": list(self.mismatched),
                "quantities": dict(self.quantities)}


def _summary(cells: Sequence[CellComparison]) -> dict[str, Any]:
    n = len(cells)
    bits = sum(c.agree for c in cells)
    components = sum(c.agree - int(c.MF_equal) for c in cells)
    mf = sum(c.MF_equal for c in cells)
    total = n * len(TABLE_COLUMNS)
    return {"bits_agree": bits, "bits_total": total, "bits_share": bits / total if total else 0.0,
            "component_bits_agree": components, "component_bits_total": n * len(COMPONENT_COLUMNS),
            "MF_equal": mf, "cells": n}


@dataclass(frozen=True)
class Reproduction:
    """The comparison of every requested cell, with per-MCA and total agreement."""

    cells: tuple[CellComparison, ...]
    assumptions: tuple[str, ...] = ()

    def for_mcas(self, names: Iterable[str]) -> Reproduction:
        """The same comparison restricted to ``names`` (e.g. a held-out half)."""
        keep = set(names)
        return Reproduction(tuple(c for c in self.cells if c.mca in keep), self.assumptions)

    @property
    def mcas(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(c.mca for c in self.cells))

    def per_mca(self) -> dict[str, dict[str, Any]]:
        out = {}
        for name in self.mcas:
            cells = [c for c in self.cells if c.mca == name]
            out[name] = {**_summary(cells), "ours_MF": [int(c.ours["MF"]) for c in cells],
                         "thesis_MF": [int(c.thesis["MF"]) for c in cells]}
        return out

    def total(self) -> dict[str, Any]:
        return _summary(self.cells)

    def as_dict(self) -> dict[str, Any]:
        return {"scales": sorted({c.scale for c in self.cells}, key=float), "columns": list(TABLE_COLUMNS),
                "total": self.total(), "per_mca": self.per_mca(), "cells": [c.as_dict() for c in self.cells],
                "assumptions": list(self.assumptions)}


def _quantities(report: Any) -> dict[str, Any]:
    q = report.quantities
    return {"pose_min": dict(q.pose_min), "pose_max": dict(q.pose_max), "max_abs_phi": q.max_abs_phi,
            "max_abs_theta": q.max_abs_theta, "max_omega_roll": q.max_omega_roll,
            "max_omega_pitch": q.max_omega_pitch, "max_omega_dot_roll": q.max_omega_dot_roll,
            "max_omega_dot_pitch": q.max_omega_dot_pitch, "f_T": q.f_T, "k_S1": q.k_S1, "k_S": q.k_S,
            "k_a": q.k_a, "e_f_sh": q.e_f_sh, "e_f_sh_surge": q.e_f_sh_surge}


def compare_cell(mca: str, scale: str, *, preset: str = "thesis", track: Track | None = None,
                 plant: PlantProfile | None = None, profile: CriteriaProfile | None = None,
                 params: Any = None) -> CellComparison:
    """Simulate ``mca``'s ``preset`` (or ``params``, e.g. a candidate reading of the printed values)
    at the table's k = ``scale`` and compare its row with the thesis's; the preset's readings of
    printed values come first in the cell's ``assumptions``."""
    printed = thesis_bits()["bits"]
    spec = get_mca(mca)
    if spec.name not in printed:
        raise FieldError("mca", f"{spec.name} has no table in Tab. B.11-B.22")
    if scale not in printed[spec.name]:
        raise FieldError("scale", f"{scale!r} is not a column of Tab. B.11-B.22 "
                         f"(known: {names(THESIS_SCALES)})")
    track = get_track("s-curve") if track is None else track
    readings = spec.preset_readings(preset) if params is None else ()
    params = spec.preset(preset) if params is None else params
    motion = simulate_ride(spec, params, track, float(scale), plant)
    report = evaluate(motion, profile)
    return CellComparison(mca=spec.name, scale=scale, ours=bits_table_row(report),
                          thesis={c: int(printed[spec.name][scale][c]) for c in TABLE_COLUMNS},
                          quantities=_quantities(report),
                          assumptions=tuple(dict.fromkeys([*readings, *motion.assumptions,
                                                           *report.assumptions])))


def reproduce_thesis(mcas: Iterable[str] | None = None, scales: Iterable[str] = THESIS_SCALES, *,
                     preset: str = "thesis", track: Track | None = None, plant: PlantProfile | None = None,
                     profile: CriteriaProfile | None = None) -> Reproduction:
    """Compare the ``preset`` rides of ``mcas`` (default: all twelve) with Tab. B.11-B.22 at ``scales``.

    ``plant`` None is the packaged Robocoaster profile, ``profile`` None the Tab. 5.9 criteria.
    """
    names = [get_mca(m).name for m in (mca_names() if mcas is None else mcas)]
    track = get_track("s-curve") if track is None else track
    cells = tuple(compare_cell(m, s, preset=preset, track=track, plant=plant, profile=profile)
                  for m in names for s in scales)
    assumptions = dict.fromkeys(a for c in cells for a in c.assumptions)
    return Reproduction(cells, tuple(assumptions))
