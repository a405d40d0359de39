"""The time-history panels of thesis Fig. 5.15 for one ride, with the criteria thresholds as lines.

Each panel holds the simulated signal, the scaled target (Fig. 5.11: k·f_Vy, k·ω_Vx; zero on
the axes the track does not excite) and the bounds the well-tuned index checks (Tab. 5.8,
thresholds of Tab. 5.9 and the workspace box of the plant profile):

* f_y: the C3* band k_Sy·f_Vy ± k_e·δ_O about the shape-corrected target (eq. 5.4-5.5, the
  shape error Δf_sh = k_Sy·f_Vy − f_Sy must stay within k_e·δ_O);
* f_x: ± k_e·δ_O (the surge shape error ^C e*_f,sh, Tab. 6.1, target zero);
* ω_x, ω_y: ± ω_th; ω̇_x, ω̇_y: ± ω̇_th (C2*, pitch only when ``pitch_in_C2``);
* α: the plant's α box; φ, θ: ± tilt_max (|φ_S|, |θ_S| ≤ 30°, C1*);
* a_Sy (against k·f_Vy, the C5* ratio k_a) and S_y carry no pointwise bound;
* the robot's axes A1..A6 (degrees, the controller's convention) between their axis ranges
  (the KRSS check, ``mcas.plant.robot_check``), :func:`robot_axis_panels`.

Angles are shown in degrees (SPEC §1: degrees only at the edges); ``PanelSpec.display_factor``
is the documented SI → display conversion.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from criteria.profile import CriteriaProfile
from criteria.scale_factors import internal_scale_factor
from mcas.errors import McatuneError
from mcas.motion import Target
from mcas.plant.profile import WorkspaceLimits

RAD_TO_DEG = 180.0 / np.pi
DISPLAY_DECIMALS = 5
"""Decimal places of the drawn values (display units) in the JSON payload: 1e-5 is far below a pixel."""


class PanelDataError(McatuneError):
    """A ride artifact that cannot be drawn; the message names the series."""


@dataclass(frozen=True)
class PanelSpec:
    """One panel: the simulated channel of the best-ride series and its display unit."""

    key: str
    title: str
    channel: str
    si_unit: str
    display_unit: str
    display_factor: float = 1.0


FIG_5_15_PANELS: tuple[PanelSpec, ...] = (
    PanelSpec("f_y", "a) lateral specific force f_y", "f_y", "m/s^2", "m/s²"),
    PanelSpec("f_x", "surge specific force f_x", "f_x", "m/s^2", "m/s²"),
    PanelSpec("omega_x", "b) roll rate ω_x", "omega_x", "rad/s", "°/s", RAD_TO_DEG),
    PanelSpec("omega_y", "c) pitch rate ω_y", "omega_y", "rad/s", "°/s", RAD_TO_DEG),
    PanelSpec("omega_dot_x", "roll acceleration ω̇_x", "omega_dot_x", "rad/s^2", "rad/s²"),
    PanelSpec("omega_dot_y", "pitch acceleration ω̇_y", "omega_dot_y", "rad/s^2", "rad/s²"),
    PanelSpec("a_Sy", "d) lateral acceleration a_Sy", "a_Sy", "m/s^2", "m/s²"),
    PanelSpec("S_y", "lateral displacement S_y", "S_y", "m", "m"),
    PanelSpec("alpha", "rotation angle α", "alpha", "rad", "°", RAD_TO_DEG),
    PanelSpec("phi", "roll angle φ", "phi", "rad", "°", RAD_TO_DEG),
    PanelSpec("theta", "pitch angle θ", "theta", "rad", "°", RAD_TO_DEG),
)
"""The panels of Fig. 5.15 (a-e as printed, plus the remaining channels SPEC §8 lists)."""


@dataclass(frozen=True)
class Line:
    """One drawn curve in display units; ``role`` is simulated, target or threshold."""

    name: str
    role: str
    y: np.ndarray


@dataclass(frozen=True)
class Panel:
    key: str
    title: str
    unit: str
    lines: tuple[Line, ...]

    def as_dict(self, decimals: int = DISPLAY_DECIMALS) -> dict:
        return {"key": self.key, "title": self.title, "unit": self.unit,
                "lines": [{"name": ln.name, "role": ln.role, "y": np.round(ln.y, decimals).tolist()}
                          for ln in self.lines]}


@dataclass(frozen=True)
class Panels:
    t: np.ndarray
    k: float
    panels: tuple[Panel, ...]
    assumptions: tuple[str, ...]

    def as_dict(self, decimals: int = DISPLAY_DECIMALS) -> dict:
        """JSON-ready; values rounded to ``decimals`` places for display (the artifact keeps them all)."""
        return {"t": np.round(self.t, decimals).tolist(), "k": self.k,
                "panels": [p.as_dict(decimals) for p in self.panels], "assumptions": list(self.assumptions)}


def _channel(series: Mapping[str, Sequence[float]], name: str, n: int | None) -> np.ndarray:
    if name not in series:
        raise PanelDataError("missing from the ride", field=f"series.{name}")
    y = np.asarray(series[name], dtype=float)
    if y.ndim != 1 or (n is not None and y.size != n):
        raise PanelDataError(f"expected {n} samples, got shape {y.shape}", field=f"series.{name}")
    return y


def _const(name: str, value: float, n: int) -> Line:
    return Line(name, "threshold", np.full(n, float(value)))


def thresholds(spec: PanelSpec, f_S: np.ndarray, f_V: np.ndarray, profile: CriteriaProfile,
               limits: WorkspaceLimits) -> tuple[Line, ...]:
    """The bound lines of one panel, SI units (see the module docstring for the rules)."""
    n = f_S.size
    band = profile.k_e * profile.delta_O
    if spec.key == "f_y":
        k_Sy = float(internal_scale_factor(f_S, f_V))
        centre = k_Sy * f_V
        return (Line(f"k_Sy·k·f_Vy + k_e·δ_O (C3*, k_Sy = {k_Sy:.3f})", "threshold", centre + band),
                Line("k_Sy·k·f_Vy − k_e·δ_O", "threshold", centre - band))
    if spec.key == "f_x":
        return _const("+k_e·δ_O (surge C3*)", band, n), _const("−k_e·δ_O", -band, n)
    if spec.key in ("omega_x", "omega_y"):
        if spec.key == "omega_y" and not profile.pitch_in_C2:
            return ()
        return _const("+ω_th (C2*)", profile.omega_th, n), _const("−ω_th", -profile.omega_th, n)
    if spec.key in ("omega_dot_x", "omega_dot_y"):
        if spec.key == "omega_dot_y" and not profile.pitch_in_C2:
            return ()
        return (_const("+ω̇_th (C2*)", profile.omega_dot_th, n),
                _const("−ω̇_th", -profile.omega_dot_th, n))
    if spec.key == "alpha":
        lo, hi = limits.alpha
        return _const("α max (C1*)", hi, n), _const("α min", lo, n)
    if spec.key in ("phi", "theta"):
        return _const("+tilt_max (C1*)", limits.tilt_max, n), _const("−tilt_max", -limits.tilt_max, n)
    return ()


def _targets(spec: PanelSpec, target: Target, n: int) -> tuple[Line, ...]:
    if spec.key in ("f_y", "a_Sy"):
        return (Line("k·f_Vy (scaled target)", "target", np.asarray(target.f_y, dtype=float)),)
    if spec.key == "omega_x":
        return (Line("k·ω_Vx (scaled target)", "target", np.asarray(target.omega_x, dtype=float)),)
    if spec.key in ("f_x", "omega_y"):
        return (Line("target (0)", "target", np.zeros(n)),)
    return ()


def fig_5_15_panels(series: Mapping[str, Sequence[float]], target: Target, profile: CriteriaProfile,
                    limits: WorkspaceLimits, specs: Sequence[PanelSpec] = FIG_5_15_PANELS) -> Panels:
    """The Fig. 5.15 panels of one ride (``series`` of the best-ride artifact) against ``target``.

    The ride's samples must match the target's time grid (the track the study was tuned on).
    """
    t = _channel(series, "t", None)
    n = t.size
    if np.asarray(target.t).size != n:
        raise PanelDataError(f"the ride has {n} samples, the target track "
                             f"{target.track.name!r} {np.asarray(target.t).size}", field="series.t")
    f_V = np.asarray(target.f_y, dtype=float)
    panels = []
    for spec in specs:
        y = _channel(series, spec.channel, n)
        f_S = _channel(series, "f_y", n)
        lines = (Line("simulated", "simulated", y), *_targets(spec, target, n),
                 *thresholds(spec, f_S, f_V, profile, limits))
        panels.append(Panel(spec.key, spec.title, spec.display_unit,
                            tuple(Line(ln.name, ln.role, ln.y * spec.display_factor) for ln in lines)))
    assumptions = (
        "dashboard: the f_y band is k_Sy·k·f_Vy ± k_e·δ_O about the shape-corrected target (C3*, eq. 5.5); "
        "the thesis's Fig. 5.15 draws only the scaled target",
        "dashboard: angles and angular rates are shown in degrees (display_factor of the panel); "
        "angular accelerations in rad/s² as Tab. 5.9 states ω̇_th",
    )
    return Panels(t=t, k=float(target.k), panels=tuple(panels), assumptions=assumptions)


def robot_axis_panels(series: Mapping[str, Sequence[float]], robot: Mapping[str, Any]) -> tuple[Panel, ...]:
    """One panel per robot axis: the ride's axis history (``series["axes_deg"]``, degrees) between its
    range (the ``robot`` block of the report); () for a ride stored before the robot check."""
    if "axes_deg" not in series or not robot:
        return ()
    axes = np.asarray(series["axes_deg"], dtype=float)
    n = axes.shape[0]
    out = []
    for j, (name, info) in enumerate(robot["axes"].items()):
        lo, hi = info["range_deg"]
        verdict = "" if robot.get("feasible", True) else " (ride not drivable)"
        out.append(Panel(f"axis_{name}", f"robot axis {name}{verdict}", "°",
                         (Line("simulated", "simulated", axes[:, j]), _const(f"range min {lo:g}°", lo, n),
                          _const(f"range max {hi:g}°", hi, n))))
    return tuple(out)
