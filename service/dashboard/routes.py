"""The dashboard's own read endpoints, beside the REST API's, under ``/api/dashboard``:

* ``GET /meta`` — MF levels (Tab. 5.10), Tab. B.11 columns and groups, the thesis's bits
  (Tab. B.11-B.22), samplers, the default thresholds (Tab. 5.9), the dashboard's assumptions;
* ``GET /tracks/{name}`` — the Fig. 5.12 panels of a built-in track;
* ``GET /studies/{id}/track`` — the same for a study's own track (built-in, or its stored CSV);
* ``GET /studies/{id}/convergence`` — incumbent cost and MF vs evaluations;
* ``GET /studies/{id}/panels`` — the Fig. 5.15 panels of the best ride with threshold lines;
* ``GET /studies/{id}/parameters`` — the best parameters with their search bounds;
* ``GET /studies/{id}/best/params.yaml`` and ``/best/rsi.csv`` — the downloads.

Reads only; the store comes through ``Depends(get_store)`` (``app.state.store`` of ``create_app``).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Query, Request
from fastapi import Path as PathParam
from fastapi.responses import Response

from live.rsi import check_cycle
from service.api.deps import get_store
from service.dashboard.models import Convergence, Meta, Parameters, RidePanels, TrackPanels
from service.dashboard.settings import DashboardSettings
from studies.config import Text
from studies.store import Store, StoreError

Cycle = Annotated[float | None, Query(allow_inf_nan=False, description="RSI cycle in s, 0.004 or 0.012 (the "
                                      "controller's, live.rsi.CYCLES_S; default: the plant's rsi_cycle)")]
NOT_FOUND = {404: {"description": "unknown study or track, or nothing stored yet; `message` names the field"}}
StudyPath = Annotated[Text, PathParam(min_length=1, max_length=64, description="study id")]


def thesis_bits() -> dict[str, Any]:
    """The thesis's criteria bits of the manually tuned MCAs (Tab. B.11-B.22, packaged data)."""
    from criteria.thesis_reproduction import thesis_bits as packaged

    return packaged()


def meta(settings: DashboardSettings) -> dict[str, Any]:
    import criteria
    from criteria.report import TABLE_COLUMNS
    from criteria.well_tuned_index import LEVELS
    from mcas.registry import mca_names
    from tuner.samplers import DEFAULT_SAMPLER, SAMPLER_NAMES, SETTING_NAMES

    prof = criteria.get_profile("default")
    bits = thesis_bits()
    return {"levels": [{"name": name, "min_MF": lowest} for name, lowest in LEVELS],
            "b11_columns": list(TABLE_COLUMNS), "b11_groups": bits["groups"], "thesis_bits": bits["bits"],
            "thesis_bits_source": bits["source"], "samplers": list(SAMPLER_NAMES),
            "default_sampler": DEFAULT_SAMPLER,
            "sampler_settings": {name: list(SETTING_NAMES[name]) for name in SAMPLER_NAMES},
            "mcas": list(mca_names()),
            "thresholds": {"delta_O": prof.delta_O, "omega_th": prof.omega_th,
                           "omega_dot_th": prof.omega_dot_th, "k_e": prof.k_e},
            "poll_s": settings.poll_s, "assumptions": list(settings.assumptions())}


def _study(store: Store, study_id: str) -> dict[str, Any]:
    try:
        return store.get_study(study_id)
    except StoreError:
        raise HTTPException(404, f"study_id: unknown study {study_id!r}") from None


def _problem(row: dict[str, Any]):
    from studies.config import Study

    return Study.stored(row["config"]).problem()  # the record as stored: never validated again


def _best_trial(store: Store, row: dict[str, Any]) -> dict[str, Any]:
    best = store.trial(row["id"], row["best_number"]) if row["best_number"] is not None else None
    if best is None or best["status"] != "ok":
        raise HTTPException(404, f"study_id: study {row['id']!r} has no successful trial yet")
    return best


def rsi_csv_text(row: dict[str, Any], params: dict[str, Any], cycle: float | None) -> str:
    """Re-simulate ``params`` of the study ``row`` (:func:`studies.replay.replay`) and return the EE pose
    at the RSI cycle (default: the plant's) as CSV text."""
    from mcas.plant.rsi_export import write_rsi_csv
    from studies.config import Study
    from studies.replay import replay
    from tuner.cost import problem_context

    study = Study.stored(row["config"])
    ride = replay(study, params)
    plant = problem_context(study.problem()).plant
    with tempfile.TemporaryDirectory(prefix="mcatune-rsi-") as tmp:
        cycle = plant.rsi_cycle if cycle is None else cycle
        return write_rsi_csv(ride.motion, Path(tmp) / "ride.csv", cycle=cycle).read_text()


router = APIRouter(tags=["dashboard"])
"""Included by ``mount_dashboard`` under ``DashboardSettings.api_prefix``."""
StoreDep = Annotated[Store, Depends(get_store)]


