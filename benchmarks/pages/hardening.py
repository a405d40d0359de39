"""docs/results/hardening.md: the service under load (API, store, dashboard) and its limits."""

from __future__ import annotations

from .core import fixed, median, rendering, sourced_table, span, table


@rendering("hardening.open_list", "api_hardening.json")
def open_list(d: dict) -> str:
    rows = []
    for client in ("raw", "httpx"):
        runs = [r["list"] for r in d[client]]
        p99 = [r["p99_ms"] for r in runs]
        rows.append(
            (
                client,
                span((r["p50_ms"] for r in runs), 1),
                ", ".join(f"{x:.1f}" for x in p99),
                f"**{median(p99):.1f}**",
                span((r["requests_per_s"] for r in runs), 0),
                span((r["server_cpu_ms_per_request"] for r in runs), 2),
                span((r["polling"]["p99_ms"] for r in runs), 1),
                span((r["rss_growth_mb"] for r in runs), 1),
            )
        )
    first = d["raw"][0]["list"]
    head = (
        "clients",
        "p50 ms",
        "p99 ms (runs)",
        "median p99 ms",
        "requests/s",
        "server CPU ms / request",
        "p99 ms, polling 1/s",
        "RSS growth MB",
    )
    intro = (
        f"{first['studies']} stored studies with {first['csv_kb']} KB CSVs, "
        f"{first['clients']} concurrent clients "
        f"`GET /api/studies?limit=1`, {first['n']} requests per run, three runs per client kind."
    )
    return sourced_table(head, rows, d, intro=intro)


@rendering("hardening.streams", "api_hardening.json")
def streams(d: dict) -> str:
    s = d["streams"]["streams"]
    rows = [
        (
            "no streams open (control)",
            "–",
            fixed(s["probe_without_streams"]["p50_ms"], 1),
            fixed(s["probe_without_streams"]["p99_ms"], 1),
        ),
        (
            f"{s['streams_requested']} idle streams open",
            ", ".join(f"{n} × {code}" for code, n in s["stream_answers"].items()),
            fixed(s["probe"]["p50_ms"], 1),
            f"**{fixed(s['probe']['p99_ms'], 1)}**",
        ),
    ]
    return table(("", "streams answered", "GET study p50 ms", "GET study p99 ms"), rows)


@rendering("hardening.api_latency", "api_latency.json")
def api_latency(d: dict) -> str:
    rows = [
        (r["load"], fixed(r["p50_ms"], 1), ", ".join(f"{x:g}" for x in r["p99_ms_runs"]), r["requests_per_s"])
        for r in d["rows"]
    ]
    return sourced_table(("load", "p50 ms", "p99 ms (runs)", "requests/s"), rows, d)


@rendering("hardening.store", "store_throughput.json")
def store(d: dict) -> str:
    rows = [
        (
            engine,
            f"{e['mcatune_trials_per_s']:,}",
            f"{e['optuna_trials_per_s']:g}",
            f"{e['mcatune_trials_per_s'] / e['optuna_trials_per_s']:.0f}×",
        )
        for engine, e in d["engines"].items()
    ]
    head = ("engine", "mcatune store trials/s", "Optuna RDBStorage trials/s", "ratio")
    return sourced_table(head, rows, d, note=f"Trial: {d['trial']}.")


@rendering("hardening.dashboard", "dashboard_load.json")
def dashboard(d: dict) -> str:
    rows = [
        (
            r["load"],
            " / ".join(f"{x:.2f}" for x in r["wall_s"]),
            "–".join(str(x) for x in r["render_mark_ms"]),
        )
        for r in d["loads"]
    ]
    intro = f"{d['studies']} done studies × {d['trials_per_study']:,} trials."
    return sourced_table(("load", "wall s (goto → heatmap rendered)", "render mark ms"), rows, d, intro=intro)


@rendering("hardening.uploads", "sweep_create.json")
def uploads(d: dict) -> str:
    rows = [
        (side, span(d[side]["request_s"], 2, " s"), f"{d[side]['sqlite_mb']} MB", d[side]["storage"])
        for side in ("before", "after")
    ]
    return sourced_table(("", "request time", "SQLite file", "CSV stored"), rows, d, intro=f"{d['request']}.")


@rendering("hardening.open_list_p99", "api_hardening.json", block=False)
def open_list_p99(d: dict) -> str:
    return f"{median(r['list']['p99_ms'] for r in d['httpx']):.0f} ms"


@rendering("hardening.streams_p99", "api_hardening.json", block=False)
def streams_p99(d: dict) -> str:
    return f"{d['streams']['streams']['probe']['p99_ms']:.1f} ms"


@rendering("hardening.store_sqlite", "store_throughput.json", block=False)
def store_sqlite(d: dict) -> str:
    return f"{d['engines']['SQLite (WAL)']['mcatune_trials_per_s']:,}"


@rendering("hardening.blas_threads", "blas_threads.json")
def blas_threads(d: dict) -> str:
    rows = [
        (mca, fixed(r["default_threads_ms"], 1), fixed(r["one_thread_ms"], 1), f"{r['ratio']:.2f}×")
        for mca, r in d["median_ride"].items()
    ]
    intro = (
        f"Median of {d['rounds']} rounds × {d['rides_per_round']} rides, {d['busy_processes']} busy-loop "
        f"processes running beside. Threads of the rides' BLAS pools (threadpoolctl): "
        f"{', '.join(map(str, d['blas_threads']['default']))} with the libraries' defaults, "
        f"{', '.join(map(str, d['blas_threads']['mcatune']))} with mcatune's."
    )
    return sourced_table(("MCA", "default threads ms", "one thread ms", "speed-up"), rows, d, intro=intro)


@rendering("hardening.blas_speedup", "blas_threads.json", block=False)
def blas_speedup(d: dict) -> str:
    return span((r["ratio"] for r in d["median_ride"].values()), 1, "×")
