"""docs/results/speed.md: what one evaluation, the main job, a sweep and a fresh worker cost."""

from __future__ import annotations

from .core import fixed, provenance, rendering, sourced_table, span, table


def _mca_name(mca: str) -> str:
    return "MPC*" if mca == "MPC" else mca


@rendering("speed.simulate", "simulate.json", "simulate_glibc_allocator.json")
def simulate(tuner: dict, glibc: dict) -> str:
    rows = [
        (
            _mca_name(m),
            fixed(r["before_ms"]),
            f"**{fixed(r['after_ms'])}**",
            fixed(r["ratio"], 1),
            fixed(glibc["mcas"][m]["ratio"], 1),
            f"{r['MF_before']} / {r['MF_after']}",
        )
        for m, r in tuner["mcas"].items()
    ]
    head = (
        "MCA",
        f"{tuner['against']} ms",
        "now ms",
        "ratio",
        "ratio, glibc's allocator",
        "MF before / after",
    )
    return sourced_table(head, rows, tuner)


@rendering("speed.main_job", "main_job.json")
def main_job(d: dict) -> str:
    t = d["tune"]
    rows = []
    for label, side in ((d["against"], t["before"]), ("now", t["after"])):
        b = side["best"]
        rows.append(
            (
                label,
                fixed(side["wall_s"], 1),
                f"#{b['number']}",
                b["MF"],
                fixed(b["k_S"], 3),
                f"{b['cost']:.3g}",
            )
        )
    head = ("tree", "wall s", "best trial", "MF", "k_S", "cost")
    return sourced_table(head, rows, d, intro=f"`mcatune tune {t['args']}`")


@rendering("speed.sweep", "sweep.json")
def sweep(d: dict) -> str:
    rows = [(r["code"], fixed(r["command_wall_s"], 1), fixed(r["sweep_wall_s"], 1)) for r in d["runs"]]
    rows.append(("before the speed work", fixed(d["before_speed_work_wall_s"], 0), "–"))
    note = f"{d['cells_MF_15']} of {d['studies']} cells end at MF 15, {d['cells_MF_ge_14']} at MF ≥ 14."
    return sourced_table(("code", "command wall s", "the sweep's own wall_s"), rows, d, note=note)


@rendering("speed.cold_start", "cold_start_warm.json", "cold_start_cold.json")
def cold_start(warm: dict, cold: dict) -> str:
    w = warm["scenarios"]["warm"]["mcas"]
    c = cold["scenarios"]["cold"]["mcas"]
    rows = [
        (
            _mca_name(m),
            fixed(r["import_s"]),
            fixed(r["first_eval_s"]),
            fixed(r["second_eval_s"] * 1000, 0),
            fixed(c[m]["first_eval_s"], 1) if m in c else "–",
        )
        for m, r in w.items()
    ]
    return (
        table(
            (
                "MCA",
                "imports s",
                "first evaluation s (cache present)",
                "second ms",
                "first evaluation s (empty cache)",
            ),
            rows,
        )
        + "\n\n"
        + provenance(warm)
        + "\n"
        + provenance(cold).replace("- command:", "- command (empty cache):")
    )


@rendering("speed.fixed_cost", "fixed_cost.json")
def fixed_cost(d: dict) -> str:
    rows = [
        (
            _mca_name(m),
            fixed(r["ms_by_samples"][str(d["samples"][-1])]),
            fixed(r["fixed_ms"]),
            fixed(r["per_sample_us"]),
            f"{100 * r['fixed_share']:.0f} %",
        )
        for m, r in d["mcas"].items()
    ]
    head = ("MCA", f"ms on {d['samples'][-1]} samples", "per call ms", "per sample µs", "per-call share")
    return sourced_table(head, rows, d)


# --- figures ------------------------------------------------------------------------------------------


@rendering("main_job.wall", "main_job.json", block=False)
def main_job_wall(d: dict) -> str:
    return f"{d['tune']['after']['wall_s']:.0f}"


@rendering("main_job.evaluations", "main_job.json", block=False)
def main_job_evaluations(d: dict) -> str:
    budget = int(d["tune"]["args"].split("--budget")[1].split()[0])
    return f"{budget:,}"


@rendering("main_job.mf", "main_job.json", block=False)
def main_job_mf(d: dict) -> str:
    return str(d["tune"]["after"]["best"]["MF"])


@rendering("main_job.k_s", "main_job.json", block=False)
def main_job_k_s(d: dict) -> str:
    return f"{d['tune']['after']['best']['k_S']:.3f}"


@rendering("main_job.start_mf", "main_job.json", block=False)
def main_job_start_mf(d: dict) -> str:
    return str(d["tune"]["after"]["start_point"]["MF"])


@rendering("speed.clrn_ms", "simulate.json", block=False)
def clrn_ms(d: dict) -> str:
    return fixed(d["mcas"]["CLRN"]["after_ms"])


@rendering("speed.ratio_range", "simulate.json", block=False)
def ratio_range(d: dict) -> str:
    return span((r["ratio"] for r in d["mcas"].values()), 1, "×")


@rendering("speed.sweep_wall", "sweep.json", block=False)
def sweep_wall(d: dict) -> str:
    return span((r["command_wall_s"] / 60 for r in d["runs"]), 1, " min")


@rendering("speed.first_eval", "cold_start_warm.json", block=False)
def first_eval(d: dict) -> str:
    return span((r["first_eval_s"] for r in d["scenarios"]["warm"]["mcas"].values()), 2, " s")


@rendering("first_hour.pip_pypi", "first_hour.json", block=False)
def pip_pypi(d: dict) -> str:
    m, s = divmod(int(d["pip_install_pypi_s"]), 60)
    return f"{m} min {s} s"


@rendering("first_hour.pip_warm", "first_hour.json", block=False)
def pip_warm(d: dict) -> str:
    return f"{d['pip_install_warm_cache_s'] / 60:.0f} min"


@rendering("first_hour.first_eval", "first_hour.json", block=False)
def first_hour_first_eval(d: dict) -> str:
    return f"{d['first_evaluation_after_s']:.0f} s"


@rendering("tests.count", "test_suite.json", block=False)
def tests_count(d: dict) -> str:
    return f"about {round(d['tests'], -2):,}"


@rendering("tests.minutes", "test_suite.json", block=False)
def tests_minutes(d: dict) -> str:
    return f"{d['wall_min']} minutes"


@rendering("speed.first_run", "first_run.json")
def first_run(d: dict) -> str:
    rows = [(name, fixed(r["wall_s"], 1), fixed(r["tuning_wall_s"], 1),
             "yes" if r["notice_printed"] else "no", fixed(r["first_progress_after_s"], 1),
             f"{r['best_MF']} / {r['best_k_S']:.3f}")
            for name, r in (("empty numba cache (first run)", d["first_run"]), ("warm", d["warm_run"]))]
    head = ("run", "wall s", "tuning s", "compile notice", "first progress after s", "best MF / k_S")
    return sourced_table(head, rows, d)


@rendering("first_run.cold", "first_run.json", block=False)
def first_run_cold(d: dict) -> str:
    return f"{d['first_run']['wall_s']:.0f} s"


@rendering("first_run.warm", "first_run.json", block=False)
def first_run_warm(d: dict) -> str:
    return f"{d['warm_run']['wall_s']:.0f} s"
