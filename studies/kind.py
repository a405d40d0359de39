"""What kind of study a stored row is: on one built-in ride, a CSV ride or a ride set; at a fixed outer
scale k, with k free (tuned, AT1-style) or at several fixed k (a multi-scale ride-set study).

Read from a full row (its ``config``) or a list row (the ``config_*`` fields of
``studies.store.KIND_COLUMNS``), so the CLI's list, the API's list and the dashboard's tables tell them
apart the same way.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def study_kind(row: Mapping[str, Any]) -> dict[str, Any]:
    """{rides: "track" | "csv" | "ride-set", n_rides, csv_rides, k: "fixed" | "free" | "several",
    scales} of a study row."""
    config = row.get("config") or {}
    scales = config.get("scales") if "config" in row else row.get("config_scales")
    track_csv = config.get("track_csv") if "config" in row else row.get("config_track_csv")
    tracks_csv = config.get("tracks_csv") if "config" in row else row.get("config_tracks_csv")
    rides = str(row.get("track") or "").split(",")
    ride_set = bool(config.get("tracks")) if "config" in row else len(rides) > 1
    several = list(scales or ())
    return {"rides": "ride-set" if ride_set else "csv" if track_csv else "track",
            "n_rides": len(config.get("tracks") or rides) if ride_set else 1,
            "csv_rides": bool(tracks_csv) or bool(track_csv),
            "k": "fixed" if row.get("scale") is not None else "several" if len(several) > 1 else "free",
            "scales": several}


def kind_label(kind: Mapping[str, Any], scale: float | None = None) -> tuple[str, str]:
    """(rides, k) as short labels for a table: ("ride set of 3 (CSV)", "k 0.4,0.6"), ("CSV ride", "free")."""
    rides = {"track": "built-in", "csv": "CSV ride",
             "ride-set": f"ride set of {kind['n_rides']}" + (" (CSV)" if kind["csv_rides"] else "")
             }[kind["rides"]]
    k = (f"{scale:g}" if kind["k"] == "fixed" and scale is not None
         else ",".join(f"{s:g}" for s in kind["scales"]) if kind["k"] == "several" else "free")
    return rides, k
