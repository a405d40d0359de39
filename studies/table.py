"""Best MF per MCA × scale factor — the layout of thesis Tab. 5.11 — from the stored studies."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from studies.store import Store


def thesis_table() -> dict[str, Any]:
    """The thesis's manually tuned Tab. 5.11 (packaged data) for comparison."""
    return json.loads(resources.files("studies").joinpath("data/thesis_table_5_11.json").read_text())


TABLE_TRACK = "s-curve"
"""The ride of the thesis's Tab. 5.11, the table's default."""


def best_mf_table(store: Store, sweep_id: str | None = None, track: str | None = None) -> dict[str, Any]:
    """{"track", "ride_set", "tracks", "scales", "mcas", "cells": {mca: {scale: {MF, study_id, k_S, k_S1,
    cost, drivable}}}, "k_free": [...]}.

    A cell holds the best finished study (highest MF, then lowest cost) on ``track`` (a ride set
    is named by its comma-joined rides; its MF is the worst ride's) at a fixed outer scale k;
    studies that tune k (AT1-style) have no fixed column and are left out.  Without ``track``: a
    sweep's own track (the track of its first study), else the s-curve of Tab. 5.11.  ``tracks``
    lists every track (or ride set) with a fixed-k study, to choose from.
    ``k_S1`` = k_S/k is what the MCA itself delivers of the requested k (eq. 5.15); a fixed-k
    study judges C4* on it (``tuner.cost.FIXED_K_SCALE_CRITERION``).  ``drivable`` says whether the
    robot can drive the cell's best ride (False: it cannot, so the study found no drivable candidate;
    None: stored before the robot check).
    ``k_free`` lists the studies on ``track`` that have no fixed-k column (:func:`studies_without_column`).
    """
    every = store.list_studies(sweep_id=sweep_id, config=False)
    studies = [s for s in every if s["scale"] is not None]
    if track is None:
        track = studies[0]["track"] if sweep_id and studies else TABLE_TRACK
    cells: dict[str, dict[str, dict[str, Any]]] = {}
    for s in studies:
        if s["best_MF"] is None or s["track"] != track:
            continue
        key = f"{s['scale']:.2f}"
        cur = cells.setdefault(s["mca"], {}).get(key)
        k_S1 = None if s["best_k_S"] is None else s["best_k_S"] / s["scale"]
        cand = {"MF": s["best_MF"], "study_id": s["id"], "k_S": s["best_k_S"], "k_S1": k_S1,
                "cost": s["best_cost"], "drivable": s.get("best_drivable"),
                "status": s["status"], "n_trials": s["n_trials"], "budget": s["budget"]}
        if cur is None or (cand["MF"], -(cand["cost"] or 0.0)) > (cur["MF"], -(cur["cost"] or 0.0)):
            cells[s["mca"]][key] = cand
    scales = sorted({k for row in cells.values() for k in row}, key=float)
    from mcas.registry import mca_names
    order = [m for m in mca_names() if m in cells] + sorted(m for m in cells if m not in mca_names())
    return {"track": track, "ride_set": "," in track, "tracks": sorted({s["track"] for s in studies}),
            "scales": scales, "mcas": order, "cells": cells,
            "k_free": studies_without_column([s for s in every if s["track"] == track])}


def studies_without_column(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The best study (highest MF, then lowest cost) per MCA and tuning preset among the rows that tune
    k (AT1-style, ``frontier``) or score every ride at several fixed k: {mca, preset, study_id, k
    ("free" or "several"), scales, MF, k_S, cost, status, n_trials, budget}, highest MF first."""
    from studies.kind import study_kind

    best: dict[tuple[str, str, str], dict[str, Any]] = {}
    for s in rows:
        kind = study_kind(s)
        if kind["k"] == "fixed" or s["best_MF"] is None:
            continue
        cand = {"mca": s["mca"], "preset": s["preset"], "study_id": s["id"], "k": kind["k"],
                "scales": kind["scales"], "MF": s["best_MF"], "k_S": s["best_k_S"], "cost": s["best_cost"],
                "status": s["status"], "n_trials": s["n_trials"], "budget": s["budget"]}
        key = (s["mca"], s["preset"], kind["k"])
        cur = best.get(key)
        if cur is None or (cand["MF"], -(cand["cost"] or 0.0)) > (cur["MF"], -(cur["cost"] or 0.0)):
            best[key] = cand
    return sorted(best.values(), key=lambda c: (-c["MF"], c["cost"] or 0.0, c["mca"]))
