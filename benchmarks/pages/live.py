"""docs/results/live.md: which MCAs run live at the KUKA RSI cycles, back to back and in real time."""

from __future__ import annotations

from .core import provenance, rendering, table

QUANTILES = ("p50_ms", "p99_ms", "p999_ms", "max_ms")


def _q(stats: dict, keys: tuple[str, ...] = QUANTILES) -> str:
    return " / ".join(f"{stats[k]:.3f}" for k in keys)


def _rows_at(d: dict, cycle_ms: float) -> list[dict]:
    return [r for r in d["compute"] if r["cycle_ms"] == cycle_ms]


@rendering("live.compute", "live_timing.json")
def compute(d: dict) -> str:
    rows = {(r["mca"], r["cycle_ms"]): r for r in d["compute"]}
    out = []
    for name in dict.fromkeys(r["mca"] for r in d["compute"]):
        cells = [name]
        for cycle in (4.0, 12.0):
            r = rows.get((name, cycle))
            late_wall = "–" if r is None else f"{r['late_cycles_wall']:,} of {r['ride_cycles']:,}"
            cells += ["–"] * 3 if r is None else [_q(r["compute_cpu"]), r["late_cycles_cpu"], late_wall]
        out.append(cells)
    ride = d["ride"]
    return (
        f"Ride: {ride['track']} ({ride['duration_s']:.0f} s, Ts = {1e3 * ride['Ts_s']:g} ms, "
        f"k = {ride['k']}, "
        f"each MCA's `{ride['preset']}` preset).\n\n"
        + table(("MCA", "4 ms: CPU p50 / p99 / p99.9 / max [ms]", "late (CPU)", "late (wall)",
                 "12 ms: CPU p50 / p99 / p99.9 / max [ms]", "late (CPU)", "late (wall)"), out)
        + "\n\n" + provenance(d)
    )


@rendering("live.realtime", "live_timing.json")
def realtime(d: dict) -> str:
    rows = []
    for r in d["realtime"]:
        s, ride = r["simulator"], r["ride"]
        rows.append((r["mca"], f"{r['cycle_ms']:g} ms", f"{r['minutes']:g} min",
                     f"{s['answered']:,} of {s['cycles']:,}",
                     f"{s['late_before_end']} ({100 * s['late_before_end'] / s['cycles']:.2f} %)",
                     _q(s["latency"]), f"{ride['answer']['p999_ms']:.3f} / {ride['answer']['max_ms']:.3f}",
                     ride["counts"]["late_answers"], s["priority"]))
    return table(("MCA", "cycle", "ride", "answered", "late at the simulator",
                  "latency at the simulator p50 / p99 / p99.9 / max [ms]",
                  "ride's answer (receive → send) p99.9 / max [ms]", "answers late by the ride's own clock",
                  "priority"), rows)


@rendering("live.rsi_overhead", "live_timing.json", block=False)
def rsi_overhead(d: dict) -> str:
    o = d["rsi_overhead_per_cycle"]
    return f"{o['p50_ms']:.3f} ms at p50 ({o['n']:,} exchanges)"


@rendering("live.causal_at_4ms", "live_timing.json", block=False)
def causal_at_4ms(d: dict) -> str:
    rows = _rows_at(d, 4.0)
    n = sum(r["compute_cpu"]["p999_ms"] < r["cycle_ms"] for r in rows)
    return f"all {len(rows)}" if n == len(rows) else f"{n} of {len(rows)}"


@rendering("live.p999_4ms", "live_timing.json", block=False)
def p999_4ms(d: dict) -> str:
    return f"{max(r['compute_cpu']['p999_ms'] for r in _rows_at(d, 4.0)):.2f} ms"


@rendering("live.p999_range", "live_timing.json", block=False)
def p999_range(d: dict) -> str:
    def rng(cycle: float) -> str:
        v = [r["compute_cpu"]["p999_ms"] for r in _rows_at(d, cycle)]
        share = [r["compute_cpu"]["p999_ms"] / r["cycle_ms"] for r in _rows_at(d, cycle)]
        return (f"{min(v):.2f}–{max(v):.2f} ms at {cycle:g} ms "
                f"({100 * min(share):.0f}–{100 * max(share):.0f} % of the cycle)")

    return f"{rng(4.0)} and {rng(12.0)}"


@rendering("live.worst_4ms", "live_timing.json", block=False)
def worst_4ms(d: dict) -> str:
    r = max(_rows_at(d, 4.0), key=lambda r: r["compute_cpu"]["max_ms"])
    return f"{r['mca']} once {r['compute_cpu']['max_ms']:.1f} ms in {r['ride_cycles']:,} cycles"


@rendering("live.late_realtime", "live_timing.json", block=False)
def late_realtime(d: dict) -> str:
    runs = d["realtime"]
    shares = " / ".join(
        f"{100 * r['simulator']['late_before_end'] / r['simulator']['cycles']:.2f} %" for r in runs)
    return f"{shares} ({' / '.join(r['mca'] for r in runs)})"
