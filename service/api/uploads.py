"""An uploaded CSV track: CSV *text* in the JSON body (never a server path), at most
``max_csv_bytes`` (413 beyond); ``TrackCSVError`` names its data row and column."""

from mcas.tracks import read_track_csv
from mcas.tracks.track import Track
from service.api.errors import InputProblem


def uploaded_track(text: str, max_bytes: int, name: str = "upload") -> Track:
    """The track of ``track_csv`` text; every problem an :class:`InputProblem` on ``track_csv``."""
    size = len(text.encode())
    if size > max_bytes:
        raise InputProblem("track_csv", f"{size} bytes exceed the limit of {max_bytes} bytes",
                           status_code=413)
    if "\n" not in text:
        raise InputProblem("track_csv", "expected CSV text: a header row and data rows, one per line")
    try:
        return read_track_csv(text, name=name)
    except ValueError as exc:
        raise InputProblem("track_csv", str(exc)) from None
