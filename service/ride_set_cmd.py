"""Ride sets at the CLI: ``mcatune tracks``, ``simulate --tracks`` (per-ride MF, held-out report) and
``tune --tracks`` (one parameter set tuned on several rides).

``tune --tracks a,b,c.csv --aggregate worst`` creates a ride-set study (``studies.config.Study`` with
``tracks``) and runs it like any ``tune``; :func:`report_ride_set` prints its result (also for
``studies show`` and ``studies resume``).  Its ``--json`` lists MF, G and cost per ride, and
``params``/``tracks`` at the top so the output file can be handed back as ``simulate --params FILE
--tracks ...``: rides of the tuning set are marked ``tuned``, the others ``held out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

from service import formatting
from service.cli_common import InputError, dump_json


def split_scales(text: str, flag: str) -> list[float]:
    """Comma-separated scale factors; an entry that is not a number is an error naming the flag (the
    range is the study model's check)."""
    try:
        return [float(k) for k in text.split(",")]
    except ValueError:
        raise InputError(f"expected comma-separated scale factors, e.g. 0.4,0.6, "
                         f"got {text!r}", field=f"{flag}") from None


def split_tracks(text: str, flag: str = "--tracks") -> list[str]:
    """Comma-separated track names / CSV paths; an empty entry is an error naming the flag."""
    names = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not n for n in names):
        raise InputError(f"expected comma-separated track names or CSV files, got {text!r}", field=f"{flag}")
    return names


# -- mcatune tracks ----------------------------------------------------------------------------------
def track_catalog() -> list[dict[str, Any]]:
    """Every built-in ride with its description and facts (peak f_y, peak jerk, duration)."""
    from mcas.tracks import TRACKS, track_facts

    return [{"name": name, "description": b.description, **track_facts(b()).as_dict()}
            for name, b in TRACKS.items()]


def cmd_tracks(args: argparse.Namespace) -> int:
    rows = track_catalog()
    if args.json:
        print(dump_json(rows))
        return 0
    print(formatting.table(("track", "peak f_y m/s^2", "peak jerk m/s^3", "duration s", "description"),
                           [(r["name"], f"{r['peak_f_y']:.2f}", f"{r['peak_jerk']:.1f}",
                             f"{r['duration_s']:.1f}", r["description"]) for r in rows]))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    tr = sub.add_parser("tracks", help="the built-in rides with peak f_y, peak jerk and duration")
    tr.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    tr.set_defaults(func=cmd_tracks)


# -- simulate --tracks -------------------------------------------------------------------------------
def _tuned_on(params_file: str | None) -> list[str]:
    """The tuning set named in a parameter file written by ``tune --tracks --json`` (else none)."""
    if not params_file:
        return []
    try:
        data = json.loads(Path(params_file).read_text())
    except (OSError, ValueError):
        return []
    tracks = data.get("tracks") if isinstance(data, dict) else None
    return [str(t) for t in tracks] if isinstance(tracks, list) else []


def simulate_rides(args: argparse.Namespace) -> int:
    """One parameter set on several rides: a per-ride MF table (held-out report)."""
    from service.simulation import score_ride

    if args.mca.lower() == "all" or args.plot or args.export:
        raise InputError("--tracks needs a single --mca and no --plot/--export")
    tracks = split_tracks(args.tracks)
    tuned_on = set(_tuned_on(args.params))
    rows = []
    for name in tracks:
        ride = score_ride(args.mca, args.scale, preset=args.preset, params_file=args.params, track=name,
                          plant=args.plant, profile=args.criteria)
        d = ride.report.as_dict()
        role = ("tuned" if name in tuned_on else "held out") if tuned_on else None
        rows.append({"track": ride.track.name if name.endswith(".csv") else name, "role": role,
                     "MF": d["MF"], "level": d["level"], "G": d["G"], "k_S": d["k_S"], "k_a": d["k_a"],
                     "e_f_sh": d["e_f_sh"], "runtime_s": ride.runtime_s,
                     "assumptions": list(dict.fromkeys([*ride.track.assumptions, *d["assumptions"]]))})
        spec_name, preset = ride.spec.name, ride.preset
    summary = {"mca": spec_name, "scale": args.scale, "preset": preset, "rides": rows,
               "worst_MF": min(r["MF"] for r in rows), "rides_at_MF_ge_14": sum(r["MF"] >= 14 for r in rows)}
    if tuned_on:
        held = [r["MF"] for r in rows if r["role"] == "held out"]
        summary["held_out_worst_MF"] = min(held) if held else None
    if args.json:
        print(dump_json(summary))
        return 0
    print(f"{spec_name} with {preset} at k = {args.scale:g} on {len(rows)} rides")
    header = ("track", *(("role",) if tuned_on else ()), "MF", "level", "G1..G4", "k_S", "k_a", "e_f_sh")
    print(formatting.table(header, [(r["track"], *((r["role"],) if tuned_on else ()), r["MF"], r["level"],
                                     "".join(map(str, r["G"])), f"{r['k_S']:.3f}", f"{r['k_a']:.3f}",
                                     f"{r['e_f_sh']:.3f}") for r in rows]))
    print(f"worst MF {summary['worst_MF']}; {summary['rides_at_MF_ge_14']} of {len(rows)} rides at MF >= 14")
    return 0


