"""An uploaded CSV track: CSV *text* in the JSON body (never a server path), at most
``max_csv_bytes`` (413 beyond); ``TrackCSVError`` names its data row and column.  The same
function serves ``/api/simulate``, ``/api/studies`` and ``/api/sweeps``, so a track one of them
refuses, all refuse (a study never queues a ride whose every trial would fail)."""

from mcas.errors import McatuneError
from mcas.tracks import read_track_csv
from mcas.tracks.track import Track
from service.api.errors import InputProblem

SIMULABLE_TS = (1e-4, 1.0)
"""Sample times (s) a ride is simulated at: the thesis rides use 0.0125 s, the robot's RSI cycle is
4 or 12 ms; far outside (1e-300 s, 1e300 s) the discretised filters divide by zero or overflow."""


def check_simulable(track: Track, field: str = "track_csv") -> Track:
    """The track, or an :class:`InputProblem` on ``field`` if its sample time is out of range."""
    lo, hi = SIMULABLE_TS
    if not lo <= track.Ts <= hi:
        raise InputProblem(field, f"sample time Ts = {track.Ts:g} s is outside the range "
                                        f"{lo:g}..{hi:g} s that rides are simulated at")
    return track


def uploaded_track(text: str, max_bytes: int, name: str = "upload", field: str = "track_csv") -> Track:
    """The track of CSV text; every problem an :class:`InputProblem` on ``field`` (``track_csv``, or
    ``tracks_csv.<ride>`` of a ride set)."""
    size = len(text.encode())
    if size > max_bytes:
        raise InputProblem(field, f"{size} bytes exceed the limit of {max_bytes} bytes", status_code=413)
    if "\n" not in text:
        raise InputProblem(field, "expected CSV text: a header row and data rows, one per line")
    try:
        track = read_track_csv(text, name=name)
    except McatuneError as exc:
        raise InputProblem(field, str(exc)) from None
    return check_simulable(track, field)
