"""The one MCA interface (SPEC §4): parameter dataclasses, presets, run/step, registry entry.

Every MCA module defines a frozen parameter dataclass whose fields carry
``metadata={"unit", "bounds", "log", "doc"}`` and registers an ``MCASpec``.
Causal MCAs also provide a stepper with ``reset()`` / ``step(f_y, ω_x)`` that
reproduces ``run`` sample by sample (to 1e-12).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, Generic, Protocol, TypeVar

from mcas.data_files import read_yaml
from mcas.errors import FieldError, McatuneError
from mcas.errors import names as _names
from mcas.motion import MCAOutput, Target

P = TypeVar("P")


LIMIT_DECADES = 3.0
"""Where an admissible range is open (the default upper end, or a given ``±inf``), it ends this many
decades beyond the tuning bounds: at ±10^3 · max(|low|, |high|) of ``bounds``.  The MCAs' weights act
only through their ratios and their break frequencies and gains through their products with the
sample time, so three decades past the widest range the thesis or a preset searches is far outside
any useful tuning, yet small enough that the Riccati, ZOH and QP computations stay finite; a value
beyond it (``1e308``) is refused as input instead of overflowing in the first trial."""


def closed_limits(limits: tuple[float, float], bounds: tuple[float, float]) -> tuple[float, float]:
    """``limits`` with each infinite end replaced by the :data:`LIMIT_DECADES` end of ``bounds``."""
    reach = 10.0 ** LIMIT_DECADES * max(abs(float(bounds[0])), abs(float(bounds[1])))
    lo, hi = (float(v) for v in limits)
    return (-reach if math.isinf(lo) else lo, reach if math.isinf(hi) else hi)


def param(default: float, unit: str, bounds: tuple[float, float], doc: str, log: bool = False,
          limits: tuple[float, float] = (0.0, math.inf), integer: bool = False, tune: bool = True) -> Any:
    """A tunable MCA parameter: default, unit, tuning ``bounds``, meaning.

    ``limits`` is the admissible range checked on every input (held values, search ranges, presets):
    default non-negative, each open end closed by :func:`closed_limits` (finite always; a physical
    limit such as a tilt below 90° is given explicitly); ``bounds`` is the default tuning search
    range.  ``integer``: only whole numbers are valid (horizons); ``tune=False`` keeps the parameter
    out of generated search spaces (e.g. a sample time that must be a multiple of the track's Ts).
    """
    return field(default=default, metadata={"unit": unit, "bounds": bounds, "log": log, "doc": doc,
                                            "limits": closed_limits(limits, bounds), "integer": integer,
                                            "tune": tune})


@dataclass(frozen=True)
class StepOutput:
    """One sample of a causal MCA: simulator lateral acceleration and roll tilt."""

    a_Sy: float
    phi: float
    phi_dot: float


class Stepper(Protocol):
    def reset(self) -> None: ...

    def step(self, f_y: float, omega_x: float = 0.0) -> StepOutput: ...


@dataclass(frozen=True)
class MCASpec(Generic[P]):
    """Registry entry of one MCA."""

    name: str
    family: str
    thesis: str
    params_type: type
    run: Callable[[Target, Any], MCAOutput]
    stepper: Callable[[Any, float], Stepper] | None = None
    description: str = ""
    uses_plant: bool = False
    """True when ``run`` takes ``plant=`` (MCAs working in the plant's cylindrical geometry)."""
    check: Callable[[Any, float], None] | None = None
    """Raises a :class:`~mcas.errors.McatuneError` when these parameters cannot run on a track of
    sample time Ts: the checks ``run`` makes before simulating (the MPCs' whole-sample T_mpc, integer
    horizons, Nc <= Np), so a study is refused before its budget is spent."""

    @property
    def causal(self) -> bool:
        return self.stepper is not None

    def presets(self) -> dict[str, Any]:
        return load_presets(self.name, self.params_type)

    def preset(self, name: str) -> Any:
        presets = self.presets()
        if name not in presets:
            raise McatuneError(f"unknown preset {name!r} for {self.name}; known: {_names(sorted(presets))}")
        return presets[name]

    def preset_readings(self, name: str) -> tuple[str, ...]:
        """Readings of printed values that preset ``name`` takes (YAML ``readings``), for ``assumptions``."""
        return load_preset_readings(self.name).get(name, ())

    def schema(self) -> list[dict[str, Any]]:
        return param_schema(self.params_type)

    def check_parameter_name(self, name: str, field: str, *, also: tuple[str, ...] = ()) -> None:
        """The one rule on a parameter name, for every layer that takes one (a held value, a search
        range, a preset's entry): a parameter of this MCA, or one of ``also`` (e.g. the outer scale k)."""
        known = [f["name"] for f in self.schema()]
        if name not in known and name not in also:
            extra = f" or {_names(also)}" if also else ""
            raise FieldError(field, f"not a parameter of {self.name} (known: {_names(sorted(known))}{extra})")


def param_schema(params_type: type) -> list[dict[str, Any]]:
    """Name, default, unit, bounds, log flag and meaning of every parameter."""
    out = []
    for f in dataclasses.fields(params_type):
        md = f.metadata
        out.append({"name": f.name, "default": f.default, "unit": md.get("unit", ""),
                    "bounds": list(md.get("bounds", (None, None))), "log": bool(md.get("log", False)),
                    "limits": [float(v) for v in md.get("limits", (-math.inf, math.inf))],
                    "integer": bool(md.get("integer", False)), "tune": bool(md.get("tune", True)),
                    "doc": md.get("doc", "")})
    return out


def make_params(params_type: type, values: Mapping[str, Any], *, base: Any = None,
                where: str = "params") -> Any:
    """Build a parameter object from a mapping, naming any bad field.

    Unknown names, non-numeric or non-finite values, values outside the field's
    physical bounds and fractions for integer fields are rejected with a ValueError
    naming the field.
    """
    names = {f.name: f for f in dataclasses.fields(params_type)}
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise FieldError(where, f"unknown parameter(s) {_names(unknown)}; known: {_names(sorted(names))}")
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        f = names[key]
        if isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise FieldError(f"{where}.{key}", f"expected true/false, got {value!r}")
            kwargs[key] = value
            continue
        try:
            if isinstance(value, bool):  # float(True) would pass as 1.0
                raise TypeError
            v = float(value)
        except (TypeError, ValueError):
            raise FieldError(f"{where}.{key}", f"expected a number, got {value!r}") from None
        if not math.isfinite(v):
            raise FieldError(f"{where}.{key}", f"must be finite, got {value!r}")
        lo, hi = f.metadata.get("limits", (-math.inf, math.inf))
        if not lo <= v <= hi:
            raise FieldError(f"{where}.{key}", f"{v} outside its admissible range [{lo}, {hi}]")
        if f.metadata.get("integer") and abs(v - round(v)) > 1e-9:
            raise FieldError(f"{where}.{key}", f"expected a whole number (a horizon or count), got {v}")
        kwargs[key] = v
    obj = base if base is not None else params_type()
    return dataclasses.replace(obj, **kwargs)


RIDE_SET_PRESETS = "data/ride_set_presets.yaml"
"""The shipped ``default`` presets re-tuned on a ride set (written by benchmarks/retune_defaults.py)."""


def _read_yaml(path: str) -> Any:
    """A YAML data file of this package (``{}`` when absent or empty)."""
    return read_yaml(resources.files("mcas.algorithms").joinpath(path)) or {}


def _ride_set_default(mca: str) -> dict[str, Any] | None:
    entry = _read_yaml(RIDE_SET_PRESETS).get(mca.lower())
    return None if entry is None else dict(entry.get("params") or {})


def _preset_entries(mca: str) -> dict[str, Any]:
    return _read_yaml(f"data/presets/{mca.lower()}.yaml")


def load_preset_readings(mca: str) -> dict[str, tuple[str, ...]]:
    """Per preset of one MCA, the readings of printed values it takes (``readings`` in its YAML entry).

    A reading is a one-line statement (e.g. which printed constant is taken for which symbol) that
    outputs scoring the preset list among their ``assumptions``.
    """
    return {name: tuple(str(r) for r in (values.get("readings") or ()))
            for name, values in _preset_entries(mca).items()}


def load_presets(mca: str, params_type: type) -> dict[str, Any]:
    """Presets of one MCA from ``mcas/algorithms/data/presets/<mca>.yaml``.

    Each preset lists only the values that differ from the dataclass defaults.  Where
    ``data/ride_set_presets.yaml`` re-tunes the MCA, ``default`` is that ride-set preset and the
    dataclass defaults (tuned on the s-curve alone) stay available as ``s-curve``.
    """
    entry = _preset_entries(mca)
    presets = {"default": params_type()}
    retuned = _ride_set_default(mca)
    if retuned is not None:
        presets["s-curve"] = presets["default"]
        presets["default"] = make_params(params_type, retuned, where=f"ride-set preset {mca}/default")
    for name, values in entry.items():
        presets[name] = make_params(params_type, values.get("params", {}) or {},
                                    where=f"preset {mca}/{name}")
    return presets
