"""Target rides (SPEC §2): the built-in track registry and CSV tracks.

``TRACKS`` maps each built-in name to a ``BuiltinTrack`` (its build function and default
parameters); ``get_track`` returns a built-in by name or reads a CSV file by path.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from mcas.errors import McatuneError, read_input_file
from mcas.tracks.csv_export import write_track_csv
from mcas.tracks.csv_import import CSVTrackLimits, TrackCSVError, read_track_csv
from mcas.tracks.iso_lane_change import IsoDoubleLaneChangeParams, iso_double_lane_change
from mcas.tracks.manoeuvres import (
    CornerParams,
    DoubleLaneChangeParams,
    LaneChangeParams,
    ManoeuvreError,
    SlalomParams,
    corner,
    double_lane_change,
    lane_change,
    slalom,
)
from mcas.tracks.road_rides import (
    CountryRoadParams,
    HighwayLaneChangeParams,
    RoundaboutParams,
    country_road,
    highway_lane_change,
    roundabout,
)
from mcas.tracks.s_curve import SCurveParams, s_curve
from mcas.tracks.s_curve_smooth import SmoothSCurveParams, s_curve_smooth
from mcas.tracks.track import (
    DEFAULT_TS,
    Track,
    TrackPath,
    path_from_curvature,
    track_from_lateral_acceleration,
)


@dataclass(frozen=True)
class BuiltinTrack:
    """A built-in track: ``build(params)`` with default ``params`` (a frozen dataclass with a Ts field)."""

    name: str
    build: Callable[[Any], Track]
    params: Any
    description: str

    def __call__(self, Ts: float | None = None, **overrides: Any) -> Track:
        """Build with the defaults, optionally another sample time and parameter overrides."""
        if Ts is not None:
            overrides["Ts"] = Ts
        return self.build(dataclasses.replace(self.params, **overrides))


TRACKS: MappingProxyType[str, BuiltinTrack] = MappingProxyType({
    entry.name: entry for entry in (
        BuiltinTrack("s-curve", s_curve, SCurveParams(),
                     "thesis default: Wilde-Maus S-curve at 3.6 m/s (5.4.1, A.4, reconstructed)"),
        BuiltinTrack("s-curve-smooth", s_curve_smooth, SmoothSCurveParams(),
                     "smooth variant: a_Vy = A sin|sin| over the S-curve, pi per hairpin"),
        BuiltinTrack("lane-change", lane_change, LaneChangeParams(), "single lane change 3.5 m at 50 km/h"),
        BuiltinTrack("double-lane-change", double_lane_change, DoubleLaneChangeParams(),
                     "ISO 3888-1-like double lane change at 50 km/h"),
        BuiltinTrack("slalom", slalom, SlalomParams(), "slalom, 5 cones 18 m apart at 36 km/h"),
        BuiltinTrack("corner", corner, CornerParams(), "90 deg corner R = 30 m with clothoids at 36 km/h"),
        BuiltinTrack("iso-double-lane-change", iso_double_lane_change, IsoDoubleLaneChangeParams(),
                     "ISO 3888-1 double lane change at its test speed 80 km/h, minimum-jerk path "
                     "through the gates"),
        BuiltinTrack("roundabout", roundabout, RoundaboutParams(),
                     "roundabout R = 14 m to the third exit, approach 50 km/h, lateral acceleration "
                     "<= 3.5 m/s^2"),
        BuiltinTrack("highway-lane-change", highway_lane_change, HighwayLaneChangeParams(),
                     "motorway lane change 3.75 m in 5 s at 120 km/h (minimum jerk)"),
        BuiltinTrack("country-road", country_road, CountryRoadParams(),
                     "procedural country road (seed 0): clothoid curves, <= 100 km/h and 3 m/s^2 lateral"),
    )
})
"""Built-in tracks by name (read-only)."""


@dataclass(frozen=True)
class TrackFacts:
    """What a ride asks of an MCA: peak |f_y| (m/s²), peak lateral jerk |df_y/dt| (m/s³), duration (s)."""

    peak_f_y: float
    peak_jerk: float
    duration_s: float

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def track_facts(track: Track) -> TrackFacts:
    """Peak |f_y|, peak |Δf_y/Ts| (the sampled jerk) and duration of ``track``."""
    jerk = np.abs(np.diff(track.f_y)) / track.Ts
    return TrackFacts(peak_f_y=float(np.max(np.abs(track.f_y))), peak_jerk=float(np.max(jerk, initial=0.0)),
                      duration_s=track.duration)


def track_names() -> tuple[str, ...]:
    """Names of the built-in tracks."""
    return tuple(TRACKS)


def get_track(name_or_path: str, Ts: float | None = None, *, resample: bool = False) -> Track:
    """A built-in track by name, or a CSV track by path (ending in ``.csv``).

    For a CSV file, ``Ts`` must match the file's sample time unless ``resample=True``.
    """
    if name_or_path.lower().endswith(".csv"):
        return read_track_csv(Path(name_or_path), Ts=Ts, resample=resample)
    if name_or_path not in TRACKS:
        raise McatuneError(f"unknown track {name_or_path!r}; known: {', '.join(TRACKS)} "
                         "(or a path to a .csv file)")
    return TRACKS[name_or_path](Ts)


def csv_snapshot(name_or_path: str) -> str | None:
    """The text of a CSV track file (what a study keeps, so a resume or a remote worker never
    depends on the file again); None for a built-in track name."""
    if not name_or_path.lower().endswith(".csv"):
        return None
    return read_input_file(name_or_path, encoding="utf-8-sig")


def resolve_track(name_or_path: str, csv_text: str | None = None) -> Track:
    """:func:`get_track`, except that a CSV track is read from its snapshot ``csv_text`` when given."""
    if csv_text is None:
        return get_track(name_or_path)
    return _csv_track(csv_text, Path(name_or_path).stem)


@functools.lru_cache(maxsize=16)
def _csv_track(csv_text: str, name: str) -> Track:
    """A CSV snapshot parsed once per process (a sweep validates the same upload for every cell)."""
    return read_track_csv(csv_text, name=name)


__all__ = [
    "DEFAULT_TS", "TRACKS", "BuiltinTrack", "CountryRoadParams", "HighwayLaneChangeParams",
    "IsoDoubleLaneChangeParams", "RoundaboutParams", "TrackFacts", "country_road", "highway_lane_change",
    "iso_double_lane_change", "roundabout", "track_facts", "CSVTrackLimits", "CornerParams",
    "DoubleLaneChangeParams",
    "LaneChangeParams", "ManoeuvreError", "SCurveParams", "SlalomParams", "SmoothSCurveParams", "Track",
    "TrackCSVError", "TrackPath", "corner", "csv_snapshot", "double_lane_change", "get_track", "lane_change",
    "path_from_curvature", "read_track_csv", "resolve_track", "s_curve", "s_curve_smooth", "slalom",
    "track_from_lateral_acceleration", "track_names", "write_track_csv",
]