# -- tune --tracks -----------------------------------------------------------------------------------
def ride_set_fields(args: argparse.Namespace) -> dict[str, Any]:
    """The ride-set fields of the study ``tune --tracks`` (or each cell of ``sweep --tracks``) creates:
    the rides, the aggregate (``q0.75``: aggregate 'quantile' with q = 0.75), the feasibility rule,
    ``tune --scales`` and, with ``--mf-first``, the MF-first weights.  The study model validates them
    (errors name its fields: ``aggregate``, ``tracks.1``, ``scales``: a ride set only)."""
    from tuner.ride_set import MF_FIRST_WEIGHTS

    fields: dict[str, Any] = {"aggregate": args.aggregate, "feasibility": args.feasibility}
    if args.tracks:
        fields["tracks"] = split_tracks(args.tracks)
    if getattr(args, "ride_scales", None):
        fields["scales"] = split_scales(args.ride_scales, "--scales")
    q = getattr(args, "q", None)
    if args.aggregate == "quantile":
        if q is None:
            raise InputError("--q: --aggregate quantile needs the quantile p, e.g. --q 0.75 "
                             "(or --aggregate q0.75)")
        fields["q"] = q
    elif q is not None:
        raise InputError(f"--q: only applies with --aggregate quantile, not {args.aggregate!r}")
    elif args.aggregate.startswith("q"):
        try:
            fields.update(aggregate="quantile", q=float(args.aggregate[1:]))
        except ValueError:
            pass  # left as given: the model refuses it, listing the valid names
    if args.mf_first:
        fields["weights"] = MF_FIRST_WEIGHTS.as_dict()
    return fields


def ride_rows(best: dict[str, Any]) -> list[dict[str, Any]]:
    """The per-ride list of a stored ride-set trial (``tune --tracks --json`` ``rides``)."""
    return [{"track": r["track"], "MF": r["MF"], "G": list(r["G"] or ()), "feasible": r["feasible"],
             "cost": r["cost"], "k_S": r["k_S"], "k_a": r["k_a"], "e_f_sh": r["e_f_sh"],
             "status": r["status"], "error": r["error"]} for r in best["rides"] or ()]


def ride_set_payload(info: dict[str, Any], wall: float | None, db: str) -> dict[str, Any]:
    """``tune --tracks --json``: the best aggregate, MF per ride, and ``params``/``tracks`` at the top
    (the file goes back into ``simulate --params FILE --tracks ...``)."""
    from studies.bounds import bound_hits
    from studies.config import Study

    study, best, ride = info["study"], info["best"], info["ride"]
    config = Study.stored(study["config"])
    params, _ = config.problem().mca_params(best["params"])
    rides = ride_rows(best)
    ok = [r["MF"] for r in rides if r["MF"] is not None]
    return {"mca": study["mca"], "scale": config.problem().scale, "scales": list(config.scales),
            "tracks": list(config.tracks),
            "aggregate": config.ride_set().aggregate, "feasibility": config.feasibility,
            "study_id": study["id"], "status": study["status"],
            "best": {"number": best["number"], "params": best["params"], "cost": best["cost"],
                     "MF": best["MF"], "G": [best["G1"], best["G2"], best["G3"], best["G4"]],
                     "feasible": best["feasible"], "at_bounds": bound_hits(study["config"], best["params"])},
            "rides": rides, "worst_MF": min(ok) if ok else None,
            "rides_at_MF_ge_14": sum(mf >= 14 for mf in ok), "params": dataclasses.asdict(params),
            "evaluations": study["n_trials"], "budget": study["budget"], "sampler": study["sampler"],
            "sampler_options": study["config"].get("sampler_options") or {}, "seed": study["seed"],
            "preset": study["preset"], "held_params": study["config"].get("params") or {},
            "weights": study["config"].get("weights") or {},
            "wall_s": wall, "stored": True, "db": db,
            "assumptions": list(ride["report"]["assumptions"]) if ride else []}


