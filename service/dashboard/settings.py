"""Settings of the dashboard: where it is served and its documented display choices."""

from __future__ import annotations

from dataclasses import dataclass

from mcas.errors import McatuneError


class DashboardSettingsError(McatuneError):
    """A bad dashboard setting; the message names the field."""


@dataclass(frozen=True)
class DashboardSettings:
    """``path``: URL prefix of the pages (``/dashboard``); ``api_prefix``: the dashboard's own read
    endpoints (``/api/dashboard``). ``redirect_root``: ``GET /`` answers 307 → the overview when no
    other route claims ``/``. ``poll_s`` (3 s): how often the pages re-list studies to discover new
    jobs (progress itself arrives by the SSE stream).
    """

    path: str = "/dashboard"
    api_prefix: str = "/api/dashboard"
    redirect_root: bool = True
    poll_s: float = 3.0

    def __post_init__(self) -> None:
        for name in ("path", "api_prefix"):
            v = getattr(self, name)
            if not isinstance(v, str) or not v.startswith("/") or v.endswith("/") or len(v) < 2:
                raise DashboardSettingsError(f"expected a URL path like '/dashboard' "
                                             f"(leading, no trailing slash), got {v!r}", field=f"{name}")
        poll = self.poll_s
        if isinstance(poll, bool) or not isinstance(poll, (int, float)) or not 0 < poll < 3600:
            raise DashboardSettingsError(f"expected seconds in (0, 3600), got {self.poll_s!r}",
                                         field="poll_s")

    def assumptions(self) -> tuple[str, ...]:
        return (
            "dashboard: heatmap cells are coloured by the MF level of Tab. 5.10 (High 14-15, Medium 12-13, "
            "Low 8-11, Not satisfied < 8); the number in the cell is the MF itself",
            "dashboard: a cell shows the study with the highest MF (then lowest cost) at that fixed k, "
            "running ones included (studies.table); studies that tune k (AT1-style) have no column",
            f"dashboard: the pages re-list studies every {self.poll_s:g} s to find new jobs (poll_s); "
            "progress of each job comes from its SSE stream",
            "dashboard: the RSI CSV re-simulates the best trial (deterministic) and resamples the EE pose "
            "to the plant's RSI cycle unless ?cycle= (0.004 or 0.012 s, the controller's) is given",
        )
