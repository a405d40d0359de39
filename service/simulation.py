"""One scored ride for the faces: resolve names, simulate, evaluate, time it (SPEC §8)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

import criteria
from mcas.algorithms.base import MCASpec, make_params
from mcas.motion import SimulatedMotion
from mcas.pipeline import simulate_ride
from mcas.plant.profile import PlantProfile, load_plant_profile
from mcas.registry import get_mca
from mcas.tracks import get_track
from mcas.tracks.track import Track

MAX_SCALE = 1.5
"""Largest outer scale factor accepted at the faces (SPEC §8: 0 < k ≤ 1.5)."""


@dataclass(frozen=True)
class ScoredRide:
    """A simulated ride with its criteria report and the wall time of MCA + plant + criteria."""

    spec: MCASpec
    preset: str
    params: Any
    track: Track
    k: float
    motion: SimulatedMotion
    report: criteria.CriteriaReport
    runtime_s: float

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"mca": self.spec.name, "scale": self.k, "preset": self.preset,
                               "track": self.track.name, "params": dataclasses.asdict(self.params)}
        rep = self.report.as_dict()
        out.update(rep)
        out["runtime_s"] = self.runtime_s
        assumptions = list(dict.fromkeys([*self.motion.assumptions, *rep.get("assumptions", [])]))
        out["assumptions"] = assumptions
        return out


def check_scale(k: float) -> float:
    try:
        k = float(k)
    except (TypeError, ValueError):
        raise ValueError(f"scale: expected a number, got {k!r}") from None
    if not (0 < k <= MAX_SCALE):
        raise ValueError(f"scale: must be in (0, {MAX_SCALE}], got {k}")
    return k


def read_params_file(path: str | Path) -> Mapping[str, Any]:
    """The mapping {name: value} (or {params: {...}}) of a YAML/JSON parameter file, unchecked."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"params file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"params file {path}: not valid YAML/JSON ({exc.__class__.__name__})") from None
    if isinstance(data, Mapping) and "params" in data and isinstance(data["params"], Mapping):
        data = data["params"]
    if not isinstance(data, Mapping):
        raise ValueError(f"params file {path}: expected a mapping of parameter names to values")
    return data


def load_params_file(spec: MCASpec, path: str | Path) -> Any:
    """The parameter object of ``spec`` from a YAML/JSON parameter file (others keep their defaults)."""
    return make_params(spec.params_type, read_params_file(path), where=f"params file {path}")


def score_ride(mca: str, k: float, *, preset: str | None = None, params: Any = None,
               params_file: str | None = None, track: str | Track = "s-curve",
               plant: PlantProfile | str | None = None, profile: str = "default") -> ScoredRide:
    """Resolve every input by name (errors name the field), simulate and evaluate once."""
    spec = get_mca(mca)
    k = check_scale(k)
    if params is None:
        if params_file is not None:
            params, preset = load_params_file(spec, params_file), f"file:{params_file}"
        else:
            preset = preset or "default"
            params = spec.preset(preset)
    try:
        tr = get_track(track) if isinstance(track, str) else track
    except OSError as exc:
        raise ValueError(f"track: {exc}") from None
    try:
        pl = plant if isinstance(plant, PlantProfile) else load_plant_profile(plant)
    except OSError as exc:
        raise ValueError(f"plant: {exc}") from None
    prof = criteria.get_profile(profile)
    t0 = time.perf_counter()
    motion = simulate_ride(spec, params, tr, k, pl)
    report = criteria.evaluate(motion, prof)
    runtime = time.perf_counter() - t0
    return ScoredRide(spec=spec, preset=preset or "custom", params=params, track=tr, k=k,
                      motion=motion, report=report, runtime_s=runtime)
