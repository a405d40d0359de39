"""Human-readable tables for the CLI (thesis Tab. B.11 layout)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

B11_COLUMNS = ("x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E", "alpha", "omega_Sx", "omega_dot_Sx",
               "e_sh", "k_S", "k_a", "MF")


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(h) for h in header]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def report_bits(d: dict[str, Any], mca: str) -> str:
    """Tab. B.11 row, G bits and per-component bits of a report dict."""
    row = d["table_row"]
    out = ["Criteria bits (1 = satisfied, thesis Tab. B.11 layout):",
           table(("MCA", *B11_COLUMNS), [(mca, *(row[c] for c in B11_COLUMNS))]), "",
           f"MF = {d['MF']} ({d['level']}); G1..G4 = {d['G']}"]
    for name in ("C1", "C2", "C3", "C4", "C5"):
        comp = d["bits"].get(name, {})
        if isinstance(comp, dict):
            out.append(f"  {name}*: " + ", ".join(f"{k}={v}" for k, v in comp.items()))
    return "\n".join(out)


def mf_grid(t: dict[str, Any]) -> str:
    """Best MF per MCA x scale (Tab. 5.11 layout); thesis manual values in brackets."""
    on_thesis_ride = t.get("track", "s-curve") == "s-curve"
    thesis = t.get("thesis", {}) if on_thesis_ride else {}
    tscales = [f"{k:.2f}" for k in thesis.get("scales", [])]
    scales = t["scales"]
    rows = []
    for mca in t["mcas"]:
        cells = []
        for k in scales:
            c = t["cells"][mca].get(k)
            mf = "-" if c is None else str(c["MF"])
            if c is not None and c.get("k_S1") is not None:
                mf += f" @{c['k_S1']:.2f}"
            if c is not None and c.get("drivable") is False:
                mf += " !"
            ref = thesis.get("MF", {}).get(mca)
            if ref is not None and k in tscales:
                mf += f" ({ref[tscales.index(k)]})"
            cells.append(mf)
        rows.append((mca, *cells))
    free = k_free_section(t)
    if not rows:
        others = [tr for tr in t.get("tracks", []) if tr != t.get("track")]
        return (f"no finished studies with a fixed scale factor on {t.get('track', 's-curve')} (a preset "
                "that tunes k, such as ZyRo AT1, fills no cell): 'mcatune tune --mca zyro --scale 0.4 "
                "--budget 300' or 'mcatune sweep' fills one"
                + "".join(f"\n  fixed-k studies on another track: mcatune table --track {tr}"
                          for tr in others) + free)
    on = (f"the ride set {t['track']} (worst-ride MF)" if t.get("ride_set") else t.get("track", "s-curve"))
    head = (f"Best MF per MCA x outer scale factor k on {on}, @ k_S1 = k_S/k"
            + (" (thesis Tab. 5.11 manual values in brackets)" if on_thesis_ride else ""))
    undrivable = any(c.get("drivable") is False for row in t["cells"].values() for c in row.values())
    return (head + "\n"
            + table(("MCA", *[f"k={k}" for k in scales]), rows)
            + ("\n! the robot cannot drive the cell's best ride (infeasible: no drivable candidate found)"
               if undrivable else "") + free)


def k_free_section(t: dict[str, Any]) -> str:
    """The table's studies without a fixed-k column (``k_free``): k tuned or several fixed k."""
    free = t.get("k_free") or []
    if not free:
        return ""
    body = [(c["mca"], c["preset"],
             "free (tuned)" if c["k"] == "free" else ",".join(f"{s:g}" for s in c["scales"]),
             c["MF"], "-" if c["k_S"] is None else f"{c['k_S']:.3f}", f"{c['n_trials']}/{c['budget']}",
             c["status"], c["study_id"][:8]) for c in free]
    return ("\n\nStudies with k free or at several k (no fixed-k column; best per MCA and preset):\n"
            + table(("MCA", "preset", "k", "MF", "k_S", "trials", "status", "study"), body))


def scale_rule_line(ride: Any, other: dict[str, Any]) -> str:
    """Which scale criterion C4* judged, and the MF under the other one (``other_scale_rule``)."""
    prof = ride.report.profile
    used, lo, hi = prof.scale_bounds()
    rule = {"k_S1": "k_S1 = k_S/k", "k_S": "k_S = k*k_S1"}
    why = ("as mcatune table and every fixed-k study" if used == "k_S1" else "Tab. 5.9's range")
    return (f"C4* judged on {rule[used]} in [{lo:g}, {hi:g}] ({why}); on {rule[other['scale_criterion']]} "
            f"(--scale-criterion {other['scale_criterion']}) MF would be {other['MF']}")


def ride_report(ride: Any, other: dict[str, Any] | None = None) -> str:
    """Criteria table of one ride plus the indices and the assumptions in force; with ``other`` (the MF
    under the other scale criterion) the line that labels both."""
    d = ride.as_dict()
    out = [f"{ride.spec.name} on {ride.track.name}, k = {ride.k:g}, preset {ride.preset}", "",
           report_bits(d, ride.spec.name)]
    if other is not None:
        out.append(scale_rule_line(ride, other))
    pi, gc, ngc = d["performance_indicator"], d["good_criterion"], d["normalized_good_criterion"]
    out += ["", "Indices:",
            f"  k_S = {d['k_S']:.4f}  k_S1 = {d['k_S1']:.4f}  k_a = {d['k_a']:.4f}",
            f"  e*_f,sh = {d['e_f_sh']:.4f} m/s^2 (surge {d['e_f_sh_surge']:.4f})",
            f"  performance indicator  lambda1 = {pi['lambda1']:.4g}  lambda2 = {pi['lambda2']:.4g}",
            f"  good criterion         lambda1* = {gc['lambda1']:.4g}  lambda2* = {gc['lambda2']:.4g}",
            f"  normalized good crit.  lambda1& = {ngc['lambda1']:.4g}  lambda2& = {ngc['lambda2']:.4g}",
            "  penalties  " + "  ".join(f"{k}={v:.3g}" for k, v in d["penalties"].items()),
            f"  runtime {d['runtime_s'] * 1e3:.1f} ms", "",
            ride.motion.robot.text() + ("" if ride.feasible else "  => INFEASIBLE for the tuner"), "",
            "Assumptions in force:"]
    out += [f"  - {a}" for a in d["assumptions"]]
    return "\n".join(out)


def comparison_table(rides: Sequence[Any], others: Sequence[dict[str, Any]] | None = None) -> str:
    """One row per MCA: MF (and, with ``others``, the MF under the other scale criterion), bits, λ1&, λ2&,
    k_S, k_a, e*_f,sh, runtime."""
    other_name = others[0]["scale_criterion"] if others else None
    header = ("MCA", "MF", *((f"MF on {other_name}",) if others else ()), "level", *B11_COLUMNS[:-1],
              "lambda1&", "lambda2&", "k_S value", "k_a value", "e_f_sh", "ms")
    rows = []
    for i, r in enumerate(rides):
        d = r.as_dict()
        row = d["table_row"]
        ngc = d["normalized_good_criterion"]
        rows.append((r.spec.name, d["MF"], *((others[i]["MF"],) if others else ()), d["level"],
                     *(row[c] for c in B11_COLUMNS[:-1]),
                     f"{ngc['lambda1']:.3g}", f"{ngc['lambda2']:.3g}", f"{d['k_S']:.3f}",
                     f"{d['k_a']:.3f}", f"{d['e_f_sh']:.3f}", f"{d['runtime_s'] * 1e3:.1f}"))
    return table(header, rows)
