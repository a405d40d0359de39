"""docs/results/robot.md: what the KR 500-1 check costs an evaluation, and the shipped rides' margins."""

from __future__ import annotations

from .core import provenance, rendering, table


@rendering("robot.overhead", "robot_overhead.json")
def overhead(d: dict) -> str:
    rows = [
        (
            mca,
            f"{m['before_cpu_ms']:.2f}",
            f"{m['after_cpu_ms']:.2f}",
            f"**{m['ratio_cpu']:.2f}**",
            f"{m['before_wall_ms']:.2f}",
            f"{m['after_wall_ms']:.2f}",
            f"{m['ratio_wall']:.2f}",
            f"{m['check_ms']:.2f}",
            m["runs_per_tree"],
            f"{m['MF_before']} / {m['MF_after']}",
        )
        for mca, m in d["mcas"].items()
    ]
    return (
        f"{d['what']}, against `{d['against']}` (before the robot check); bound: {d['bound']}.\n\n"
        + table(("MCA", "before CPU ms", "after CPU ms", "ratio CPU", "before wall ms", "after wall ms",
                 "ratio wall", "check ms", "runs per tree", "MF before / after"), rows)
        + "\n\n"
        + provenance(d)
    )


@rendering("robot.overhead_ratios", "robot_overhead.json", block=False)
def overhead_ratios(d: dict) -> str:
    return ", ".join(f"{mca} {m['ratio_cpu']:.2f}" for mca, m in d["mcas"].items())


def _tight(r: dict) -> str:
    t = r["tightest"]
    return f"{t['what']} {t['margin']:.1f} {t['unit']} ({t['fraction']:.2f})"


@rendering("robot.default_margins", "fidelity_robot.json")
def default_margins(rb: dict) -> str:
    d = rb["default_presets"]
    rows = [(r["mca"], r["k"], "yes" if r["drivable"] else "**no**", _tight(r),
             f"{1000 * r['reach_margin_m']:.0f}") for r in d["rows"]]
    return (
        f"Drivable: {d['drivable']} of {d['cells']}.\n\n"
        + table(("MCA", "k", "drivable", "tightest limit: margin (fraction of the limit)", "reach margin mm"),
                rows)
        + "\n\n"
        + provenance(rb)
    )


@rendering("robot.defaults_drivable", "fidelity_robot.json", block=False)
def defaults_drivable(rb: dict) -> str:
    d = rb["default_presets"]
    return f"all {d['cells']}" if d["drivable"] == d["cells"] else f"{d['drivable']} of {d['cells']}"
