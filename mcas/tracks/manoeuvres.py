"""Parameterised planar driving manoeuvres at constant speed (SPEC §2 "Other tracks").

Every manoeuvre prescribes the lateral acceleration a_Vy(t) of a constant-speed vehicle and
is built through ``track_from_lateral_acceleration``: κ = a_Vy/v², ω_Vz = v·κ, ω_Vx = 0 and
the XY path from eq. A.8-A.9 (thesis A.4), so each exposes the same ``Track`` as the s-curve.

The thesis does not define these manoeuvres; the shapes and defaults below are ours:

- lateral acceleration shapes are sine lobes (lane changes, slalom) or clothoid-arc-clothoid
  trapezoids (corner), so curvature is continuous and starts and ends at zero;
- section lengths are converted to durations with v and rounded to whole samples of Ts;
- the peak of each lane change / slalom is solved (``scipy.optimize.brentq``) on the very
  path eq. A.8-A.9 integrates, so the requested lateral offset holds on the discrete path
  and not only in the small-angle approximation y ≈ v∫ψ dt.

Sign convention: positive a_Vy turns left (counter-clockwise seen from above, heading and
Y of the path grow), consistent with ``path_from_curvature``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.optimize import brentq

from mcas.errors import McatuneError
from mcas.tracks.track import DEFAULT_TS, Track, path_from_curvature, track_from_lateral_acceleration

KMH = 1 / 3.6
"""m/s per km/h."""


class ManoeuvreError(McatuneError):
    """A manoeuvre parameter is invalid or asks for an unreachable geometry."""


def _check_finite(params: object, positive: tuple[str, ...], non_negative: tuple[str, ...] = ()) -> None:
    """Validate dataclass fields by name; the error names ``Class.field``."""
    cls = type(params).__name__
    for f in fields(params):
        value = getattr(params, f.name)
        if isinstance(value, float | int) and not np.isfinite(value):
            raise ManoeuvreError(f"{cls}.{f.name} must be finite, got {value!r}")
    for name in positive:
        if getattr(params, name) <= 0:
            raise ManoeuvreError(f"{cls}.{name} must be > 0, got {getattr(params, name)!r}")
    for name in non_negative:
        if getattr(params, name) < 0:
            raise ManoeuvreError(f"{cls}.{name} must be >= 0, got {getattr(params, name)!r}")


def _samples(params: object, name: str, duration: float, minimum: int = 0) -> int:
    """Whole samples of Ts in ``duration``; error naming the field when too short."""
    n = int(round(duration / params.Ts))
    if n < minimum:
        raise ManoeuvreError(f"{type(params).__name__}.{name} is too short for Ts = {params.Ts} s: "
                             f"{n} samples, need at least {minimum}")
    return n


def _solve_peak(measure, target: float, unit_heading: np.ndarray, what: str) -> float:
    """Peak A > 0 with ``measure(A) = target`` while the heading stays below 90°.

    ``unit_heading`` is the heading of the unit-peak profile; the bracket [0, A_90] keeps
    |ψ| ≤ π/2 where ``measure`` (a lateral excursion) grows monotonically with A.
    """
    a_max = 0.5 * np.pi / np.max(np.abs(unit_heading))
    reachable = measure(a_max)
    if target > reachable:
        raise ManoeuvreError(f"{what} = {target} m is unreachable: at most {reachable:.3f} m "
                             "with the heading below 90 deg; lengthen the manoeuvre")
    return float(brentq(lambda a: measure(a) - target, 0.0, a_max, xtol=1e-14, rtol=1e-14))


def _lateral_shift(profile: np.ndarray, v: float, Ts: float) -> float:
    """Lateral displacement over a profile of a_Vy that starts and ends with heading 0 (eq. A.8-A.9)."""
    return float(path_from_curvature(np.append(profile, 0.0) / v**2, v, Ts).y[-1])


def _unit_heading(profile: np.ndarray, v: float, Ts: float) -> np.ndarray:
    return path_from_curvature(np.append(profile, 0.0) / v**2, v, Ts).heading


def sine_lane_change_profile(n: int) -> np.ndarray:
    """One period of sin(2πj/n), j = 0..n−1: unit lateral acceleration of a lane change.

    The discrete sum is zero, so the heading returns exactly to its initial value.
    """
    return np.sin(2 * np.pi * np.arange(n) / n)


def _lane_change_segment(params: object, field_name: str, length: float, offset: float,
                         profile=sine_lane_change_profile) -> np.ndarray:
    """a_Vy samples of one lane change of ``length`` m shifting the path by ``offset`` m.

    ``profile(n)`` is the unit lateral acceleration over n samples (default: one sine period).
    """
    p = params
    n = _samples(p, field_name, length / p.v, minimum=8)
    unit = profile(n)
    if offset == 0:
        return np.zeros(n)
    peak = _solve_peak(lambda a: _lateral_shift(a * unit, p.v, p.Ts), abs(offset),
                       _unit_heading(unit, p.v, p.Ts), f"{type(p).__name__}.offset")
    return np.sign(offset) * peak * unit


def _assemble(params: object, pieces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate straight-in, manoeuvre pieces and straight-out; returns (t, a_Vy)."""
    p = params
    n_in = _samples(p, "straight_in", p.straight_in)
    n_out = _samples(p, "straight_out", p.straight_out)
    a = np.concatenate([np.zeros(n_in), *pieces, np.zeros(n_out + 1)])
    return np.arange(a.size) * p.Ts, a


