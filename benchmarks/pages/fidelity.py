"""docs/FIDELITY.md: the thesis's parameters against its printed tables, in-sample and cross-validated.

Read from ``fidelity_cv.json`` (``benchmarks/fidelity_cv.py``), ``workspace_box.json``
(``benchmarks/workspace_box.py``) and ``fidelity_robot.json`` (``benchmarks/fidelity_robot.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from .core import provenance, rendering, table


def _pct(bits: int, of: int) -> str:
    return f"{bits} ({100 * bits / of:.1f} %)"


def _spread(s: dict[str, float], fmt: str = "{:g}") -> str:
    f = fmt.format
    return f"{f(s['median'])} [{f(s['q1'])}–{f(s['q3'])}], range {f(s['min'])}–{f(s['max'])}"


def _differing(diff: dict[str, int]) -> str:
    return ", ".join(f"{k} ×{n}" for k, n in diff.items()) or "—"


@rendering("fidelity.cv_machine", "fidelity_cv.json")
def cv_machine(cv: dict[str, Any]) -> str:
    return provenance(cv)


@rendering("fidelity.headline", "fidelity_cv.json")
def headline(cv: dict[str, Any]) -> str:
    """In-sample and out-of-sample agreement of each C3* reading, labelled as such."""
    names = list(cv["readings"])
    rows = []

    def row(label: str, kind: str, get: Callable[[dict[str, Any]], str]) -> None:
        rows.append((label, kind, *(get(cv["readings"][r]) for r in names)))

    row("default reconstruction (trapezoid S-curve, packaged box)", "nothing fitted to the bits",
        lambda r: f"{_pct(r['default_reconstruction']['bits'], 1092)} / "
                  f"{r['default_reconstruction']['MF_equal']}")
    for side, label in (("a", "pre-registered halves"), ("b", "halves swapped")):
        row(f"calibrated on {', '.join(cv['readings'][names[0]]['two_fold'][side]['calibration_mcas'])} "
            f"({label})", "**in-sample** half (42 cells)",
            lambda r, s=side: f"{_pct(r['two_fold'][s]['in_sample']['bits'], 546)} / "
                              f"{r['two_fold'][s]['in_sample']['MF_equal']}")
        row("… the other half", "held out (42 cells)",
            lambda r, s=side: f"{_pct(r['two_fold'][s]['held_out']['bits'], 546)} / "
                              f"{r['two_fold'][s]['held_out']['MF_equal']}")
        row("… all 84 cells", "**half in-sample**",
            lambda r, s=side: f"{_pct(r['two_fold'][s]['all_84']['bits'], 1092)} / "
                              f"{r['two_fold'][s]['all_84']['MF_equal']}")
    row("**2-fold**: both held-out halves together", "**cross-validated** (84 cells)",
        lambda r: f"**{_pct(r['two_fold']['pooled']['bits'], 1092)} / "
                  f"{r['two_fold']['pooled']['MF_equal']}**")
    n = cv["readings"][names[0]]["random_splits"]["splits"]
    row(f"{n} random 6/6 splits, each both ways: held-out half", "cross-validated, median [quartiles]",
        lambda r: f"{_spread(r['random_splits']['held_out_half']['bits_share'], '{:.3f}')} of bits; "
                  f"MF equal {_spread(r['random_splits']['held_out_half']['MF_equal_of_42'])} of 42")
    row(f"{n} random splits, 2-fold (84 cells)", "**cross-validated**, median [quartiles]",
        lambda r: f"bits {_spread(r['random_splits']['pooled_84']['bits_of_1092'])} of 1,092; "
                  f"MF equal {_spread(r['random_splits']['pooled_84']['MF_equal_of_84'])} of 84")
    row(f"{n} random splits: the calibration half itself", "**in-sample**, median [quartiles]",
        lambda r: f"MF equal {_spread(r['random_splits']['in_sample_half']['MF_equal_of_42'])} of 42")
    return table(("reconstruction", "measured on", *(f"C3* {r}: bits / MF equal" for r in names)), rows)


@rendering("fidelity.tracks", "fidelity_cv.json")
def tracks(cv: dict[str, Any]) -> str:
    """How often each S-curve reading was chosen on a calibration half."""
    names = list(cv["readings"])
    counts = {r: cv["readings"][r]["random_splits"]["tracks_chosen"] for r in names}
    of = 2 * cv["readings"][names[0]]["random_splits"]["splits"]
    return table(("S-curve reading", *(f"chosen (C3* {r}, of {of})" for r in names)),
                 [(t, *(counts[r][t] for r in names)) for t in cv["tracks"]])


@rendering("fidelity.c3", "fidelity_cv.json")
def c3(cv: dict[str, Any]) -> str:
    """The two C3* readings side by side and the per-split choice."""
    d = cv["c3_decision"]
    a, b = d["readings"]
    ra, rb = cv["readings"][a], cv["readings"][b]

    def pair(r: dict[str, Any]) -> str:
        return f"{r['bits']} / {r['MF_equal']}"

    rows = [("e_sh column, default reconstruction (of 84)", ra["default_reconstruction"]["e_sh_column"],
             rb["default_reconstruction"]["e_sh_column"]),
            ("all bits / MF equal, default reconstruction", pair(ra["default_reconstruction"]),
             pair(rb["default_reconstruction"])),
            ("2-fold cross-validated bits / MF equal", pair(ra["two_fold"]["pooled"]),
             pair(rb["two_fold"]["pooled"])),
            ("chosen on the calibration half", f"{d['chosen_on_calibration_half'][a]} of {d['calibrations']}",
             f"{d['chosen_on_calibration_half'][b]} of {d['calibrations']}")]
    better, worse = d[f"{b}_better_held_out"], d[f"{b}_worse_held_out"]
    return table(("", f"C3* {a}", f"C3* {b}"), rows) + (
        f"\n\nHeld out, over {d['calibrations']} calibrations, *{b}* agrees on more bits in "
        f"{better['bits']} and fewer in {worse['bits']}; on more MF-equal cells in "
        f"{better['MF_equal']} and fewer in {worse['MF_equal']}. The reading chosen on each "
        f"calibration half gives {_spread(d['held_out_MF_equal_of_chosen'])} MF-equal held-out "
        "cells of 42.")


@rendering("fidelity.per_mca", "fidelity_cv.json")
def per_mca(cv: dict[str, Any]) -> str:
    """Per MCA: the default reconstruction and the pre-registered fit (calibration half in-sample)."""
    r = cv["readings"][cv.get("adopted_reading", next(iter(cv["readings"])))]
    cal = set(r["two_fold"]["a"]["calibration_mcas"])
    rows = []
    for m, d in r["default_reconstruction"]["per_mca"].items():
        c = r["pre_registered_fit_per_mca"][m]
        half = "calibration (in-sample)" if m in cal else "held out"
        rows.append((m, half, f"{d['bits']} / {d['MF_equal']}",
                     f"{c['bits']} / {c['MF_equal']}", " ".join(map(str, d["ours_MF"])),
                     " ".join(map(str, c["ours_MF"])), " ".join(map(str, d["thesis_MF"])),
                     _differing(d["differing"]), _differing(c["differing"])))
    return table(("MCA", "half of the fit", "default: bits / MF equal", "calibrated: bits / MF equal",
                  "MF default", "MF calibrated", "MF thesis", "differing, default (ours/thesis ×cells)",
                  "differing, calibrated"), rows)


@rendering("fidelity.adrn", "fidelity_cv.json")
def adrn(cv: dict[str, Any]) -> str:
    """ADRN's reading on the k = 0.4 row it was chosen on and on the six rows it was not."""
    rows = [(name, f"{d['chosen_on_k_0.4']['bits']} / 13", f"{d['not_chosen_on_k_0.5_1.0']['bits']} / 78",
             f"{d['not_chosen_on_k_0.5_1.0']['MF_equal']} / 6", " ".join(map(str, d["MF"])))
            for name, d in cv["adrn_reading"].items()]
    return table(("ADRN reading", "k = 0.4 (chosen on)", "k = 0.5 … 1.0 bits", "MF equal", "MF per k"), rows)


