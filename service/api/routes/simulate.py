"""``POST /api/simulate``: one scored ride, as ``mcatune simulate --json`` (SPEC §8).

Inputs are resolved up front so that each error names its field; the ride itself runs in a
worker thread under a :class:`anyio.CapacityLimiter` of ``max_concurrent_simulations``.
An uploaded CSV track is checked by :func:`service.api.uploads.uploaded_track`.
"""

from typing import Annotated, Any

import anyio
from fastapi import APIRouter, Depends

from mcas.errors import McatuneError
from service.api.deps import get_settings, get_simulation_limiter
from service.api.errors import InputProblem
from service.api.models import SimulateRequest, SimulateResult
from service.api.routes.studies import WRITE_ERRORS
from service.api.security import require_token
from service.api.settings import ApiSettings
from service.api.uploads import uploaded_track
from service.encoding import jsonable
from service.simulation import parameter_preset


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
    except McatuneError as exc:
        raise InputProblem("mca", str(exc)) from None
    params = None
    if body.params is not None:
        params = make_params(spec.params_type, body.params, where="params")
    elif body.preset is not None:
        parameter_preset(spec, body.preset)
    try:
        criteria.get_profile(body.criteria)
    except (McatuneError, KeyError) as exc:
        raise InputProblem("criteria", str(exc).strip("'\"")) from None
    if body.track_csv is not None:
        track = uploaded_track(body.track_csv, settings.max_csv_bytes)
    else:
        track = get_track(body.track or "s-curve")
    return {"mca": spec.name, "k": body.scale, "preset": body.preset, "params": params, "track": track,
            "profile": body.criteria}


router = APIRouter(prefix="/api", tags=["simulate"])


@router.post("/simulate", response_model=SimulateResult, response_model_exclude_unset=True,
             dependencies=[Depends(require_token)], responses=WRITE_ERRORS)
async def simulate(body: SimulateRequest, settings: Annotated[ApiSettings, Depends(get_settings)],
                   limiter: Annotated[Any, Depends(get_simulation_limiter)]) -> dict[str, Any]:
    """Simulate one MCA on a track and score it: the ``simulate --json`` keys (MF, bits, penalties)."""
    from service.simulation import other_scale_rule, score_ride

    kwargs = _resolve(body, settings)

    def run() -> dict[str, Any]:
        ride = score_ride(**kwargs)
        out = {**ride.as_dict(), "scale_criterion": ride.report.profile.scale_criterion,
               "other_scale_criterion": other_scale_rule(ride, body.criteria)}
        if body.series:
            out["series"] = {**ride.series(), "ee_pose_columns": list(ride.motion.EE_POSE_COLUMNS)}
        return jsonable(out)

    try:
        return await anyio.to_thread.run_sync(run, limiter=limiter)
    except McatuneError as exc:
        raise InputProblem("params", f"the ride cannot be simulated with these inputs: {exc}") from None