def report_ride_set(info: dict[str, Any], args: argparse.Namespace, wall: float | None, db: str) -> None:
    """Print a ride-set study's result: JSON, or the assumptions, the per-ride table, the best
    parameters and where it is stored."""
    from service import outcome

    d = ride_set_payload(info, wall, db)
    if args.json:
        print(dump_json(d))
        return
    print(f"study {d['study_id']} [{d['status']}] in {db}")
    k = (", ".join(f"{v:g}" for v in d["scales"]) + " (every ride at each)" if d["scales"]
         else "free" if d["scale"] is None else format(d["scale"], "g"))
    print(f"tuned {d['mca']} with preset {d['preset']} on {len(d['tracks'])} rides at k = {k}, "
          f"aggregate '{d['aggregate']}', sampler {d['sampler']}, seed {d['seed']}")
    print(f"evaluations {d['evaluations']} of budget {d['budget']}" + (f" in {wall:.1f} s" if wall else ""))
    print(f"\nAssumptions in force ({len(d['assumptions'])}):")
    print("\n".join(f"  - {a}" for a in d["assumptions"]))
    print(f"\nbest trial #{d['best']['number']}: aggregate cost {d['best']['cost']:.6g}, "
          f"worst-ride MF {d['best']['MF']}")
    print(formatting.table(("track", "MF", "G1..G4", "cost", "k_S", "k_a"),
                           [(r["track"], r["MF"], "".join(map(str, r["G"])), f"{r['cost']:.4g}",
                             f"{r['k_S']:.3f}", f"{r['k_a']:.3f}") for r in d["rides"]]))
    from service.studies_cmd import print_best_params

    print_best_params(d["best"]["params"], d["best"]["at_bounds"], info["study"], db)
    print()
    print("\n".join(outcome.next_steps(info["study"], db)))


def add_ride_set_arguments(p: argparse.ArgumentParser, ride_scales: bool = False) -> None:
    """``--tracks``, ``--aggregate``, ``--mf-first`` and ``--feasibility`` of ``mcatune tune`` and
    ``mcatune sweep``; with ``ride_scales`` (``tune``) also ``--scales``."""
    from tuner.ride_set import AGGREGATES, FEASIBILITY

    p.add_argument("--tracks", default=None, metavar="A,B,C.csv",
                   help="tune on several rides (built-in names and CSV files, comma-separated) instead of "
                        "--track: a ride-set study, stored like any other")
    if ride_scales:
        p.add_argument("--scales", dest="ride_scales", default=None, metavar="K1,K2",
                       help="with --tracks: score every ride at each of these fixed outer scales k (one "
                            "parameter set for all of them; not with --scale)")
    p.add_argument("--aggregate", default="worst", metavar="NAME",
                   help=f"cost over the rides of --tracks: {', '.join(AGGREGATES)} (e.g. q0.75; "
                        "default worst)")
    p.add_argument("--q", type=float, default=None, metavar="P",
                   help="with --aggregate quantile: the quantile p, 0 < p < 1 (e.g. 0.75; same as q0.75)")
    p.add_argument("--mf-first", action="store_true",
                   help="with --tracks: rank by MF first (w_MF = 1000 below MF 14, violation term 1) and "
                        "drop the exponential penalties of eq. 5.18, which on a sharp ride swamp every other "
                        "ride")
    p.add_argument("--feasibility", default="every-ride", choices=FEASIBILITY,
                   help="with --tracks: a candidate is feasible when G1 holds on every ride (default), or "
                        "always (mf: G1 acts through MF only)")
