"""docs/results/optimiser.md: how good and how cheap the samplers are."""

from __future__ import annotations

from .core import fmt, provenance, rendering, sampler_cells, table

TUNING_SAMPLERS = ("mvmo", "cmaes", "tpe", "mvmo-ref")
CEC_COLUMNS = (
    "mvmo",
    "mvmo-classic",
    "mvmo-sh",
    "mvmo-sh+ls",
    "mvmo-pypi-1.1.0",
    "cmaes",
    "tpe",
    "de",
    "random",
)


def mf15(cell: dict) -> int:
    """Runs of a tuning-problem cell that ended at MF ≥ 15."""
    return sum(n for mf, n in cell["MF"].items() if mf != "None" and int(mf) >= 15)


def tuning_markdown(rep: dict, samplers: tuple[str, ...] = TUNING_SAMPLERS) -> str:
    """Median final cost [seeds, runs at MF 15] per problem and sampler, best median in bold."""
    present = [s for s in samplers if any(s in e["samplers"] for e in rep["problems"].values())]
    present += sorted({s for e in rep["problems"].values() for s in e["samplers"]} - set(present))
    rows = [
        (
            prob,
            e["budget"],
            *sampler_cells(
                e["samplers"],
                present,
                median=lambda c: c["median_cost"],
                text=lambda c: f"{c['median_cost']:.4g} [{c['seeds']}, MF15 {mf15(c)}]",
            ),
        )
        for prob, e in rep["problems"].items()
    ]
    return table(("problem", "budget", *present), rows)


@rendering("optimiser.tuning_problems", "tuning_problems.json")
def tuning_problems(rep: dict) -> str:
    return tuning_markdown(rep) + "\n\n" + provenance(rep)


@rendering("optimiser.tuning_intervals", "tuning_problems.json")
def tuning_intervals(rep: dict) -> str:
    d = rep["default"]

    def ci(c: list[float]) -> str:
        return f"[{c[0]:+.2g}, {c[1]:+.2g}]"

    rows = [
        (
            prob,
            ci(e["samplers"][d]["minus_cmaes_ci95"]),
            ci(e["samplers"][d]["minus_cmaes_log10_ci95"]),
            ci(e["samplers"][d]["minus_tpe_ci95"]),
            ci(e["samplers"][d]["minus_tpe_log10_ci95"]),
        )
        for prob, e in rep["problems"].items()
    ]
    return table(("problem", "− CMA-ES, cost", "− CMA-ES, log10", "− TPE, cost", "− TPE, log10"), rows)


@rendering("optimiser.readme_table", "tuning_problems.json")
def readme_table(rep: dict) -> str:
    """README's short form: median final cost per problem, the default's runs at MF 15."""
    d = rep["default"]
    rows = []
    for prob, e in rep["problems"].items():
        cells = sampler_cells(
            {s: e["samplers"][s] for s in (d, "cmaes", "tpe")},
            (d, "cmaes", "tpe"),
            median=lambda c: c["median_cost"],
            text=lambda c: fmt(c["median_cost"], 3),
        )
        rows.append(
            (f"{prob} ({e['budget']})", *cells, f"{mf15(e['samplers'][d])} of {e['samplers'][d]['seeds']}")
        )
    return table(("problem (budget)", d, "cmaes", "tpe", f"{d} runs at MF 15"), rows)


@rendering("optimiser.wins", "tuning_problems.json", block=False)
def wins(rep: dict) -> str:
    v = rep["verdict"]
    return f"{len(v['median_le_both'])} of {len(rep['problems'])}"


def cec_markdown(rows: list[dict]) -> str:
    """Median (IQR) [seeds when not 15] per sampler, best median in bold, the published MVMO mean."""
    columns = [c for c in CEC_COLUMNS if any(c in r["results"] for r in rows)]
    out = []
    for row in sorted(rows, key=lambda r: (r["D"], r["budget"], r["func"])):
        cells = sampler_cells(
            row["results"],
            columns,
            median=lambda r: r["median"],
            text=lambda r: f"{r['median']:.3g} ({r['iqr']:.2g})" + ("" if r["n"] == 15 else f" [{r['n']}]"),
        )
        pub = row.get("published_mvmo_mean_50D")
        out.append(
            (f"{row['func']} {row['name']}", row["D"], row["budget"], *cells, "–" if pub is None else pub)
        )
    return table(("function", "D", "budget", *columns, "published MVMO (50·D)"), out)


@rendering("optimiser.cec", "cec2014.json")
def cec(d: dict) -> str:
    return cec_markdown(d["rows"]) + "\n\n" + provenance(d)


def _cec_50d_d10(d: dict) -> list[dict]:
    return [r for r in d["rows"] if r["D"] == 10 and r["budget"] == 500]


@rendering("optimiser.cec_within_2x_cmaes", "cec2014.json", block=False)
def cec_within_2x(d: dict) -> str:
    rows = _cec_50d_d10(d)
    n = sum(r["results"]["mvmo"]["median"] <= 2 * r["results"]["cmaes"]["median"] for r in rows)
    return f"{n} of {len(rows)}"


@rendering("optimiser.cec_ahead_of_pypi", "cec2014.json", block=False)
def cec_ahead_of_pypi(d: dict) -> str:
    rows = _cec_50d_d10(d)
    n = sum(r["results"]["mvmo"]["median"] < r["results"]["mvmo-pypi-1.1.0"]["median"] for r in rows)
    return f"{n} of {len(rows)}"


