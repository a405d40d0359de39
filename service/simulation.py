"""One scored ride for the faces by name: resolve the MCA, preset or parameter file, track, plant and
criteria profile, then :func:`studies.replay.score` (SPEC §8)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ConfigDict, TypeAdapter, ValidationError

import criteria
from criteria.profile import SCALE_CRITERIA
from mcas.algorithms.base import MCASpec, make_params
from mcas.errors import FieldError, McatuneError, names, read_input_file
from mcas.plant.profile import PlantProfile, load_plant_profile
from mcas.registry import get_mca
from mcas.tracks import get_track
from mcas.tracks.track import Track
from studies.config import Scale, field_errors
from studies.replay import ScoredRide, score
from tuner.cost import FIXED_K_SCALE_CRITERION, study_profile

__all__ = ["ScoredRide", "check_scale", "load_params_file", "other_scale_rule", "read_params_file",
           "score_ride"]

SCALE = TypeAdapter(Scale, config=ConfigDict(strict=True))
"""The outer scale factor k as every face checks it (``studies.config.Scale``: 0 < k <= 1.5)."""


def check_scale(k: Any) -> float:
    """``k`` as a scale factor; a :class:`FieldError` on ``scale`` otherwise."""
    try:
        return SCALE.validate_python(k)
    except ValidationError as exc:
        raise field_errors(exc)[0].within("scale") from None


def read_params_file(path: str | Path) -> Mapping[str, Any]:
    """The mapping {name: value} (or {params: {...}}) of a YAML/JSON parameter file, unchecked."""
    try:
        data = yaml.safe_load(read_input_file(path))
    except yaml.YAMLError as exc:
        raise McatuneError(f"params file {path}: not valid YAML/JSON ({exc.__class__.__name__})") from None
    if isinstance(data, Mapping) and "params" in data and isinstance(data["params"], Mapping):
        data = data["params"]
    if not isinstance(data, Mapping):
        raise McatuneError(f"params file {path}: expected a mapping of parameter names to values")
    return data


def load_params_file(spec: MCASpec, path: str | Path) -> Any:
    """The parameter object of ``spec`` from a YAML/JSON parameter file (others keep their defaults)."""
    return make_params(spec.params_type, read_params_file(path), where=f"params file {path}")


def parameter_preset(spec: MCASpec, name: str) -> Any:
    """``spec.preset(name)``; the name of a tuning preset (``AT1``) gets an error that says where it
    belongs, since both kinds are called presets."""
    if name in spec.presets():
        return spec.preset(name)
    from tuner.presets import tuning_preset_names

    known = names(sorted(spec.presets()))
    if name in tuning_preset_names(spec.name):
        raise FieldError("preset", f"{name!r} is a tuning preset of {spec.name} (mcatune tune --preset "
                                   f"{name}); parameter presets: {known}")
    raise FieldError("preset", f"unknown preset {name!r} for {spec.name}; known: {known}")


def score_ride(mca: str, k: float, *, preset: str | None = None, params: Any = None,
               params_file: str | None = None, track: str | Track = "s-curve",
               plant: PlantProfile | str | None = None, profile: str = "default",
               scale_criterion: str = FIXED_K_SCALE_CRITERION) -> ScoredRide:
    """Resolve every input by name (errors name the field), simulate and evaluate once.

    A ride at a given outer scale k is a fixed-k ride: C4* and J_sc judge ``scale_criterion``, by
    default k_S1 = k_S/k ∈ [0.9, 1] as every fixed-k study and ``mcatune table`` do
    (``tuner.cost.FIXED_K_SCALE_CRITERION``); ``"k_S"`` judges the global k_S ∈ [k_S_min, k_S_max] of
    Tab. 5.9 instead (:func:`other_scale_rule` gives the MF under the other rule).
    """
    spec = get_mca(mca)
    k = check_scale(k)
    if params is None:
        if params_file is not None:
            params, preset = load_params_file(spec, params_file), f"file:{params_file}"
        else:
            preset = preset or "default"
            params = parameter_preset(spec, preset)
    try:
        tr = get_track(track) if isinstance(track, str) else track
    except McatuneError as exc:
        raise exc.within("track") from None
    try:
        pl = plant if isinstance(plant, PlantProfile) else load_plant_profile(plant)
    except McatuneError as exc:
        raise exc.within("plant") from None
    if scale_criterion not in SCALE_CRITERIA:
        raise FieldError("scale_criterion",
                         f"must be one of {names(SCALE_CRITERIA)}, got {scale_criterion!r}")
    try:
        prof = study_profile(profile, scale_criterion)
    except McatuneError as exc:
        raise exc.within("criteria") from None
    return score(spec, params, tr, k, pl, prof, preset=preset or "custom")


def other_scale_rule(ride: ScoredRide, profile: str = "default") -> dict[str, Any]:
    """The ride's MF with C4*/J_sc on the other scale criterion than the one it was scored on (k_S
    for k_S1 and back): {scale_criterion, MF, level, G, C4}, so a face can print both, labelled."""
    other = "k_S" if ride.report.profile.scale_criterion == "k_S1" else "k_S1"
    d = criteria.evaluate(ride.motion, study_profile(profile, other)).as_dict()
    return {"scale_criterion": other, "MF": d["MF"], "level": d["level"], "G": d["G"], "C4": d["bits"]["C4"]}
