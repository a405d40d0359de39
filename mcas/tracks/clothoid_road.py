"""Roads built from clothoids, driven with a speed profile bounded by a lateral-acceleration limit.

Road model (road design practice, e.g. the German RAA/RAL alignment rules): the curvature κ(s)
along the path length s is piecewise linear — straights (κ = 0), circular arcs (κ = ±1/R) and
clothoids between them (κ linear in s) — so κ is continuous and the lateral jerk bounded.
:class:`Road` holds the breakpoints (s_i, κ_i).

Speed model (the quasi-steady-state speed profile of lap-time simulation): on a grid of ``ds``,
v(s) = min(v_max, sqrt(a_lat_max/|κ(s)|)), then a forward pass limits the acceleration
(v_{i+1}² ≤ v_i² + 2·a_accel·ds) and a backward pass the braking (v_i² ≤ v_{i+1}² + 2·a_brake·ds).

Time history: s_{k+1} = s_k + v(s_k)·Ts on the Ts grid; f_Vy = a_Vy = v²κ (no banking),
ω_Vz = v·κ, ω_Vx = 0 and the path from eq. A.8-A.9 with Δl_k = v_k·Ts (the variable-speed form of
:func:`mcas.tracks.track.path_from_curvature`).  The longitudinal acceleration v̇ is not a target
of the roll/sway problem (SPEC §2: no surge) and is reported only in the assumptions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mcas.tracks.manoeuvres import ManoeuvreError
from mcas.tracks.track import Track, TrackPath

SPEED_GRID = 0.25
"""Path-length grid of the speed profile (m)."""


@dataclass(frozen=True)
class Road:
    """A planar road: curvature κ (1/m, + left) linear between the breakpoints at path lengths s (m)."""

    s: np.ndarray
    kappa: np.ndarray

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def curvature(self, s: np.ndarray) -> np.ndarray:
        return np.interp(s, self.s, self.kappa)


class RoadBuilder:
    """Appends straights, clothoids and arcs to a road, keeping κ continuous."""

    def __init__(self) -> None:
        self._s = [0.0]
        self._kappa = [0.0]

    @property
    def length(self) -> float:
        """Path length of the road so far (m)."""
        return self._s[-1]

    @property
    def kappa(self) -> float:
        """Curvature at the end of the road so far."""
        return self._kappa[-1]

    def straight(self, length: float) -> RoadBuilder:
        """A straight; the road must end straight before (κ = 0)."""
        if self.kappa != 0:
            raise ManoeuvreError("a straight must follow a clothoid back to curvature 0", field="road")
        return self._to(length, 0.0)

    def clothoid(self, length: float, kappa_end: float) -> RoadBuilder:
        """A clothoid: κ linear in s from the current curvature to ``kappa_end`` over ``length``."""
        return self._to(length, kappa_end)

    def arc(self, length: float) -> RoadBuilder:
        """A circular arc at the current curvature."""
        return self._to(length, self.kappa)

    def _to(self, length: float, kappa_end: float) -> RoadBuilder:
        if not (np.isfinite(length) and length > 0):
            raise ManoeuvreError(f"element length must be > 0, got {length!r}", field="road")
        self._s.append(self._s[-1] + float(length))
        self._kappa.append(float(kappa_end))
        return self

    def build(self) -> Road:
        if self.kappa != 0:
            raise ManoeuvreError("must end straight (curvature 0)", field="road")
        return Road(s=np.array(self._s), kappa=np.array(self._kappa))


@dataclass(frozen=True)
class SpeedLimits:
    """Driver limits of the speed profile (m/s, m/s²)."""

    v_max: float
    a_lat_max: float
    a_accel: float = 1.5
    a_brake: float = 2.5

    def __post_init__(self) -> None:
        for name in ("v_max", "a_lat_max", "a_accel", "a_brake"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ManoeuvreError(f"SpeedLimits.{name} must be > 0, got {value!r}")


def speed_profile(road: Road, limits: SpeedLimits, ds: float = SPEED_GRID) -> tuple[np.ndarray, np.ndarray]:
    """(s grid, v(s)): lateral-acceleration ceiling, then forward (accelerate) and backward (brake) passes.

    The grid holds the road's breakpoints, so |κ| is linear on every cell and its largest value on a
    cell is at one of its ends; the ceiling of a grid point uses the largest |κ| of the cells around
    it, so v interpolated linearly between grid points stays under sqrt(a_lat_max/|κ|) everywhere.
    """
    s = np.union1d(np.linspace(0.0, road.length, int(np.ceil(road.length / ds)) + 1), road.s)
    kappa = np.abs(road.curvature(s))
    worst = np.maximum(kappa, np.maximum(np.append(kappa[1:], 0.0), np.insert(kappa[:-1], 0, 0.0)))
    with np.errstate(divide="ignore"):
        v = np.minimum(limits.v_max, np.sqrt(limits.a_lat_max / worst))
    step = np.diff(s)
    for i in range(1, v.size):
        v[i] = min(v[i], np.sqrt(v[i - 1] ** 2 + 2 * limits.a_accel * step[i - 1]))
    for i in range(v.size - 2, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * limits.a_brake * step[i]))
    return s, v


def drive(name: str, road: Road, limits: SpeedLimits, Ts: float, description: str = "",
          assumptions: tuple[str, ...] = ()) -> Track:
    """The Track of ``road`` driven on its speed profile: f_Vy = v²κ, ω_Vz = vκ, ω_Vx = 0."""
    s_grid, v_grid = speed_profile(road, limits)
    s_t, v = [0.0], [float(v_grid[0])]
    while s_t[-1] < road.length:
        s_t.append(min(s_t[-1] + v[-1] * Ts, road.length))
        v.append(float(np.interp(s_t[-1], s_grid, v_grid)))
    s_t, v = np.array(s_t), np.array(v)
    kappa = road.curvature(s_t)
    kappa[-1] = 0.0  # the road ends straight: the last sample is on it
    a_y = v**2 * kappa
    t = np.arange(s_t.size) * Ts
    dl = v[:-1] * Ts
    heading = np.concatenate(([0.0], np.cumsum(dl * kappa[:-1])))
    x = np.concatenate(([0.0], np.cumsum(dl * np.cos(heading[:-1]))))
    y = np.concatenate(([0.0], np.cumsum(dl * np.sin(heading[:-1]))))
    path = TrackPath(x=x, y=y, heading=heading, kappa=kappa, v_x=v * np.cos(heading), v_y=v * np.sin(heading))
    a_long = np.gradient(v, Ts)
    note = (f"track {name}: clothoid road model (curvature piecewise linear in path length), speed "
            f"profile v <= min({limits.v_max * 3.6:.0f} km/h, sqrt({limits.a_lat_max:g} m/s^2 / |kappa|)), "
            f"accelerating <= {limits.a_accel:g} m/s^2, braking <= {limits.a_brake:g} m/s^2; "
            f"f_y = v^2*kappa; the longitudinal acceleration (|a_x| <= {np.max(np.abs(a_long)):.2f} m/s^2) "
            "is not a target (no surge, SPEC §2)")
    return Track(name=name, t=t, f_y=a_y, omega_x=np.zeros_like(t), omega_z=v * kappa, path=path,
                 description=description, assumptions=(*assumptions, note))
