"""How a finished study compares with where it started, and what to run next (the end of ``tune``).

A study starts from the preset's parameter values (trial #0, ``start_from_preset``) and ranks
trials by the cost F of eq. 5.18, not by MF alone: when a tuning preset gives the MF term little
or no weight (ZyRo AT2/AT3 as printed in Tab. 5.13: w_MF = 0), the cheapest trial can have a
lower MF than the start point.  :func:`start_point_lines` compares the two and says why, with
the weights that explain it; :func:`next_steps` ends the output with where the result is stored
and the next commands.
"""

from __future__ import annotations

from typing import Any

from mcas.errors import McatuneError


def start_point_lines(start: dict[str, Any] | None, best: dict[str, Any], mca: str, preset: str) -> list[str]:
    """What tuning did against the start point (trial #0): MF and cost before → after, and a note
    naming the cause (the preset's weights) when the best trial's MF is the lower one."""
    if not start or start.get("status") != "ok" or start.get("MF") is None or best.get("MF") is None:
        return []
    lines = [f"start point (trial #0, the preset's values): MF {start['MF']} -> {best['MF']}, "
             f"cost F {start['cost']:.6g} -> {best['cost']:.6g}"]
    if best["MF"] >= start["MF"]:
        return lines
    try:
        from tuner.presets import load_tuning_preset

        w_mf = load_tuning_preset(mca, preset).weights.MF
    except McatuneError:
        w_mf = None
    why = ("its cost F does not contain MF (w_MF = 0)" if w_mf == 0
           else f"its cost F weighs MF by w_MF = {w_mf:g} against the penalties" if w_mf is not None
           else "the cost F, not MF, ranks the trials")
    return [*lines, f"note: the best trial's MF is below the start point's: preset {preset} minimises the "
                    f"penalties of eq. 5.18 and {why}; preset 'default' tunes for MF first"]


def db_option(db: str) -> str:
    """`` --db URL`` for a command line, empty for the default database."""
    return "" if db == "sqlite:///mcatune.db" else f" --db {db}"


DASHBOARD_URL = "http://127.0.0.1:8000/dashboard"
"""Where ``mcatune serve`` shows the dashboard by default (its --host/--port, ``DashboardSettings.path``)."""


def next_steps(study: dict[str, Any], db: str) -> list[str]:
    """The closing lines: where the study is stored and the commands that go on from it, each leading to
    this study: its page on the dashboard, and the row of ``mcatune table`` that shows it (a study with
    k tuned or at several k has no fixed-k cell: the table lists it below the grid)."""
    from studies.kind import study_kind

    db_arg = db_option(db)
    kind = study_kind(study)
    track = study.get("track") or "s-curve"
    on = "" if track == "s-curve" else f" --track {track}"
    where = {"fixed": f"is in its cell at k = {study.get('scale'):g}" if study.get("scale") else "",
             "free": "is listed under 'Studies with k free or at several k' (it tunes k: no fixed-k cell)",
             "several": "is listed under 'Studies with k free or at several k' (scored at k = "
                        + ", ".join(f"{s:g}" for s in kind["scales"]) + ")"}[kind["k"]]
    return [f"Stored: study {study['id']} in {db}",
            "Next:",
            f"  mcatune studies show {study['id'][:8]}{db_arg}  -- configuration, best trial, criteria",
            f"  mcatune table{on}{db_arg}  -- best MF per MCA x scale factor; this study {where}",
            f"  mcatune serve{db_arg}  -- then open {DASHBOARD_URL}/study.html?id={study['id']} (this study; "
            f"the overview at {DASHBOARD_URL}/)"]
