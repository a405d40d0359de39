"""``POST /api/simulate``: one scored ride, as ``mcatune simulate --json`` (SPEC §8).

Inputs are resolved up front so that each error names its field; the ride itself runs in a
worker thread under a :class:`anyio.CapacityLimiter` of ``max_concurrent_simulations``.
An uploaded CSV track is checked by :func:`service.api.uploads.uploaded_track`.
"""

from typing import Any

import anyio
from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse

from service.api.errors import InputProblem
from service.api.models import ApiModels
from service.api.routes.studies import WRITE_ERRORS
from service.api.settings import ApiSettings
from service.api.uploads import uploaded_track
from service.cli_common import _jsonable

SERIES_CHANNELS = ("t", "f_Vy", "a_Sy", "f_x", "f_y", "omega_x", "omega_y", "omega_dot_x", "omega_dot_y",
                   "S_y", "alpha", "phi", "theta", "psi")
"""Time histories returned with ``series: true`` (the panels of Fig. 5.15), SI units."""


def ride_series(motion) -> dict[str, Any]:
    out = {name: getattr(motion, name).tolist() for name in SERIES_CHANNELS}
    out["ee_pose"] = motion.ee_pose.tolist()
    out["ee_pose_columns"] = list(motion.EE_POSE_COLUMNS)
    return out


def _resolve(body, settings: ApiSettings) -> dict[str, Any]:
    """The keyword arguments of ``score_ride``; every problem an :class:`InputProblem` naming the field."""
    import criteria
    from mcas.algorithms.base import make_params
    from mcas.registry import get_mca
    from mcas.tracks import get_track

    if body.preset is not None and body.params is not None:
        raise InputProblem("params", "give either preset or params, not both")
    if body.track is not None and body.track_csv is not None:
        raise InputProblem("track_csv", "give either track or track_csv, not both")
    try:
        spec = get_mca(body.mca)
    except ValueError as exc:
        raise InputProblem("mca", str(exc)) from None
    params = None
    if body.params is not None:
        params = make_params(spec.params_type, body.params, where="params")
    elif body.preset is not None:
        try:
            spec.preset(body.preset)
        except ValueError as exc:
            raise InputProblem("preset", str(exc)) from None
    try:
        criteria.get_profile(body.criteria)
    except (ValueError, KeyError) as exc:
        raise InputProblem("criteria", str(exc).strip("'\"")) from None
    if body.track_csv is not None:
        track = uploaded_track(body.track_csv, settings.max_csv_bytes)
    else:
        track = get_track(body.track or "s-curve")
    return {"mca": spec.name, "k": body.scale, "preset": body.preset, "params": params, "track": track,
            "profile": body.criteria}


def router(settings: ApiSettings, models: ApiModels, auth) -> APIRouter:
    r = APIRouter(prefix="/api", tags=["simulate"])
    limiter = anyio.CapacityLimiter(settings.max_concurrent_simulations)
    SimulateRequest = models.SimulateRequest

    @r.post("/simulate", dependencies=[Depends(auth)],
            responses=WRITE_ERRORS)
    async def simulate(body: SimulateRequest) -> dict[str, Any]:
        """Simulate one MCA on a track and score it: the ``simulate --json`` keys (MF, bits, penalties)."""
        from service.simulation import score_ride

        kwargs = _resolve(body, settings)

        def run() -> dict[str, Any]:
            ride = score_ride(**kwargs)
            out = ride.as_dict()
            if body.series:
                out["series"] = ride_series(ride.motion)
            return _jsonable(out)

        try:
            payload = await anyio.to_thread.run_sync(run, limiter=limiter)
        except (ValueError, ArithmeticError) as exc:
            raise InputProblem("params", f"the ride cannot be simulated with these inputs: {exc}") from None
        return JSONResponse(payload)

    return r