@rendering("optimiser.overhead", "overhead_ask_tell.json")
def overhead(d: dict) -> str:
    us, ratio = d["ask_tell_us_per_eval_D10"], d["ratio_to_optuna_cmaes"]
    rows = [(s, f"{us[s]:.0f}", f"{ratio[s]:.3f}") for s in sorted(us, key=us.get)]
    return (
        table(("sampler", "ask + tell µs per evaluation, D = 10", "ratio to Optuna CmaEsSampler"), rows)
        + "\n\n"
        + provenance(d)
    )


@rendering("optimiser.overhead_percent", "overhead_ask_tell.json", block=False)
def overhead_percent(d: dict) -> str:
    return f"{100 * d['ratio_to_optuna_cmaes'][d['default_sampler']]:.0f} %"


def _hit(s: dict, level: str) -> str:
    h = s["first_hit"][level]
    reached = "" if h["reached"].split("/")[0] == h["reached"].split("/")[1] else f", {h['reached']}"
    return f"{h['median']:g} ({h['q1']:g}–{h['q3']:g}){reached}"


@rendering("optimiser.first_hits", "tune_zyro_at1.json", "tune_zyro_at1_ls200.json")
def first_hits(main: dict, ls200: dict) -> str:
    samplers = {**main["samplers"], "mvmo-sh+ls200": ls200["samplers"]["mvmo-sh+ls200"]}
    rows = [
        (
            name,
            _hit(s, "0.9"),
            _hit(s, "0.95"),
            _hit(s, "0.98"),
            fmt(s.get("median_final_k_S")),
            fmt(s.get("median_final_MF")),
        )
        for name, s in samplers.items()
    ]
    return (
        table(("sampler", "first hit k_S ≥ 0.9", "≥ 0.95", "≥ 0.98", "final k_S", "final MF"), rows)
        + "\n\n"
        + provenance(main, ls200)
    )


@rendering(
    "optimiser.first_hits_variants", "tune_zyro_at1_start_preset.json", "tune_zyro_at1_sequential.json"
)
def first_hits_variants(start: dict, seq: dict) -> str:
    rows = [
        (f"{label}: {name}", _hit(s, "0.9"), _hit(s, "0.98"))
        for label, d in (("preset start point", start), ("sequential, batch 1", seq))
        for name, s in d["samplers"].items()
    ]
    return (
        table(("setting: sampler", "first hit k_S ≥ 0.9", "≥ 0.98"), rows) + "\n\n" + provenance(start, seq)
    )


OPTUNA_SAMPLERS = ("mvmo", "cmaes", "tpe")


@rendering("optimiser.optuna_sampler", "optuna_sampler.json")
def optuna_sampler(d: dict) -> str:
    """Median best value per problem of MVMOSampler, CmaEsSampler and TPESampler inside study.optimize."""
    cases = [(f"{name} ({p['budget']})", p) for name, p in d["problems"].items()]
    c = d["cec2014"]
    cases += [(f"CEC 2014 {f}, D={c['dim']} ({c['budget']})", r) for f, r in c["funcs"].items()]
    rows = [
        (label, *sampler_cells({s: r[s] for s in OPTUNA_SAMPLERS if s in r}, OPTUNA_SAMPLERS,
                               median=lambda x: x["median"], text=lambda x: f"{x['median']:.4g}"))
        for label, r in cases
    ]
    seeds = {r[s]["seeds"] for _, r in cases for s in OPTUNA_SAMPLERS if s in r}
    return (
        f"Median over {', '.join(map(str, sorted(seeds)))} seeds; tuning problems: best cost (eq. 5.18, "
        "+ 1e6 when infeasible); CEC 2014: final error f_best − f*. Optuna "
        f"{d['optuna']}.\n\n"
        + table(("problem (trials)", *OPTUNA_SAMPLERS), rows)
        + "\n\n"
        + provenance(d)
    )


@rendering("optimiser.optuna_overhead", "optuna_sampler.json")
def optuna_overhead(d: dict) -> str:
    o = d["overhead"]
    inside = o["sampler_s_per_trial"]
    rows = [
        (s, f"{1e3 * t:.2f}", "–" if s not in inside else f"{1e3 * inside[s]:.3f}")
        for s, t in sorted(o["s_per_trial"].items(), key=lambda kv: kv[1])
    ]
    return (
        f"`study.optimize` on a sum of squares, D = {o['dim']}, {o['storage']} storage, "
        f"{o['trials']} trials, median of {o['repeats']} interleaved repeats; the sampler's time is "
        "measured inside its five `BaseSampler` methods (each wrapped with a timer on the instance).\n\n"
        + table(("sampler", "ms per trial (study.optimize)", "ms per trial inside the sampler"), rows)
    )


@rendering("optimiser.optuna_overhead_ratio", "optuna_sampler.json", block=False)
def optuna_overhead_ratio(d: dict) -> str:
    return f"{d['overhead']['ratio_mvmo_to_cmaes_sampler']:.2f}×"


@rendering("optimiser.optuna_trial_ratio", "optuna_sampler.json", block=False)
def optuna_trial_ratio(d: dict) -> str:
    return f"{d['overhead']['ratio_mvmo_to_cmaes_per_trial']:.2f}×"