async def get_dashboard_settings(request: Request) -> DashboardSettings:
    return request.app.state.dashboard


@router.get("/meta", response_model=Meta)
def get_meta(settings: Annotated[DashboardSettings, Depends(get_dashboard_settings)]) -> Any:
    """Levels (Tab. 5.10), B.11 columns, thesis bits (B.11-B.22), samplers, thresholds, assumptions."""
    return meta(settings)

@router.get("/tracks/{name}", response_model=TrackPanels, responses=NOT_FOUND)
def track(name: str) -> Any:
    """The Fig. 5.12 panels of a built-in track: XY path, curvature C_S, v_x, v_y (and f_y, ω_x)."""
    from mcas.tracks import get_track, track_names
    from service.dashboard.track_panels import fig_5_12_panels

    if name not in track_names():
        raise HTTPException(404, f"name: unknown track {name!r}; "
                                 f"built-in tracks: {', '.join(track_names())}")
    return fig_5_12_panels(get_track(name)).as_dict()

@router.get("/studies/{study_id}/track", response_model=TrackPanels, responses=NOT_FOUND)
def study_track(study_id: StudyPath, store: StoreDep) -> Any:
    """The Fig. 5.12 panels of the study's own track: a built-in one, or the CSV stored with it."""
    from service.dashboard.track_panels import fig_5_12_panels
    from tuner.cost import problem_context

    track = problem_context(_problem(_study(store, study_id))).track
    return fig_5_12_panels(track).as_dict()

@router.get("/studies/{study_id}/convergence", response_model=Convergence, responses=NOT_FOUND)
def get_convergence(study_id: StudyPath, store: StoreDep) -> Any:
    """Incumbent cost F and MF after each evaluation (feasibility-first ranking), running max MF."""
    from service.dashboard.convergence import convergence

    row = _study(store, study_id)
    out = convergence(store.trials(study_id)).as_dict()
    out.update({"study_id": study_id, "status": row["status"], "budget": row["budget"]})
    return out

@router.get("/studies/{study_id}/panels", response_model=RidePanels, responses=NOT_FOUND)
def panels(study_id: StudyPath, store: StoreDep) -> Any:
    """The Fig. 5.15 panels of the stored best ride against the scaled target, with threshold lines, and
    the robot's six axes between their ranges."""
    from mcas.motion import scale
    from service.dashboard.panels import fig_5_15_panels, robot_axis_panels
    from tuner.cost import problem_context

    row = _study(store, study_id)
    ride = store.get_artifact(study_id, "best_ride")
    if ride is None:
        raise HTTPException(404, f"study_id: study {study_id!r} has no best ride yet "
                                 "(it is stored when the study finishes)")
    ctx = problem_context(_problem(row))
    out = fig_5_15_panels(ride["series"], scale(ctx.track, ride["k"]), ctx.profile, ctx.plant.limits)
    payload = out.as_dict()
    payload["panels"] += [p.as_dict() for p in robot_axis_panels(ride["series"], ride["report"].get("robot"))]
    payload.update({"study_id": study_id, "mca": row["mca"], "track": row["track"],
                    "report": ride["report"]})
    return payload

@router.get("/studies/{study_id}/parameters", response_model=Parameters, responses=NOT_FOUND)
def parameters(study_id: StudyPath, store: StoreDep) -> Any:
    """The best trial's outer scale and MCA parameters, each with its search bounds."""
    from service.dashboard.parameters import parameter_rows

    row = _study(store, study_id)
    best = _best_trial(store, row)
    rows = parameter_rows(_problem(row), best["params"])
    return {"study_id": study_id, "trial": best["number"], "rows": [p.as_dict() for p in rows]}


@router.get("/studies/{study_id}/best/params.yaml", responses=NOT_FOUND)
def params_yaml(study_id: StudyPath, store: StoreDep) -> Response:
    """The best parameters as YAML (``mcatune simulate --params FILE`` reads it)."""
    from service.dashboard.parameters import params_yaml as to_yaml

    row = _study(store, study_id)
    text = to_yaml(row, _problem(row), _best_trial(store, row))
    return Response(text, media_type="application/x-yaml", headers={
        "Content-Disposition": f'attachment; filename="{row["mca"]}-{study_id[:8]}-params.yaml"'})

@router.get("/studies/{study_id}/best/rsi.csv", responses=NOT_FOUND)
def rsi_csv(study_id: StudyPath, store: StoreDep, cycle: Cycle = None) -> Response:
    """The best ride's EE pose and axis values on the KUKA RSI cycle (``t[s],x_E[m],…,psi_E[rad],
    A1[deg],…,A6[deg]``), re-simulated."""
    cycle = None if cycle is None else check_cycle(cycle, "cycle")
    row = _study(store, study_id)
    best = _best_trial(store, row)
    text = rsi_csv_text(row, best["params"], cycle)
    return Response(text, media_type="text/csv", headers={
        "Content-Disposition": f'attachment; filename="{row["mca"]}-{study_id[:8]}-rsi.csv"'})

