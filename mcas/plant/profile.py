"""Robocoaster plant profile: geometry, centripetal compensation, workspace limits (SPEC §3).

The profile is data (``data/robocoaster.yaml``); every field can be overridden.
The workspace box is *ours*, not the thesis's (the real limits of Pham 2014 are
not in the text) and is reported as an assumption in every output.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mcas.errors import FieldError, McatuneError, names, read_input_file
from mcas.plant.kinematics import Kinematics, kinematics_from_mapping, kr500_1

EE_COORDINATES = ("x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E")


@dataclass(frozen=True)
class WorkspaceLimits:
    """Box limits of the EE pose and α plus the Aubert-effect tilt bound (C1*, J_P)."""

    x_E: tuple[float, float] = (-3.2, 3.2)
    y_E: tuple[float, float] = (-3.2, 3.2)
    z_E: tuple[float, float] = (1.8, 2.8)
    phi_E: tuple[float, float] = (-0.5, 0.5)
    theta_E: tuple[float, float] = (-0.5, 0.5)
    psi_E: tuple[float, float] = (-np.pi, np.pi)
    alpha: tuple[float, float] = (-np.pi, np.pi)
    tilt_max: float = float(np.deg2rad(30.0))  # |φ_S|, |θ_S| ≤ 30° (C2, Aubert effect)

    def box(self) -> dict[str, tuple[float, float]]:
        """Lower/upper bound per pose coordinate (EE pose and α)."""
        return {name: getattr(self, name) for name in (*EE_COORDINATES, "alpha")}


@dataclass(frozen=True)
class PlantProfile:
    """Geometry and behaviour of the circular trajectory converter (thesis 3.2, 4.7).

    ``ee_initial`` is the EE start position in K_0 (eq. 3.2); the head sits at
    (−a_E, 0, b_E) in K_E with X_E down and Z_E forward, i.e. ``b_E`` radially
    outward and ``a_E`` above the EE; the head radius is R = x_E0 + b_E.
    Centripetal compensation tilts in pitch towards θ* = −asin(R·α̇²/g), with the
    pitch rate limited to ``pitch_rate_limit`` and pitch acceleration to
    ``pitch_accel_limit`` (the rotational thresholds, scaled by ``pitch_margin``).
    """

    name: str = "robocoaster"
    ee_initial: tuple[float, float, float] = (2.678, 0.0, 2.292)
    a_E: float = 0.55
    b_E: float = 0.35
    compensate_centripetal: bool = True
    pitch_rate_limit: float = float(np.deg2rad(6.0))
    pitch_accel_limit: float = 0.2
    pitch_margin: float = 0.9
    rsi_cycle: float = 0.012
    limits: WorkspaceLimits = field(default_factory=WorkspaceLimits)
    robot: Kinematics = field(default_factory=kr500_1)
    """The kinematic plant that drives the cabin (``robot:`` block; the KR 500-1 shipped)."""
    require_drivable: bool = True
    """A ride the robot cannot drive is infeasible (the KRSS check, thesis 4.7); False only for the
    thesis comparison, which judges C1* on the box columns alone."""
    assumptions: tuple[str, ...] = (
        "plant: workspace box (x_E, y_E in [-3.2, 3.2] m, z_E in [1.8, 2.8] m, phi_E, theta_E in "
        "[-0.5, 0.5] rad, psi_E and alpha in [-pi, pi]) is an mcatune default, not the thesis's "
        "(Pham 2014 limits not published)",
        "plant: centripetal compensation by pitch tilt theta* = -asin(R*alpha_dot^2/g), rate- and "
        "acceleration-limited to 0.9x the rotational thresholds",
        "plant: angular velocities are body rates of K_S from the Bryant-angle rates (eq. 3.4-3.5); "
        "missing derivatives by numpy.gradient (2nd-order central differences)",
    )

    @property
    def head_radius(self) -> float:
        return self.ee_initial[0] + self.b_E

    @property
    def head_height(self) -> float:
        return self.ee_initial[2] + self.a_E

    def with_overrides(self, **overrides: Any) -> PlantProfile:
        return replace(self, **overrides)


def _refuse_unknown(data: Mapping[str, Any], record: type, what: str) -> None:
    """A ValueError naming the keys of ``data`` that are no field of the dataclass ``record``."""
    unknown = set(data) - {f.name for f in fields(record)}
    if unknown:
        raise McatuneError(f"plant profile: unknown {what} {names(sorted(unknown))}")


def _limits_from_mapping(data: Mapping[str, Any]) -> WorkspaceLimits:
    _refuse_unknown(data, WorkspaceLimits, "workspace limit(s)")
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key == "tilt_max":
            kwargs[key] = float(value)
        else:
            lo, hi = (float(v) for v in value)
            if not lo < hi:
                raise McatuneError(f"plant profile: limits.{key} lower bound must be below upper bound")
            kwargs[key] = (lo, hi)
    return WorkspaceLimits(**kwargs)


def plant_profile_from_mapping(data: Mapping[str, Any]) -> PlantProfile:
    """Build a profile from parsed YAML, naming any bad field."""
    _refuse_unknown(data, PlantProfile, "field(s)")
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key == "limits":
            kwargs[key] = _limits_from_mapping(value or {})
        elif key == "ee_initial":
            kwargs[key] = tuple(float(v) for v in value)
        elif key == "assumptions":
            kwargs[key] = tuple(str(v) for v in value)
        elif key in ("name",):
            kwargs[key] = str(value)
        elif key == "compensate_centripetal":
            kwargs[key] = bool(value)
        elif key == "require_drivable":
            if not isinstance(value, bool):
                raise FieldError(f"plant.{key}", f"expected true or false, got {value!r}")
            kwargs[key] = value
        elif key == "robot":
            kwargs[key] = kinematics_from_mapping(value, "plant.robot")
        else:
            kwargs[key] = float(value)
    return PlantProfile(**kwargs)


def load_plant_profile(path: str | Path | None = None, *, text: str | None = None) -> PlantProfile:
    """Load a plant profile YAML (from ``text`` when given, e.g. a study's snapshot of the file);
    ``None`` loads the packaged default."""
    if text is None:
        if path is None:
            text = resources.files("mcas.plant").joinpath("data/robocoaster.yaml").read_text()
        else:
            text = read_input_file(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise McatuneError(f"plant profile {path or '<text>'}: not valid YAML ({exc})") from None
    return plant_profile_from_mapping(data or {})