_SHAPE_NOTE = ("section lengths converted with v and rounded to whole samples of Ts; peak solved on the "
               "discrete eq. A.8-A.9 path so the offset is exact")


@dataclass(frozen=True)
class LaneChangeParams:
    """Single lane change: a_Vy = A·sin(2πτ) over ``length`` (our defaults: an everyday lane change)."""

    v: float = 50 * KMH        # m/s (50 km/h)
    offset: float = 3.5        # m, lateral offset at the end (+ left)
    length: float = 50.0       # m travelled during the lane change
    straight_in: float = 5.0   # s
    straight_out: float = 10.0  # s, lets the MCA wash out
    Ts: float = DEFAULT_TS

    def __post_init__(self) -> None:
        _check_finite(self, ("v", "length", "Ts"), ("straight_in", "straight_out"))


def lane_change(params: LaneChangeParams = LaneChangeParams()) -> Track:
    """Single lane change: heading returns to 0, path ends shifted by ``offset``."""
    p = params
    segment = _lane_change_segment(p, "length", p.length, p.offset)
    t, a = _assemble(p, [segment])
    return track_from_lateral_acceleration(
        "lane-change", t, a, p.v,
        description=f"Single lane change {p.offset} m over {p.length} m at {p.v * 3.6:.0f} km/h",
        assumptions=(f"track lane-change: sine lateral acceleration over the lane change "
                     f"(peak {np.max(np.abs(a)):.3f} m/s^2); {_SHAPE_NOTE}",))


@dataclass(frozen=True)
class DoubleLaneChangeParams:
    """ISO 3888-1-like double lane change: sections 1-5 of the standard's course.

    Section lengths are the standard's (15, 30, 25, 25, 15 m); the lateral offset 3.5 m is
    about the centre-line offset of its lanes for a 1.8 m wide car.  Decision: v = 50 km/h
    instead of the standard's 80 km/h — following the lane centre lines with sine lane
    changes at 80 km/h needs ≈ 17 m/s², beyond tyre grip; 50 km/h needs ≈ 6.8 m/s².
    """

    v: float = 50 * KMH          # m/s
    offset: float = 3.5          # m (+ left)
    entry_length: float = 15.0   # m, section 1 (straight)
    change_length: float = 30.0  # m, section 2 (lane change out)
    side_length: float = 25.0    # m, section 3 (straight in the side lane)
    return_length: float = 25.0  # m, section 4 (lane change back)
    exit_length: float = 15.0    # m, section 5 (straight)
    straight_in: float = 5.0     # s before section 1
    straight_out: float = 10.0   # s after section 5
    Ts: float = DEFAULT_TS

    def __post_init__(self) -> None:
        _check_finite(self, ("v", "change_length", "return_length", "Ts"),
                      ("entry_length", "side_length", "exit_length", "straight_in", "straight_out"))


