"""``mcatune validate thesis``: the thesis's own parameter values against its Tab. B.11-B.22.

Runs every MCA's ``thesis`` preset at k = 0.4 … 1.0 and prints, per MCA and in total, how
many of the 13 table columns (12 criterion bits and MF) agree with the printed rows
(``criteria.thesis_reproduction``), C3* read on the lateral shape error (``THESIS_CRITERIA``).
``--workspace robot`` adds whether the robot can drive each ride (the KRSS check) and the joint
rules' agreement with the printed θ_E, α and C1 columns beside the box's.
"""

from __future__ import annotations

import argparse
from typing import Any

from mcas.errors import McatuneError
from service import formatting
from service.cli_common import InputError, dump_json


def _split(names: str | None) -> list[str] | None:
    if names is None or names.lower() == "all":
        return None
    out = [n.strip() for n in names.split(",") if n.strip()]
    if not out:
        raise InputError("--mca: expected 'all' or a comma-separated list of MCA names")
    return out


CALIBRATED_BOX = "data/robocoaster_calibrated_box.yaml"
"""Packaged plant profile whose workspace box was inferred from the thesis's C1* bits
(``benchmarks/workspace_box.py``: calibrated on CLRN, ADRN, OpS, OpT, OpTNon, MPC)."""

CALIBRATED_TRACK = "s-curve-smooth"
"""The S-curve reading the calibrated box was inferred on (chosen on the calibration half among the
readings of ``benchmarks/workspace_box.py``: the Fig. 5.12b curvature profile is not recoverable)."""

WORKSPACES = ("box", "robot")
"""``--workspace``: the box columns only, or also the robot's KRSS check per cell and the joint rules."""

BOX_HELD_OUT = "CLG,ADSK,OpRN,OpTYM,ZyRo,exMPCFK"
"""The MCAs the calibrated box was not fitted on; ``--box calibrated`` reports them separately."""


def _plant_text(plant: str | None, box: str) -> str | None:
    if box == "default":
        return None
    if plant is not None:
        raise InputError("--box calibrated and --plant are mutually exclusive")
    from importlib import resources

    return resources.files("mcas.plant").joinpath(CALIBRATED_BOX).read_text()


def thesis_report(mcas: str | None = None, plant: str | None = None, criteria_profile: str | None = None,
                  preset: str = "thesis", held_out: str | None = None,
                  box: str = "default", track: str | None = None, workspace: str = "box") -> dict[str, Any]:
    """The JSON-able reproduction report (``criteria.thesis_reproduction.Reproduction.as_dict``).

    ``held_out`` (comma-separated MCA names) adds the agreement of that subset and of the rest
    separately, for a calibration made on the rest.  ``workspace="robot"`` adds, per cell, whether the
    robot can drive our ride (the KRSS check) and, in total, the agreement of the joint rules with
    the printed θ_E, α and C1 columns beside our box columns'.  The bits always judge C1* on the box
    columns, as the thesis's tables do (the plant's ``require_drivable`` is off for the comparison).
    """
    import criteria
    from criteria.thesis_reproduction import THESIS_CRITERIA, reproduce_thesis
    from mcas.plant.profile import load_plant_profile
    from mcas.registry import get_mca
    from mcas.tracks import get_track

    if box == "calibrated" and held_out is None:
        held_out = BOX_HELD_OUT
    if track is None:
        track = CALIBRATED_TRACK if box == "calibrated" else "s-curve"
    try:
        tr = get_track(track)
    except McatuneError as exc:
        raise exc.within("track") from None
    if workspace not in WORKSPACES:
        raise InputError(f"expected one of {', '.join(WORKSPACES)}, got {workspace!r}", field="workspace")
    text = _plant_text(plant, box)
    try:
        pl = load_plant_profile(plant, text=text).with_overrides(require_drivable=False)
    except McatuneError as exc:
        raise exc.within("plant") from None
    criteria_profile = THESIS_CRITERIA if criteria_profile is None else criteria_profile
    prof = criteria.get_profile(criteria_profile)
    rep = reproduce_thesis(_split(mcas), preset=preset, plant=pl, profile=prof, track=tr)
    out = rep.as_dict(robot=workspace == "robot")
    out.update({"preset": preset, "plant": pl.name, "track": tr.name, "criteria": criteria_profile,
                "workspace": workspace})
    held = _split(held_out)
    if held:
        held = [get_mca(m).name for m in held]
        out["held_out"] = {"mcas": held, **rep.for_mcas(held).total()}
        out["calibration"] = {"mcas": [m for m in rep.mcas if m not in held],
                              **rep.for_mcas(m for m in rep.mcas if m not in held).total()}
    return out