@rendering("fidelity.box", "workspace_box.json")
def box(wb: dict[str, Any]) -> str:
    """The box of the pre-registered fit per coordinate: calibration bits (in-sample) and held out."""
    rows = []
    for name, d in wb["box"].items():
        lo, hi = d["calibrated"]
        rows.append((name, "[{:g}, {:g}]".format(*d["default"]), f"[{lo:.4g}, {hi:.4g}]",
                     f"{d['calibration_bits']['default']} → {d['calibration_bits']['calibrated']}",
                     f"{d['held_out_bits']['default']} → {d['held_out_bits']['calibrated']}"))
    return table(("coordinate", "packaged box", "calibrated", "calibration half, in-sample (of 42)",
                  "held-out half (of 42)"), rows)


def _tight(r: dict[str, Any]) -> str:
    t = r["tightest"]
    return f"{t['what']}: {t['margin']:.1f} {t['unit']} ({100 * t['fraction']:.0f} %)"


def _drivable(rb: dict[str, Any]) -> str:
    rows = []
    for track, s in rb["thesis_cells"].items():
        fv = ", ".join(f"{k} ×{n}" for k, n in s["first_violations"].items()) or "—"
        per = ", ".join(f"{m} {n}/7" for m, n in s["drivable_per_mca"].items() if n < 7) or "—"
        rows.append((track, f"{s['drivable']} / {s['cells']}", per, fv))
    return ("**Drivable cells** (the thesis presets, `mcatune validate thesis --workspace robot`):\n\n"
            + table(("S-curve reading", "drivable", "MCAs not drivable at every k (drivable/7)",
                     "first violations (axis, limit ×cells)"), rows))


