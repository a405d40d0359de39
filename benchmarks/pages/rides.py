"""docs/results/rides.md: the ride library, tuning on a ride set, the re-tuned defaults."""

from __future__ import annotations

from .core import fixed, provenance, rendering, table

SYMBOL = {
    "omega_Sx": "ω_x",
    "omega_dot_Sx": "ω̇_x",
    "omega_Sy": "ω_y",
    "omega_dot_Sy": "ω̇_y",
    "f_T": "f_T",
    "e_sh": "e_sh",
    "e_sh_surge": "e_sh_surge",
}


@rendering("rides.library", "ride_library.json")
def library(d: dict) -> str:
    rows = [
        (
            r["name"],
            fixed(r["peak_f_y"]),
            fixed(r["peak_jerk"], 1),
            fixed(r["duration_s"], 1),
            r["description"],
        )
        for r in d["rides"]
    ]
    return (
        table(("ride", "peak f_y m/s²", "peak jerk m/s³", "duration s", "what"), rows)
        + "\n\n"
        + provenance(d)
    )


@rendering("rides.clrn_set", "ride_set_clrn_k05.json", "ride_set_clrn_k05_mf_first.json")
def clrn_set(default: dict, mf_first: dict) -> str:
    mf = {r["track"]: r["MF"] for r in mf_first["rides"]}
    rows = [
        (r["track"], r["MF"], "".join(map(str, r["G"])), fixed(r["k_S"], 3), mf[r["track"]])
        for r in default["rides"]
    ]
    return (
        table(("ride", "MF", "G1..G4", "k_S", "MF with --mf-first"), rows)
        + "\n\n"
        + provenance(default, mf_first)
    )


def _failing(ride: dict) -> str:
    """'C2 ω_x, ω̇_x; C3 e_sh' from the failing components of one ride."""
    groups: dict[str, list[str]] = {}
    for f in ride["failing"]:
        group, name = f.split(".", 1)
        if group != "combined":
            groups.setdefault(group, []).append(SYMBOL.get(name, name))
    return "; ".join(f"{g} {', '.join(n)}" for g, n in groups.items())


@rendering("rides.frontier", "ride_set_frontier.json")
def frontier(d: dict) -> str:
    rows = []
    for step in d["frontier"]:
        cells = [
            f"**{r['MF']}**" if r["MF"] >= 14 else f"{r['MF']} ({_failing(r)})"
            for r in (step["rides"][t] for t in d["tracks"])
        ]
        rows.append((f"{step['k']:.2f}", *cells))
    return table(("k", *d["tracks"]), rows) + "\n\n" + provenance(d)


@rendering(
    "rides.double_lane_change",
    "ride_set_frontier_dlc.json",
    "ride_set_clrn_dlc_alone_k05.json",
    "ride_set_clrn_dlc_alone_k03.json",
)
def double_lane_change(front: dict, k05: dict, k03: dict) -> str:
    rows = [
        (f"{s['k']:.2f}", f"{front['budget']} ({front['weights']})", s["worst_MF"]) for s in front["frontier"]
    ]
    rows += [
        (f"{d['scale']:.2f}", f"{d['budget']} (mf-first, seed {d['seed']})", d["worst_MF"])
        for d in (k05, k03)
    ]
    return (
        table(("k", "evaluations", "MF on the double lane change"), rows)
        + "\n\n"
        + provenance(front, k05, k03)
    )


def retune_markdown(report: dict) -> str:
    """The old -> new MF tables (one per k); * = ride outside the tuning set; bold: a pair crossing MF 14."""
    rides = list(next(iter(report["new"].values())))
    head = [f"{r}{'' if r in report['tuning_rides'] else ' *'}" for r in rides]
    out = []
    for k in (f"{s:g}" for s in report["score_scales"]):
        c = report["pairs_at_MF_ge_14"][k]
        out += [
            f"MF at k = {k}, old → new (pairs at MF ≥ 14: {c['old']} → {c['new']} of "
            f"{len(rides) * len(report['new'])})",
            "",
        ]
        rows = []
        for mca in report["new"]:
            cells = []
            for r in rides:
                o, n = report["old"][mca][r][k], report["new"][mca][r][k]
                cell = f"{'-' if o is None else o}→{'-' if n is None else n}"
                cells.append(f"**{cell}**" if (n or 0) >= 14 > (o or 0) else cell)
            rows.append((mca, *cells))
        out += [table(("MCA", *head), rows), ""]
    return "\n".join(out)


@rendering("rides.retune", "retune_defaults.json")
def retune(report: dict) -> str:
    kept = [m for m, shipped in report["shipped"].items() if not shipped]
    return (
        retune_markdown(report) + f"\nShipped: {sum(report['shipped'].values())} of {len(report['shipped'])}"
        f" presets (kept the old one: {', '.join(kept) or 'none'}).\n\n" + provenance(report)
    )


@rendering("rides.clrn_worst_mf", "ride_set_clrn_k05.json", block=False)
def clrn_worst_mf(d: dict) -> str:
    return str(d["worst_MF"])


@rendering("rides.retune_pairs", "retune_defaults.json", block=False)
def retune_pairs(report: dict) -> str:
    total = len(report["new"]) * len(next(iter(report["new"].values())))
    return "; ".join(
        f"{c['old']} → {c['new']} of {total} at k = {k}" for k, c in report["pairs_at_MF_ge_14"].items()
    )