def _human(out: dict[str, Any], show_cells: bool) -> str:
    rows = []
    for name, s in out["per_mca"].items():
        rows.append((name, f"{s['bits_agree']}/{s['bits_total']}", f"{s['MF_equal']}/{s['cells']}",
                     " ".join(f"{m:>2}" for m in s["ours_MF"]), " ".join(f"{m:>2}" for m in s["thesis_MF"])))
    t = out["total"]
    lines = [f"Thesis reproduction: preset {out['preset']!r} of each MCA at k = {', '.join(out['scales'])}, "
             f"track {out['track']!r}, plant {out['plant']!r}, criteria {out['criteria']!r}, "
             "against Tab. B.11-B.22",
             formatting.table(("MCA", "bits", "MF equal", "MF ours", "MF thesis"), rows), "",
             f"total: {t['bits_agree']}/{t['bits_total']} bits ({100 * t['bits_share']:.1f} %), "
             f"MF equal in {t['MF_equal']}/{t['cells']} cells "
             f"(criterion bits without MF: {t['component_bits_agree']}/{t['component_bits_total']})"]
    for key in ("calibration", "held_out"):
        if key in out:
            s = out[key]
            lines.append(f"{key.replace('_', '-')} ({', '.join(s['mcas'])}): "
                         f"{s['bits_agree']}/{s['bits_total']} bits "
                         f"({100 * s['bits_share']:.1f} %), MF equal {s['MF_equal']}/{s['cells']}")
    if "robot" in out:
        lines += ["", _robot_text(out)]
    if show_cells:
        lines += ["", "Differing columns per cell (ours/thesis):"]
        for c in out["cells"]:
            if c["mismatched"]:
                diff = ", ".join(f"{col} {c['ours'][col]}/{c['thesis'][col]}" for col in c["mismatched"])
                lines.append(f"  {c['mca']:>8} k={c['k']}: {diff}")
                if c.get("robot") and not c["robot"]["drivable"]:
                    fv = c["robot"]["first_violation"]
                    lines.append(f"  {'':>8}        robot: not drivable, {fv['axis'] or 'wrist centre'} "
                                 f"{fv['limit']} at t = {fv['t_s']:.2f} s")
    return "\n".join(lines)


def _robot_text(out: dict[str, Any]) -> str:
    r = out["robot"]
    lines = [f"robot (KRSS check of our rides): drivable in {r['drivable']}/{r['cells']} cells"
             + (f"; first violations: {', '.join(f'{k} x{n}' for k, n in r['first_violations'].items())}"
                if r["first_violations"] else "")]
    rules = list(r["rules"])
    rows = [(col, str(a["box"]), *(str(a[rule]) for rule in rules)) for col, a in r["agreement"].items()]
    lines.append(f"agreement with the printed columns (cells of {r['cells']}): box columns, joint rules")
    lines.append(formatting.table(("column", "box", *rules), rows))
    return "\n".join(lines)


def cmd_validate(args: argparse.Namespace) -> int:
    out = thesis_report(args.mca, args.plant, args.criteria, args.preset, args.held_out, args.box, args.track,
                        args.workspace)
    print(dump_json(out) if args.json else _human(out, args.cells))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="reproduce the thesis: its own parameters against Tab. B.11-B.22",
                       description="Validation against the thesis. 'thesis': run every MCA's thesis preset "
                                   "at k = 0.4 ... 1.0 and compare each Tab. B.11-B.22 column (12 criterion "
                                   "bits and MF) with the printed rows, per MCA and in total.")
    what = p.add_subparsers(dest="what", required=True, metavar="WHAT")
    t = what.add_parser("thesis", help="thesis presets against Tab. B.11-B.22, bit by bit",
                        description="Run every MCA's thesis preset at k = 0.4 ... 1.0 and compare bit by bit "
                                    "with Tab. B.11-B.22 (1,092 bits = 12 MCAs x 7 k x 13 columns).")
    t.add_argument("--mca", default="all", help="'all' (default) or comma-separated MCA names")
    t.add_argument("--preset", default="thesis", help="parameter preset to run (default: thesis)")
    t.add_argument("--plant", default=None, metavar="FILE", help="plant profile YAML "
                                                                 "(default: packaged Robocoaster)")
    t.add_argument("--box", choices=("default", "calibrated"), default="default",
                   help="workspace box: the plant profile's (default) or the one inferred from the thesis's "
                        "C1* bits on half of the MCAs, on the smooth S-curve reading (the other half "
                        "reported as held out)")
    t.add_argument("--track", default=None,
                   help="built-in track or CSV (default s-curve; with --box calibrated the track it was "
                        f"calibrated on, {CALIBRATED_TRACK})")
    t.add_argument("--workspace", choices=WORKSPACES, default="box",
                   help="box (default): the table's box columns; robot: also whether the robot (KR 500-1, "
                        "KRSS check) can drive each ride, and the joint rules' agreement with the printed "
                        "theta_E, alpha and C1 columns beside the box's")
    t.add_argument("--criteria", default=None,
                   help="criteria profile (default lateral-C3: Tab. 5.9 with C3* on the lateral shape error, "
                        "as Ch. 5 judges it; 'default' also judges the surge shape error)")
    t.add_argument("--held-out", default=None, metavar="A,B", help="report these MCAs and the rest "
                   "separately")
    t.add_argument("--cells", action="store_true", help="list the differing columns of every cell")
    t.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    t.set_defaults(func=cmd_validate)
