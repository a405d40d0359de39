"""``mcatune analyze``: frequency-domain and perception analysis of one MCA (thesis 5.2.2c, 5.2.3, D).

For the linear MCAs (CLRN, CLG, OpS, OpRN, OpT, OpTYM): Bode data of HP, LP and HP + LP (eq. 5.1,
Fig. 5.5), the Sinacori/Schroeder point at 1 rad/s with its region, and the Zaichik levels of the
break frequencies (``mcas.analysis.frequency``).  For every MCA: the ride on the track at scale k,
its MF, and the perceived-error indices beside the physical ones (``criteria.perception``).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from service import formatting
from service.cli_common import InputError, dump_json, writing

BODE_TABLE_OMEGA = (0.1, 0.3, 1.0, 3.0, 10.0)
"""Frequencies (rad/s) of the human-readable Bode table."""


def analyze(mca: str, k: float = 0.4, *, preset: str | None = None, params_file: str | None = None,
            track: str = "s-curve", otolith: str = "Reid-Nahon", canal: str = "Reid-Nahon",
            thresholds: str = "Reid-Nahon") -> tuple[dict[str, Any], Any]:
    """(JSON-able analysis, the scored ride) of one MCA."""
    from criteria.perception import PerceptionConfig, PerceptionThresholds, perceived_errors
    from mcas.analysis.frequency import NotLinearMCAError, analyze_frequency
    from service.simulation import score_ride

    ride = score_ride(mca, k, preset=preset, params_file=params_file, track=track)
    cfg = PerceptionConfig(otolith=otolith, canal=canal,
                           thresholds=PerceptionThresholds.from_table(thresholds))
    perception = perceived_errors(ride.motion, cfg)
    try:
        freq = analyze_frequency(ride.spec, ride.params, Ts=ride.motion.Ts, k=ride.k)
        freq_d, freq_err = freq.as_dict(), None
    except NotLinearMCAError as exc:
        freq, freq_d, freq_err = None, None, str(exc)
    rep = ride.report.as_dict()
    out = {"mca": ride.spec.name, "scale": ride.k, "preset": ride.preset, "track": ride.track.name,
           "MF": rep["MF"], "level": rep["level"], "k_S": rep["k_S"], "e_f_sh": rep["e_f_sh"],
           "frequency": freq_d, "frequency_error": freq_err, "perception": perception.as_dict(),
           "assumptions": list(dict.fromkeys([*(freq.assumptions if freq else ()), *perception.assumptions,
                                              *ride.motion.assumptions, *rep.get("assumptions", [])]))}
    return out, (ride, freq, perception)


def human_report(d: dict[str, Any]) -> str:
    lines = [f"{d['mca']} on {d['track']}, k = {d['scale']:g}, preset {d['preset']}: MF = {d['MF']} "
             f"({d['level']}), k_S = {d['k_S']:.3f}", ""]
    f = d["frequency"]
    if f is None:
        lines.append(f"frequency analysis: n/a — {d['frequency_error']}")
    else:
        omega = np.asarray(f["bode"]["omega"])
        rows = []
        for w in BODE_TABLE_OMEGA:
            i = int(np.argmin(np.abs(np.log(omega / w))))
            b = f["bode"]
            rows.append([f"{omega[i]:.3g}", f"{b['hp_db'][i]:.2f}", f"{b['hp_phase_deg'][i]:.1f}",
                         f"{b['lp_db'][i]:.2f}", f"{b['total_db'][i]:.2f}", f"{b['total_phase_deg'][i]:.1f}"])
        lines.append("Bode of the specific-force path (eq. 5.1, Fig. 5.5):")
        lines.append(formatting.table(["omega rad/s", "|HP| dB", "HP phase deg", "|LP| dB", "|HP+LP| dB",
                                       "HP+LP phase deg"], rows))
        s = f["sinacori"]
        lines.append("")
        lines.append(f"Sinacori/Schroeder at {s['frequency']:g} rad/s (on HP alone): gain k*|HP| = "
                     f"{s['gain']:.3f} (|HP| = {s['hp_gain']:.3f}), HP phase {s['phase_deg']:.1f} deg -> "
                     f"{s['region']} fidelity")
        for z in f["zaichik"]:
            lines.append(f"Zaichik {z['channel']}: break frequency {z['break_frequency']:.3g} rad/s "
                         f"({z['source']}) -> {z['level']}")
    lines.append("")
    lines.append("Perceived vs physical errors (threshold units, Tab. D.3):")
    rows = []
    for ch, c in d["perception"]["channels"].items():
        rows.append([ch, c["model"], f"{c['threshold']:.4g}", f"{c['physical_max']:.3f}",
                     f"{c['physical_rms']:.3f}", f"{100 * c['physical_share_above']:.1f}",
                     f"{c['perceived_max']:.3f}", f"{c['perceived_rms']:.3f}",
                     f"{100 * c['perceived_share_above']:.1f}"])
    lines.append(formatting.table(["channel", "model", "delta", "phys max", "phys rms", "phys >d %",
                                   "perc max", "perc rms", "perc >d %"], rows))
    lines += ["", f"{len(d['assumptions'])} assumptions in force (the decisions where the thesis is silent); "
                  "--json lists them"]
    return "\n".join(lines)


def cmd_analyze(args: argparse.Namespace) -> int:
    if args.preset and args.params:
        raise InputError("--preset and --params are mutually exclusive")
    d, (ride, freq, perception) = analyze(args.mca, args.scale, preset=args.preset, params_file=args.params,
                                          track=args.track, otolith=args.otolith, canal=args.canal,
                                          thresholds=args.thresholds)
    if args.plot:
        from service.analysis_plots import plot_analysis

        with writing(args.plot, "--plot"):
            plot_analysis(ride, freq, perception, args.plot)
    if args.json:
        print(dump_json(d))
    else:
        print(human_report(d))
        if args.plot:
            print(f"plot written to {args.plot}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("analyze", help="Bode HP+LP, Sinacori/Schroeder, Zaichik, perceived errors of an MCA",
                       description="Frequency-domain analysis of a linear MCA (thesis 5.2.2c eq. 5.1, 5.2.3: "
                                   "Bode of HP + LP, Sinacori/Schroeder gain and phase at 1 rad/s, Zaichik "
                                   "break-frequency levels) and, for every MCA, the ride's perceived errors "
                                   "through the otolith and canal models of appendix D.")
    p.add_argument("--mca", required=True, help="MCA name (case-insensitive)")
    p.add_argument("--preset", default=None, help="parameter preset (default: 'default')")
    p.add_argument("--params", default=None, metavar="FILE", help="YAML/JSON file of parameters")
    p.add_argument("--scale", type=float, default=0.4, help="outer scale factor k (default 0.4)")
    p.add_argument("--track", default="s-curve", help="built-in track name or a CSV file (default s-curve)")
    p.add_argument("--otolith", default="Reid-Nahon", help="otolith model: a Tab. D.1 source or an MCA model "
                                                           "(default Reid-Nahon)")
    p.add_argument("--canal", default="Reid-Nahon", help="canal model: a Tab. D.2 source or an MCA model "
                                                         "(default Reid-Nahon)")
    p.add_argument("--thresholds", default="Reid-Nahon",
                   help="Tab. D.3 threshold source (Reid-Nahon, Benson)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.add_argument("--plot", default=None, metavar="OUT.png", help="write the Bode, Sinacori and perception "
                                                                   "panels")
    p.set_defaults(func=cmd_analyze)