def double_lane_change(params: DoubleLaneChangeParams = DoubleLaneChangeParams()) -> Track:
    """Double lane change: out by ``offset``, hold, back to the original lane and heading."""
    p = params
    out = _lane_change_segment(p, "change_length", p.change_length, p.offset)
    back = _lane_change_segment(p, "return_length", p.return_length, -p.offset)
    straight = [np.zeros(_samples(p, name, getattr(p, name) / p.v))
                for name in ("entry_length", "side_length", "exit_length")]
    t, a = _assemble(p, [straight[0], out, straight[1], back, straight[2]])
    return track_from_lateral_acceleration(
        "double-lane-change", t, a, p.v,
        description=f"ISO 3888-1-like double lane change {p.offset} m at {p.v * 3.6:.0f} km/h",
        assumptions=(f"track double-lane-change: ISO 3888-1 section lengths, lane centre offset "
                     f"{p.offset} m, v = {p.v * 3.6:.0f} km/h (standard: 80 km/h), sine lateral "
                     f"acceleration per lane change (peak {np.max(np.abs(a)):.3f} m/s^2); {_SHAPE_NOTE}",))


@dataclass(frozen=True)
class SlalomParams:
    """Slalom through ``n_cones`` cones ``cone_spacing`` apart, passed at ``amplitude``.

    Shape (ours): sine lobes of a_Vy, one per cone spacing, amplitudes
    [½, −1, +1, …, −1, ½]·A.  The half lobes enter and leave the weave so the heading
    oscillates symmetrically about 0 and, with an odd number of cones, the profile is
    time-symmetric: the path exits on the entry line with the entry heading.

    The cone line is the straight midway between the left and right extremes of the weave and
    ``amplitude`` is half the weave's peak-to-peak width, so every cone is passed at the same
    distance (the forward-Euler path of eq. A.8-A.9 shifts the weave by O(v·Ts·ψ) per lobe,
    which a cone line through the lobe ends would turn into unequal passes).  In the
    small-angle limit the cone line lies (π/2)·amplitude to the side of the entry line.
    """

    v: float = 10.0             # m/s (36 km/h)
    cone_spacing: float = 18.0  # m (common 18 m slalom)
    amplitude: float = 1.0      # m, lateral distance of the path from the cone line at a cone
    n_cones: int = 5            # odd, >= 3
    straight_in: float = 5.0    # s
    straight_out: float = 10.0  # s
    Ts: float = DEFAULT_TS

    def __post_init__(self) -> None:
        _check_finite(self, ("v", "cone_spacing", "amplitude", "n_cones", "Ts"),
                      ("straight_in", "straight_out"))
        if int(self.n_cones) != self.n_cones or self.n_cones % 2 != 1 or self.n_cones < 3:
            raise ManoeuvreError(f"SlalomParams.n_cones must be an odd integer >= 3 (so the path exits on "
                                 f"the entry line), got {self.n_cones!r}")


