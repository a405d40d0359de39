"""Tuning presets: criteria limits, weights and search ranges of one study (thesis 5.5, Tab. 5.13, C.1, C.2).

Presets are data: ``tuner/data/presets/<mca-lowercase>.yaml`` (format documented in
``zyro.yaml``).  Every registered MCA also has a ``default`` preset generated from
its parameter schema (:func:`default_preset`), so MCAs added later get one
automatically; a ``default`` entry in the YAML file replaces it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import yaml

import criteria
from mcas.algorithms.base import MCASpec
from mcas.data_files import read_yaml
from mcas.errors import McatuneError, names
from mcas.plant.profile import PlantProfile
from mcas.registry import get_mca
from tuner.cost import PLANT_GEOMETRY_PARAMS, SCALE_PARAM, CostWeights, TuningProblem, TuningProblemError
from tuner.space import Param, SearchSpace, SearchSpaceError

DEFAULT_PRESET_DECADES = 2.0
"""Width of a generated ``default`` range in decades, centred (geometrically) on the parameter default."""

DEFAULT_PRESET_SCALE = 0.4
"""Outer scale k of a generated ``default`` preset (the thesis's tuning point, ch. 5.4); overridable."""

DEFAULT_PRESET_WEIGHTS = CostWeights(P=256, omega=64, omega_dot=64, sc=4, tr=1, fsh=64, Wo=64, MF=1000,
                                     violation=100)
"""Weights of a generated ``default`` preset: ZyRo AT2 (Tab. 5.13) plus the MF-first and violation terms.

w_violation = 100 makes a 1 % relative excess of a criterion component cost 1, more than the
thesis's penalties differ within one MF level, so the search climbs out of an MF plateau
instead of wandering on it (MPC* at k = 0.6 reached MF 15 only with it: CHANGELOG.md).
"""

PRESET_KEYS = ("description", "source", "criteria", "weights", "scale", "space", "fixed", "base_preset",
               "assumptions")
PARAM_KEYS = ("low", "high", "log", "thesis")


class TuningPresetError(McatuneError):
    """A bad tuning preset (file or lookup); the message names the preset and the field."""


@dataclass(frozen=True)
class TuningPreset:
    """One study recipe: criteria profile, weights w_k (eq. 5.18), search space and the outer scale.

    ``scale`` is the fixed outer scale k (sweep-style) or None when k is in ``space`` (AT1-style).
    """

    mca: str
    name: str
    space: SearchSpace
    criteria: str = "default"
    weights: CostWeights = field(default_factory=CostWeights)
    scale: float | None = DEFAULT_PRESET_SCALE
    fixed: tuple[tuple[str, float], ...] = ()
    base_preset: str = "default"
    description: str = ""
    source: str = ""
    thesis_ranges: tuple[tuple[str, tuple[float, float]], ...] = ()
    assumptions: tuple[str, ...] = ()

    @property
    def tunes_scale(self) -> bool:
        return SCALE_PARAM in self.space.names

    def problem(self, track: str = "s-curve", plant: PlantProfile | None = None,
                scale: float | None = None) -> TuningProblem:
        """The :class:`TuningProblem` of this preset; ``scale`` replaces a fixed k (error if k is tuned)."""
        if scale is not None and self.tunes_scale:
            k = self.space.params[self.space.names.index(SCALE_PARAM)]
            raise TuningPresetError(f"preset {self.mca}/{self.name} tunes k in [{k.low}, {k.high}]; "
                                    "a fixed --scale needs a preset with a fixed k", field="scale")
        return TuningProblem(mca=self.mca, space=self.space, track=track, plant=plant, criteria=self.criteria,
                             weights=self.weights, fixed=self.fixed,
                             scale=None if self.tunes_scale else (self.scale if scale is None else scale),
                             base_preset=self.base_preset, assumptions=self.assumptions)


def default_preset(spec: MCASpec, scale: float = DEFAULT_PRESET_SCALE,
                   decades: float = DEFAULT_PRESET_DECADES) -> TuningPreset:
    """The generated ``default`` preset of an MCA from its schema (SPEC §6 "default preset").

    Log-flagged parameters with a positive default: [d·10^(−decades/2), d·10^(decades/2)] on a
    log scale, clipped to the admissible limits.  Other numeric parameters: the schema's tuning
    bounds on a linear scale; integer-flagged ones (horizons) as integer variables.  Boolean
    parameters, ``tune=False`` ones, plant geometry (``PLANT_GEOMETRY_PARAMS``) and ones without
    usable bounds are not tuned.
    k is fixed to ``scale``; weights are the ZyRo AT2 weights; criteria profile ``default``.
    """
    half = 10.0 ** (decades / 2.0)
    params = []
    for entry in spec.schema():
        d = entry["default"]
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not entry.get("tune", True):
            continue
        if entry["name"] in PLANT_GEOMETRY_PARAMS:
            continue
        lim_lo, lim_hi = entry["limits"]
        if entry["log"] and d > 0:
            lo, hi, log = max(d / half, lim_lo), min(d * half, lim_hi), True
            if lo <= 0:
                lo = d / half
        else:
            lo, hi = entry["bounds"]
            log = False
            if lo is None or hi is None:
                continue
            lo, hi = max(float(lo), lim_lo), min(float(hi), lim_hi)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            continue
        params.append(Param(entry["name"], float(lo), float(hi), log=log,
                            integer=bool(entry.get("integer", False))))
    return TuningPreset(
        mca=spec.name, name="default", space=SearchSpace(tuple(params)), criteria="default",
        weights=DEFAULT_PRESET_WEIGHTS, scale=float(scale), description=f"{spec.name}: generated default "
        f"preset (schema ranges, {decades:g} decades around the defaults, k = {scale:g})",
        source=f"mcatune default ({decades:g} decades around the tuned default; linear ones: the schema's "
               "tuning bounds)",
        assumptions=(f"preset {spec.name}/default: generated; log parameters in {decades:g} decades around "
                     "the defaults, others in the schema bounds; weights = ZyRo AT2 (Tab. 5.13) plus the "
                     "MF-first term w_MF = 1000 and the violation term w_violation = 100; k fixed at "
                     f"{scale:g}; criteria profile 'default'",))


FRONTIER_K = (0.4, 1.5)
"""Outer-scale range searched by the ``frontier`` preset (k ≤ 1.5, the faces' upper bound)."""

FRONTIER_WEIGHTS = CostWeights(P=256, omega=64, omega_dot=64, sc=0, tr=1, fsh=64, Wo=64, MF=1000,
                               MF_target=14, kS=100)
"""MF ≥ 14 first (w_MF = 1000), then the largest k_S (w_kS = 100), then the thesis's penalties.

No violation term here: it would also grade C5* (k_a), whose failure MF 14 allows, and so pull
the search away from the largest k_S.
"""


def frontier_preset(spec: MCASpec, k_range: tuple[float, float] = FRONTIER_K) -> TuningPreset:
    """The ``frontier`` preset: the default search space plus the outer scale k, MF ≥ 14 first.

    It searches the largest global scale k_S = k·k_S1 with MF ≥ 14 (thesis AT1 found 0.92 for
    ZyRo); J_sc is switched off (w_sc = 0) since k_S is the objective itself.
    """
    base = default_preset(spec)
    params = (*base.space.params, Param(SCALE_PARAM, float(k_range[0]), float(k_range[1])))
    return TuningPreset(
        mca=spec.name, name="frontier", space=SearchSpace(params), criteria="default",
        weights=FRONTIER_WEIGHTS, scale=None,
        description=f"{spec.name}: largest k_S with MF >= 14 (k in [{k_range[0]:g}, {k_range[1]:g}])",
        source=f"mcatune frontier (the default ranges; k in [{k_range[0]:g}, {k_range[1]:g}])",
        assumptions=(f"preset {spec.name}/frontier: default search space plus k in [{k_range[0]:g}, "
                     f"{k_range[1]:g}]; cost = 1000*max(0, 14 - MF) + 100*(1 - k_S) + the thesis's "
                     "penalties (w_sc = 0); criteria profile 'default'",))


GENERATED = {"default": default_preset, "frontier": frontier_preset}
"""Presets every registered MCA has, generated from its schema."""


def _preset_file(mca: str) -> dict[str, Any]:
    """``tuner/data/presets/<mca>.yaml`` (``{}`` when absent or empty)."""
    try:
        data = read_yaml(resources.files("tuner").joinpath(f"data/presets/{mca.lower()}.yaml"))
    except yaml.YAMLError as exc:
        raise TuningPresetError(f"tuning presets of {mca}: not valid YAML ({exc})") from None
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise TuningPresetError(f"tuning presets of {mca}: expected a mapping of preset names")
    return dict(data)


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise TuningPresetError(f"expected a finite number, got {value!r}", field=f"{where}")
    return float(value)


def _checked_mapping(data: Any, where: str, keys: tuple[str, ...], expected: str) -> Mapping[str, Any]:
    """``data`` as a mapping whose keys are all in ``keys``; errors name the first unknown key."""
    if not isinstance(data, Mapping):
        raise TuningPresetError(f"expected {expected}, got {data!r}", field=f"{where}")
    unknown = sorted(set(data) - set(keys))
    if unknown:
        raise TuningPresetError(f"unknown key; valid: {names(keys)}", field=f"{where}.{unknown[0]}")
    return data


def _criteria_and_weights(where: str, data: Mapping[str, Any]) -> tuple[str, CostWeights]:
    """The preset's criteria profile (must exist) and its weights w_k of eq. 5.18."""
    profile = data.get("criteria", "default")
    try:
        criteria.get_profile(profile)
    except (McatuneError, KeyError) as exc:
        raise TuningPresetError(f"{exc}", field=f"{where}.criteria") from None
    try:
        weights = CostWeights.from_mapping(data.get("weights", {}) or {}, where=f"{where}.weights")
    except TuningProblemError as exc:
        raise TuningPresetError(str(exc)) from None
    return profile, weights


def _search_range(spec: MCASpec, known: Mapping[str, Any], pw: str, pname: str,
                  entry: Any) -> tuple[Param, tuple[str, tuple[float, float]] | None]:
    """One ``space`` entry {low, high[, log][, thesis]}: its search variable and the thesis's range."""
    spec.check_parameter_name(pname, pw)
    if pname in PLANT_GEOMETRY_PARAMS:
        raise TuningPresetError("plant geometry, never a search variable", field=f"{pw}")
    _checked_mapping(entry, pw, PARAM_KEYS, "{low, high[, log]}")
    for key in ("low", "high"):
        if key not in entry:
            raise TuningPresetError("missing", field=f"{pw}.{key}")
    lo, hi = _number(entry["low"], f"{pw}.low"), _number(entry["high"], f"{pw}.high")
    lim_lo, lim_hi = known[pname]["limits"]
    if lo < lim_lo or hi > lim_hi:
        raise TuningPresetError(f"range [{lo}, {hi}] leaves the admissible range [{lim_lo}, {lim_hi}]",
                                field=f"{pw}")
    log = entry.get("log", False)
    if not isinstance(log, bool):
        raise TuningPresetError(f"expected true/false, got {log!r}", field=f"{pw}.log")
    try:
        param = Param(pname, lo, hi, log=log)
    except SearchSpaceError as exc:
        raise TuningPresetError(f"{exc}", field=f"{pw}") from None
    if "thesis" not in entry:
        return param, None
    rng = entry["thesis"]
    if not isinstance(rng, list) or len(rng) != 2:
        raise TuningPresetError(f"expected [low, high], got {rng!r}", field=f"{pw}.thesis")
    return param, (pname, (_number(rng[0], f"{pw}.thesis"), _number(rng[1], f"{pw}.thesis")))


def _outer_scale(where: str, data: Mapping[str, Any]) -> tuple[Param | None, float | None]:
    """``scale``: a fixed k (sweep-style) or {low, high}, k searched as a variable (AT1-style)."""
    scale_data = data.get("scale", DEFAULT_PRESET_SCALE)
    if isinstance(scale_data, Mapping):
        bad = sorted(set(scale_data) - {"low", "high"})
        if bad or "low" not in scale_data or "high" not in scale_data:
            raise TuningPresetError(f"expected a number or {{low, high}}, got {scale_data!r}",
                                    field=f"{where}.scale")
        lo, hi = _number(scale_data["low"], f"{where}.scale.low"), _number(scale_data["high"],
                                                                           f"{where}.scale.high")
        if not 0 < lo < hi:
            raise TuningPresetError(f"need 0 < low < high, got [{lo}, {hi}]", field=f"{where}.scale")
        return Param(SCALE_PARAM, lo, hi), None
    scale = _number(scale_data, f"{where}.scale")
    if scale <= 0:
        raise TuningPresetError(f"must be > 0, got {scale}", field=f"{where}.scale")
    return None, scale


def _fixed_values(spec: MCASpec, known: Mapping[str, Any], where: str, data: Mapping[str, Any],
                  searched: Mapping[str, Any]) -> tuple[tuple[str, float], ...]:
    """``fixed``: parameter values held during the search (none of them searched)."""
    fixed_data = data.get("fixed", {}) or {}
    if not isinstance(fixed_data, Mapping):
        raise TuningPresetError("expected a mapping of parameter values", field=f"{where}.fixed")
    fixed = []
    for pname, value in fixed_data.items():
        spec.check_parameter_name(pname, f"{where}.fixed.{pname}")
        if pname in searched:
            raise TuningPresetError("also in space", field=f"{where}.fixed.{pname}")
        fixed.append((pname, _number(value, f"{where}.fixed.{pname}")))
    return tuple(sorted(fixed))


def _base_and_notes(spec: MCASpec, where: str, data: Mapping[str, Any]) -> tuple[str, tuple[str, ...]]:
    """The base parameter preset (must exist) and the assumptions; description and source are strings."""
    base = data.get("base_preset", "default")
    try:
        spec.preset(base)
    except McatuneError as exc:
        raise TuningPresetError(f"{exc}", field=f"{where}.base_preset") from None
    assumptions = data.get("assumptions", []) or []
    if not isinstance(assumptions, list) or not all(isinstance(a, str) for a in assumptions):
        raise TuningPresetError("expected a list of strings", field=f"{where}.assumptions")
    for key in ("description", "source"):
        if not isinstance(data.get(key, ""), str):
            raise TuningPresetError("expected a string", field=f"{where}.{key}")
    return base, tuple(assumptions)


def parse_tuning_preset(spec: MCASpec, name: str, data: Any) -> TuningPreset:
    """Validate one preset mapping (see ``zyro.yaml``); errors name ``preset <MCA>/<name>.<field>``."""
    where = f"preset {spec.name}/{name}"
    data = _checked_mapping(data, where, PRESET_KEYS, "a mapping")
    known = {f["name"]: f for f in spec.schema()}
    profile, weights = _criteria_and_weights(where, data)
    space_data = data.get("space")
    if not isinstance(space_data, Mapping) or not space_data:
        raise TuningPresetError("expected a non-empty mapping of parameter ranges", field=f"{where}.space")
    ranges = [_search_range(spec, known, f"{where}.space.{pname}", pname, entry)
              for pname, entry in space_data.items()]
    params = [param for param, _ in ranges]
    thesis = tuple(rng for _, rng in ranges if rng is not None)
    scale_param, scale = _outer_scale(where, data)
    if scale_param is not None:
        params.append(scale_param)
    fixed = _fixed_values(spec, known, where, data, space_data)
    base, assumptions = _base_and_notes(spec, where, data)
    return TuningPreset(mca=spec.name, name=name, space=SearchSpace(tuple(params)), criteria=profile,
                        weights=weights, scale=scale, fixed=fixed, base_preset=base,
                        description=data.get("description", ""), source=data.get("source", ""),
                        thesis_ranges=thesis, assumptions=assumptions)


def tuning_presets(mca: str) -> dict[str, TuningPreset]:
    """Every tuning preset of ``mca`` (the generated ``default`` first, then the file's)."""
    spec = get_mca(mca)
    out = {name: build(spec) for name, build in GENERATED.items()}
    for name, data in _preset_file(spec.name).items():
        out[str(name)] = parse_tuning_preset(spec, str(name), data)
    return out


def tuning_preset_names(mca: str) -> list[str]:
    """Names of the tuning presets of ``mca`` (always includes ``default``)."""
    spec = get_mca(mca)
    return list(dict.fromkeys([*GENERATED, *map(str, _preset_file(spec.name))]))


def load_tuning_preset(mca: str, name: str = "default") -> TuningPreset:
    """One tuning preset by MCA (case-insensitive) and name (case-insensitive, e.g. ``AT1``)."""
    spec = get_mca(mca)
    file = _preset_file(spec.name)
    for key in file:
        if str(key).lower() == str(name).lower():
            return parse_tuning_preset(spec, str(key), file[key])
    if str(name).lower() in GENERATED:
        return GENERATED[str(name).lower()](spec)
    raise TuningPresetError(f"unknown tuning preset {name!r} for {spec.name}; "
                            f"known: {names(tuning_preset_names(spec.name))}")