def _agreement(rb: dict[str, Any]) -> str:
    s = rb["thesis_cells"]["s-curve"]
    rules = list(s["rules"])
    rows = [(col, a["box"], *(a[r] for r in rules)) for col, a in s["agreement"].items()]
    return ("**Agreement with the printed columns**, default S-curve, cells of 84, nothing fitted "
            "(box: our packaged-box column; a rule passes a cell when the robot reaches every pose and "
            "keeps every listed limit):\n\n" + table(("printed column", "box", *rules), rows))


def _fitted(rb: dict[str, Any]) -> str:
    rows = []
    for col, res in rb["fitted_rules"].items():
        for name, d in res.items():
            fits = d["two_fold"]["fits"]
            rs = d["random_splits_held_out_of_84"]
            intervals = " / ".join(f"{f['quantity']} [{f['interval'][0]:.3g}, {f['interval'][1]:.3g}]"
                                   for f in fits)
            rows.append((col, name, intervals,
                         f"{fits[0]['in_sample']} + {fits[1]['in_sample']}", d["two_fold"]["held_out_of_84"],
                         f"{rs['median']:g} [{rs['q1']:g}–{rs['q3']:g}], range {rs['min']:g}–{rs['max']:g}"))
    return ("**Fitted interval rules, cross-validated** (one interval per printed column, fitted on "
            "half of the MCAs like the box; cells of 84):\n\n"
            + table(("printed column", "rule on", "2-fold fits (pre-registered half / other half)",
                     "in-sample bits (42 + 42)", "2-fold held out", "random splits held out, median "
                     "[quartiles]"), rows))


def _shipped(rb: dict[str, Any]) -> str:
    t, d = rb["table_5_11"], rb["default_presets"]
    rows = [(f"{r['mca']} k = {r['k']}", "yes" if r["drivable"] else "**no**", _tight(r),
             f"{1000 * r['reach_margin_m']:.0f} mm") for r in d["rows"]]
    head = ("ride", "drivable", "tightest margin (of the limit)", "reach margin")
    out = (f"**Shipped default presets** (S-curve, packaged plant): drivable in {d['drivable']} of "
           f"{d['cells']}.\n\n" + table(head, rows))
    rows = [(f"{r['mca']} k = {r['k']}", r["MF"], "yes" if r["drivable"] else "**no**", _tight(r),
             f"{1000 * r['reach_margin_m']:.0f} mm") for r in (*t["tightest_five"], *t["closest_reach_five"])]
    und = [f"{r['mca']}@{r['k']}" for r in t["rows"] if not r["drivable"]]
    return (out + f"\n\n**Re-run Tab. 5.11** (`{t['source']}`, commit {t['commit'][:10]}, {t['budget']} "
            f"evaluations per cell): drivable in {t['drivable']} of {t['cells']} cells"
            + (f" (not: {', '.join(und)})" if und else "")
            + "; the five tightest axis margins, then the five closest to the arm's stretch:\n\n"
            + table(("cell", "MF", "drivable", "tightest margin", "reach margin"), rows))