def slalom_profile(n_lobe: int, n_cones: int) -> np.ndarray:
    """Unit a_Vy of the slalom: (n_cones + 2) sine half-periods of n_lobe samples, ends halved."""
    tau = np.arange((n_cones + 2) * n_lobe) / n_lobe
    weight = np.ones(n_cones + 2)
    weight[[0, -1]] = 0.5
    return np.sin(np.pi * tau) * weight[(tau // 1).astype(int)]


def slalom(params: SlalomParams = SlalomParams()) -> Track:
    """Slalom: weave of ``n_cones`` passes, exits with the entry heading on the entry line."""
    p = params
    n_lobe = _samples(p, "cone_spacing", p.cone_spacing / p.v, minimum=8)
    unit = slalom_profile(n_lobe, int(p.n_cones))
    weave = slice(n_lobe, (int(p.n_cones) + 1) * n_lobe + 1)

    def passing_distance(a: float) -> float:
        """Half the peak-to-peak lateral width of the weave (m)."""
        return 0.5 * float(np.ptp(path_from_curvature(np.append(a * unit, 0.0) / p.v**2, p.v, p.Ts).y[weave]))

    peak = _solve_peak(passing_distance, p.amplitude, _unit_heading(unit, p.v, p.Ts),
                       "SlalomParams.amplitude")
    t, a = _assemble(p, [peak * unit])
    return track_from_lateral_acceleration(
        "slalom", t, a, p.v,
        description=f"Slalom, {p.n_cones} cones {p.cone_spacing} m apart, passed at {p.amplitude} m, "
                    f"{p.v * 3.6:.0f} km/h",
        assumptions=(f"track slalom: sine lobes [1/2, -1, +1, ..., 1/2] of lateral acceleration, one per "
                     f"cone spacing (peak {peak:.3f} m/s^2); cone line midway between the weave's extremes; "
                     f"{_SHAPE_NOTE}",))


@dataclass(frozen=True)
class CornerParams:
    """Constant-radius corner with clothoid entry and exit (curvature linear in path length).

    Each clothoid of length L_c turns the heading by L_c/(2R); the arc turns the rest,
    |turn_angle| − L_c/R, which must be ≥ 0.
    """

    v: float = 10.0                # m/s (36 km/h)
    radius: float = 30.0           # m (a_Vy = v²/R = 3.33 m/s²)
    turn_angle: float = np.pi / 2  # rad, heading change (+ left)
    clothoid_length: float = 20.0  # m per clothoid
    straight_in: float = 5.0       # s
    straight_out: float = 10.0     # s
    Ts: float = DEFAULT_TS

    def __post_init__(self) -> None:
        _check_finite(self, ("v", "radius", "clothoid_length", "Ts"), ("straight_in", "straight_out"))
        if self.turn_angle == 0:
            raise ManoeuvreError("CornerParams.turn_angle must be non-zero")
        if self.clothoid_length / self.radius > abs(self.turn_angle):
            raise ManoeuvreError(
                f"CornerParams.clothoid_length = {self.clothoid_length} m is too long: two clothoids turn "
                f"{self.clothoid_length / self.radius:.3f} rad > |turn_angle| = "
                f"{abs(self.turn_angle):.3f} rad")

    @property
    def arc_length(self) -> float:
        """Length of the circular arc between the clothoids (m)."""
        return self.radius * abs(self.turn_angle) - self.clothoid_length


def corner(params: CornerParams = CornerParams()) -> Track:
    """Corner: straight, clothoid, arc of radius R, clothoid, straight."""
    p = params
    n_in = _samples(p, "straight_in", p.straight_in)
    n_out = _samples(p, "straight_out", p.straight_out)
    t_c, t_a = p.clothoid_length / p.v, p.arc_length / p.v
    t0 = n_in * p.Ts
    n = n_in + int(np.ceil((2 * t_c + t_a) / p.Ts)) + n_out + 1
    t = np.arange(n) * p.Ts
    peak = np.sign(p.turn_angle) * p.v**2 / p.radius
    a = np.interp(t, t0 + np.array([0.0, t_c, t_c + t_a, 2 * t_c + t_a]), [0.0, peak, peak, 0.0])
    return track_from_lateral_acceleration(
        "corner", t, a, p.v,
        description=f"Corner R = {p.radius} m, {np.degrees(p.turn_angle):.0f} deg, clothoids "
                    f"{p.clothoid_length} m, {p.v * 3.6:.0f} km/h",
        assumptions=(f"track corner: clothoid-arc-clothoid curvature (a_Vy = v^2/R = {abs(peak):.3f} m/s^2); "
                     "breakpoints at exact times, sampled on the Ts grid",))
