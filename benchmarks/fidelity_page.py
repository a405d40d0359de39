"""Regenerate the tables of docs/FIDELITY.md from the stored JSON (no simulation).

    python benchmarks/fidelity_page.py [--check]

Each generated block of the page sits between ``<!-- fidelity_page: NAME -->`` and
``<!-- /fidelity_page -->``; this script rewrites the blocks from
``benchmarks/results/fidelity_cv.json`` (``benchmarks/fidelity_cv.py``),
``benchmarks/results/workspace_box.json`` (``benchmarks/workspace_box.py``) and, when present,
``benchmarks/results/fidelity_robot.json`` (``benchmarks/fidelity_robot.py``) and leaves the
prose around them alone.  ``--check`` exits 1 when the page is not what the JSON gives.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "FIDELITY.md"
RESULTS = ROOT / "benchmarks" / "results"
BLOCK = re.compile(r"(<!-- fidelity_page: (?P<name>[a-z_0-9]+) -->\n)(?P<body>.*?)(<!-- /fidelity_page -->)",
                   re.S)


def _table(header: tuple[str, ...], rows: list[tuple[Any, ...]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _pct(bits: int, of: int) -> str:
    return f"{bits} ({100 * bits / of:.1f} %)"


def _spread(s: dict[str, float], fmt: str = "{:g}") -> str:
    f = fmt.format
    return f"{f(s['median'])} [{f(s['q1'])}–{f(s['q3'])}], range {f(s['min'])}–{f(s['max'])}"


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
    return _table(("reconstruction", "measured on", *(f"C3* {r}: bits / MF equal" for r in names)), rows)


def tracks(cv: dict[str, Any]) -> str:
    """How often each S-curve reading was chosen on a calibration half."""
    names = list(cv["readings"])
    counts = {r: cv["readings"][r]["random_splits"]["tracks_chosen"] for r in names}
    of = 2 * cv["readings"][names[0]]["random_splits"]["splits"]
    return _table(("S-curve reading", *(f"chosen (C3* {r}, of {of})" for r in names)),
                  [(t, *(counts[r][t] for r in names)) for t in cv["tracks"]])


def c3(cv: dict[str, Any]) -> str:
    """The two C3* readings side by side and the per-split choice."""
    d = cv["c3_decision"]
    a, b = d["readings"]
    ra, rb = cv["readings"][a], cv["readings"][b]
    rows = [("e_sh column, default reconstruction (of 84)", ra["default_reconstruction"]["e_sh_column"],
             rb["default_reconstruction"]["e_sh_column"]),
            ("all bits / MF equal, default reconstruction", f"{ra['default_reconstruction']['bits']} / "
             f"{ra['default_reconstruction']['MF_equal']}", f"{rb['default_reconstruction']['bits']} / "
             f"{rb['default_reconstruction']['MF_equal']}"),
            ("2-fold cross-validated bits / MF equal", f"{ra['two_fold']['pooled']['bits']} / "
             f"{ra['two_fold']['pooled']['MF_equal']}", f"{rb['two_fold']['pooled']['bits']} / "
             f"{rb['two_fold']['pooled']['MF_equal']}"),
            ("chosen on the calibration half", f"{d['chosen_on_calibration_half'][a]} of {d['calibrations']}",
             f"{d['chosen_on_calibration_half'][b]} of {d['calibrations']}")]
    better, worse = d[f"{b}_better_held_out"], d[f"{b}_worse_held_out"]
    text = _table(("", f"C3* {a}", f"C3* {b}"), rows)
    return text + (f"\nHeld out, over {d['calibrations']} calibrations, *{b}* agrees on more bits in "
                   f"{better['bits']} and fewer in {worse['bits']}; on more MF-equal cells in "
                   f"{better['MF_equal']} and fewer in {worse['MF_equal']}. The reading chosen on each "
                   f"calibration half gives {_spread(d['held_out_MF_equal_of_chosen'])} MF-equal held-out "
                   "cells of 42.\n")


def per_mca(cv: dict[str, Any], reading: str) -> str:
    """Per MCA: the default reconstruction and the pre-registered fit (calibration half in-sample)."""
    r = cv["readings"][reading]
    cal = set(r["two_fold"]["a"]["calibration_mcas"])
    rows = []
    for m, d in r["default_reconstruction"]["per_mca"].items():
        c = r["pre_registered_fit_per_mca"][m]
        half = "calibration (in-sample)" if m in cal else "held out"
        rows.append((m, half, f"{d['bits']} / {d['MF_equal']}",
                     f"{c['bits']} / {c['MF_equal']}", " ".join(map(str, d["ours_MF"])),
                     " ".join(map(str, c["ours_MF"])), " ".join(map(str, d["thesis_MF"])),
                     _differing(d["differing"]), _differing(c["differing"])))
    return _table(("MCA", "half of the fit", "default: bits / MF equal", "calibrated: bits / MF equal",
                   "MF default", "MF calibrated", "MF thesis", "differing, default (ours/thesis ×cells)",
                   "differing, calibrated"), rows)


def _differing(diff: dict[str, int]) -> str:
    return ", ".join(f"{k} ×{n}" for k, n in diff.items()) or "—"


def adrn(cv: dict[str, Any]) -> str:
    """ADRN's reading on the k = 0.4 row it was chosen on and on the six rows it was not."""
    rows = [(name, f"{d['chosen_on_k_0.4']['bits']} / 13", f"{d['not_chosen_on_k_0.5_1.0']['bits']} / 78",
             f"{d['not_chosen_on_k_0.5_1.0']['MF_equal']} / 6", " ".join(map(str, d["MF"])))
            for name, d in cv["adrn_reading"].items()]
    return _table(("ADRN reading", "k = 0.4 (chosen on)", "k = 0.5 … 1.0 bits", "MF equal", "MF per k"), rows)