@rendering("fidelity.robot", "fidelity_robot.json")
def robot(rb: dict[str, Any]) -> str:
    """Drivability of the thesis cells, joint rules against the printed columns, the shipped rides."""
    return "\n\n".join((provenance(rb), _drivable(rb), _agreement(rb), _fitted(rb), _shipped(rb)))


def _adopted(cv: dict[str, Any]) -> dict[str, Any]:
    return cv["readings"][cv.get("adopted_reading", next(iter(cv["readings"])))]


@rendering("fidelity.default_agreement", "fidelity_cv.json", block=False)
def default_agreement(cv: dict[str, Any]) -> str:
    d = _adopted(cv)["default_reconstruction"]
    return (f"{d['bits']} of 1,092 table bits agree ({100 * d['bits'] / 1092:.1f} %) and MF equals the "
            f"thesis in {d['MF_equal']} of 84")


@rendering("fidelity.cv_two_fold", "fidelity_cv.json", block=False)
def cv_two_fold(cv: dict[str, Any]) -> str:
    p = _adopted(cv)["two_fold"]["pooled"]
    share = 100 * p["bits"] / p["bits_of"]
    return f"{p['bits']} bits ({share:.1f} %) and {p['MF_equal']} of {p['cells']} cells"


@rendering("fidelity.cv_random", "fidelity_cv.json", block=False)
def cv_random(cv: dict[str, Any]) -> str:
    r = _adopted(cv)["random_splits"]["pooled_84"]
    b, m = r["bits_of_1092"], r["MF_equal_of_84"]
    return (f"median {b['median']:.0f} bits ({100 * b['median'] / 1092:.1f} %) and {m['median']:.0f} cells "
            f"(quartiles {m['q1']:.0f}–{m['q3']:.0f}, range {m['min']}–{m['max']})")


@rendering("fidelity.in_sample_mf_equal", "fidelity_cv.json", block=False)
def in_sample_mf_equal(cv: dict[str, Any]) -> str:
    return str(_adopted(cv)["two_fold"]["a"]["all_84"]["MF_equal"])


@rendering("fidelity.thesis_drivable", "fidelity_robot.json", block=False)
def thesis_drivable(rb: dict[str, Any]) -> str:
    s = rb["thesis_cells"]["s-curve"]
    return f"{s['drivable']} of {s['cells']}"


@rendering("fidelity.table_5_11_drivable", "fidelity_robot.json", block=False)
def table_5_11_drivable(rb: dict[str, Any]) -> str:
    t = rb["table_5_11"]
    return f"all {t['cells']}" if t["drivable"] == t["cells"] else f"{t['drivable']} of {t['cells']}"


def _reading_cell(r: dict[str, Any]) -> str:
    """'bits / MF equal / MF at k = 0.4', or the first words of the error that stopped the ride."""
    if "error" in r:
        return "not solved: " + r["error"].split(":")[0] + ", " + r["error"].split(": ")[1].split(" (")[0]
    return f"{r['bits']} / {r['MF_equal']} / {r['ours_MF'][0]}"


def preset_readings(d: dict[str, Any]) -> str:
    rows = [(f"`{r['reading']}`", _reading_cell(r["default"]), _reading_cell(r["calibrated"]), r["basis"])
            for r in d["readings"]]
    return table(("reading", "default", "calibrated", "basis"), rows)


rendering("fidelity.preset_readings_ops", "preset_readings_ops.json")(preset_readings)
rendering("fidelity.preset_readings_mpc", "preset_readings_mpc.json")(preset_readings)
