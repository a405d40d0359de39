"""docs/results/robot.md: what the KR 500-1 check costs an evaluation, and the shipped rides' margins."""

from __future__ import annotations

from .core import rendering, sourced_table


@rendering("robot.overhead", "robot_overhead.json")
def overhead(d: dict) -> str:
    rows = [
        (
            mca,
            f"{m['before_cpu_ms']:.2f}",
            f"{m['after_cpu_ms']:.2f}",
            f"**{m['ratio_cpu']:.2f}**",
            f"{m['ratio_wall']:.2f}",
            f"{m['check_off_cpu_ms']:.2f}",
            f"{m['check_on_cpu_ms']:.2f}",
            f"**{m['ratio_check_on_off']:.2f}**",
            f"{m['check_ms']:.2f}",
            m["calls_per_kind"],
            f"{m['MF_before']} / {m['MF_after']}",
        )
        for mca, m in d["mcas"].items()
    ]
    return sourced_table(
        ("MCA", "before CPU ms", "after CPU ms", "ratio CPU", "ratio wall", "check off CPU ms",
         "check on CPU ms", "ratio on / off", "check alone ms", "calls of each kind", "MF before / after"),
        rows, d,
        intro=f"{d['what']}, against `{d['against']}` (before the robot check); bound: {d['bound']}.")


@rendering("robot.overhead_ratios", "robot_overhead.json", block=False)
def overhead_ratios(d: dict) -> str:
    return ", ".join(f"{mca} {m['ratio_cpu']:.2f}" for mca, m in d["mcas"].items())


@rendering("robot.on_off_ratios", "robot_overhead.json", block=False)
def on_off_ratios(d: dict) -> str:
    return ", ".join(f"{mca} {m['ratio_check_on_off']:.2f}" for mca, m in d["mcas"].items())


@rendering("robot.check_ms", "robot_overhead.json", block=False)
def check_ms(d: dict) -> str:
    ms = [m["check_ms"] for m in d["mcas"].values()]
    ns = [1e6 * m["check_ms"] / m["samples"] for m in d["mcas"].values()]
    return f"{min(ms):.2f}–{max(ms):.2f} ms for {next(iter(d['mcas'].values()))['samples']} samples, " \
           f"about {min(ns):.0f}–{max(ns):.0f} ns per sample"


def _tight(r: dict) -> str:
    t = r["tightest"]
    return f"{t['what']} {t['margin']:.1f} {t['unit']} ({t['fraction']:.2f})"


@rendering("robot.default_margins", "fidelity_robot.json")
def default_margins(rb: dict) -> str:
    d = rb["default_presets"]
    rows = [(r["mca"], r["k"], "yes" if r["drivable"] else "**no**", _tight(r),
             f"{1000 * r['reach_margin_m']:.0f}") for r in d["rows"]]
    return sourced_table(("MCA", "k", "drivable", "tightest limit: margin (fraction of the limit)",
                          "reach margin mm"), rows, rb, intro=f"Drivable: {d['drivable']} of {d['cells']}.")


@rendering("robot.defaults_drivable", "fidelity_robot.json", block=False)
def defaults_drivable(rb: dict) -> str:
    d = rb["default_presets"]
    return f"all {d['cells']}" if d["drivable"] == d["cells"] else f"{d['drivable']} of {d['cells']}"