def box(wb: dict[str, Any]) -> str:
    """The box of the pre-registered fit per coordinate: calibration bits (in-sample) and held out."""
    rows = []
    for name, d in wb["box"].items():
        lo, hi = d["calibrated"]
        rows.append((name, "[{:g}, {:g}]".format(*d["default"]), f"[{lo:.4g}, {hi:.4g}]",
                     f"{d['calibration_bits']['default']} → {d['calibration_bits']['calibrated']}",
                     f"{d['held_out_bits']['default']} → {d['held_out_bits']['calibrated']}"))
    return _table(("coordinate", "packaged box", "calibrated", "calibration half, in-sample (of 42)",
                   "held-out half (of 42)"), rows)


def machine(cv: dict[str, Any]) -> str:
    m = cv["machine"]
    return (f"`{cv['command']}` — {m['date']}, {m['nproc']} × {m['cpu']}, load {m['loadavg'][0]:.1f} "
            f"({m['note']}).\n")


def robot_blocks(rb: dict[str, Any]) -> dict[str, str]:
    """Blocks from fidelity_robot.json (drivability of the thesis cells, joint rules, tightest margins)."""
    from fidelity_robot import page_blocks

    return page_blocks(rb)


def blocks() -> dict[str, str]:
    cv = json.loads((RESULTS / "fidelity_cv.json").read_text())
    chosen = cv.get("adopted_reading", list(cv["readings"])[0])
    out = {"cv_machine": machine(cv), "headline": headline(cv), "tracks": tracks(cv), "c3": c3(cv),
           "per_mca": per_mca(cv, chosen), "adrn": adrn(cv)}
    box_json = RESULTS / "workspace_box.json"
    if box_json.exists():
        out["box"] = box(json.loads(box_json.read_text()))
    robot = RESULTS / "fidelity_robot.json"
    if robot.exists():
        sys.path.insert(0, str(ROOT / "benchmarks"))
        out.update(robot_blocks(json.loads(robot.read_text())))
    return out


def render(page: str, generated: dict[str, str]) -> str:
    def sub(m: re.Match[str]) -> str:
        name = m.group("name")
        body = generated.get(name, m.group("body"))
        return m.group(1) + body + m.group(4)

    return BLOCK.sub(sub, page)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the page differs from the JSON's tables")
    args = ap.parse_args(argv)
    page = PAGE.read_text()
    new = render(page, blocks())
    if args.check:
        return int(new != page)
    PAGE.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
