"""Cross-validate every reconstruction fitted to the thesis's bits; writes JSON.

    nice python benchmarks/fidelity_cv.py [--splits 50] [--seed 0] [--out benchmarks/results/fidelity_cv.json]

The calibrated reconstruction of ``validate thesis --box calibrated`` is two choices made on the
thesis's printed bits (``benchmarks/workspace_box.py``): the S-curve reading (``TRACK_CANDIDATES``,
the one explaining most bits of the calibration MCAs with the default box) and the workspace box
(per coordinate the interval explaining most C1* bits of the calibration MCAs on that track).  A
figure measured on the MCAs the choices were made on is in-sample; this script reports the whole
procedure out of sample:

* **2-fold**, both splits: the pre-registered halves (``workspace_box.CALIBRATION`` /
  ``HELD_OUT``) each calibrate the reconstruction that scores the other; the two held-out halves
  together predict every one of the 84 cells once (``two_fold.pooled``);
* **repeated random splits**: ``--splits`` random 6/6 splits of the twelve MCAs (cells of one MCA
  stay together), each run both ways (so again every cell is predicted once per split): median,
  quartiles and range of the held-out agreement.

Everything is reported for both C3* readings: e*_f,sh over lateral and surge (criteria profile
``default``, field ``surge_in_C3`` true) or lateral only (Ch. 5 judges the lateral axis; profile
``lateral-C3``); per calibration the reading that agrees better on the calibration half is taken
and scored on the held-out half, with each reading's held-out agreement beside it (``c3_decision``).
ADRN's sway reading (chosen on its k = 0.4 row) is scored on the rows it was not chosen on (k = 0.5 ... 1.0).

Every ride is simulated once per track reading (the box and the criteria thresholds do not change
the ride: ``criteria.thesis_reproduction.rescore``); ``--cache`` keeps the cells between runs.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import random
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "benchmarks"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import workspace_box as wb  # noqa: E402
from provenance import cpu_model, utc_now  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "fidelity_cv.json"
C3_READINGS = {"lateral+surge": "default", "lateral": "lateral-C3"}
"""C3* readings (name -> criteria profile): ``surge_in_C3`` true / false."""


def machine() -> dict[str, Any]:
    """nproc, CPU model, load average and date of the run."""
    return {"nproc": os.cpu_count(), "cpu": cpu_model(), "loadavg": list(os.getloadavg()),
            "date": utc_now(),
            "note": "shared 2-core box (8 sessions); figures are counts, not timings"}


def simulate_tracks(tracks: tuple[str, ...], cache: Path | None) -> dict[str, list[Any]]:
    """Every thesis cell (12 MCAs x 7 k) per track reading, default plant; cached by track name."""
    from criteria.thesis_reproduction import reproduce_thesis
    from mcas.plant.profile import load_plant_profile

    store = pickle.loads(cache.read_bytes()) if cache is not None and cache.exists() else {}
    for name in tracks:
        if name not in store:
            t0 = time.perf_counter()
            store[name] = list(reproduce_thesis(track=wb.make_track(name), plant=load_plant_profile()).cells)
            print(f"simulated {name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
            if cache is not None:
                cache.write_bytes(pickle.dumps(store))
    return {name: store[name] for name in tracks}


def score(cells: list[Any]) -> dict[str, Any]:
    """Bits (13 columns) and MF-equal cells of a set of compared cells."""
    return {"bits": sum(c.agree for c in cells), "bits_of": 13 * len(cells),
            "MF_equal": sum(c.MF_equal for c in cells), "cells": len(cells)}


def _as_box_cell(c: Any) -> dict[str, Any]:
    q = c.cue
    return {"mca": c.mca, "k": c.scale, "thesis": dict(c.thesis),
            "quantities": {"pose_min": dict(q.pose_min), "pose_max": dict(q.pose_max),
                           "max_abs_phi": q.max_abs_phi, "max_abs_theta": q.max_abs_theta}}


def calibrate(by_track: dict[str, list[Any]], cal: set[str], profile: Any) -> dict[str, Any]:
    """The pre-registered procedure on the MCAs ``cal``: track reading, then box, under ``profile``."""
    from criteria.thesis_reproduction import rescore
    from mcas.plant.profile import WorkspaceLimits, load_plant_profile

    limits = load_plant_profile().limits

    def on(cells: list[Any], lim: Any) -> list[Any]:
        return [rescore(c, lim, profile) for c in cells]

    track = max(by_track, key=lambda t: tuple(score(on([c for c in by_track[t] if c.mca in cal], limits))[k]
                                              for k in ("bits", "MF_equal")))
    cal_cells = [_as_box_cell(c) for c in by_track[track] if c.mca in cal]
    box = wb.infer(cal_cells, limits.box(), limits.tilt_max, [])
    fitted = WorkspaceLimits(**{n: tuple(box[n]["calibrated"]) for n in wb.BOX}, tilt_max=limits.tilt_max)
    return {"track": track, "box": {n: box[n]["calibrated"] for n in wb.BOX},
            "cells": on(by_track[track], fitted), "cells_default_box": on(by_track[track], limits)}


def split_scores(by_track: dict[str, list[Any]], half: set[str], profile: Any) -> dict[str, Any]:
    """Calibrate on ``half`` and on its complement; in-sample and held-out agreement of both."""
    mcas = {c.mca for c in next(iter(by_track.values()))}
    out = {}
    for name, cal in (("a", half), ("b", mcas - half)):
        fit = calibrate(by_track, cal, profile)
        out[name] = {"calibration_mcas": sorted(cal), "track": fit["track"], "box": fit["box"],
                     "in_sample": score([c for c in fit["cells"] if c.mca in cal]),
                     "held_out": score([c for c in fit["cells"] if c.mca not in cal]),
                     "all_84": score(fit["cells"]),
                     "held_out_track_only": score([c for c in fit["cells_default_box"] if c.mca not in cal])}
    pooled = {k: out["a"]["held_out"][k] + out["b"]["held_out"][k] for k in ("bits", "bits_of", "MF_equal",
                                                                            "cells")}
    return {**out, "pooled": pooled}


def spread(values: list[float]) -> dict[str, float]:
    q = statistics.quantiles(values, n=4, method="inclusive") if len(values) > 1 else [values[0]] * 3
    return {"median": statistics.median(values), "q1": q[0], "q3": q[2], "min": min(values),
            "max": max(values)}


def random_splits(by_track: dict[str, list[Any]], n: int, seed: int, profile: Any) -> dict[str, Any]:
    """``n`` random 6/6 MCA splits, each calibrated both ways; held-out agreement and its spread."""
    mcas = sorted({c.mca for c in next(iter(by_track.values()))})
    rng = random.Random(seed)
    rows = []
    for _ in range(n):
        half = set(rng.sample(mcas, len(mcas) // 2))
        s = split_scores(by_track, half, profile)
        rows.append({"half": sorted(half), "tracks": [s["a"]["track"], s["b"]["track"]],
                     **{f"{part}_{key}": [s["a"][part][key], s["b"][part][key]]
                        for part in ("in_sample", "held_out") for key in ("bits", "MF_equal")},
                     "pooled_bits": s["pooled"]["bits"], "pooled_MF_equal": s["pooled"]["MF_equal"]})
    return {"splits": n, "seed": seed,
            "held_out_half": {"bits_share": spread([b / 546 for r in rows for b in r["held_out_bits"]]),
                              "MF_equal_of_42": spread([m for r in rows for m in r["held_out_MF_equal"]])},
            "in_sample_half": {"bits_share": spread([b / 546 for r in rows for b in r["in_sample_bits"]]),
                               "MF_equal_of_42": spread([m for r in rows for m in r["in_sample_MF_equal"]])},
            "pooled_84": {"bits_of_1092": spread([r["pooled_bits"] for r in rows]),
                          "MF_equal_of_84": spread([r["pooled_MF_equal"] for r in rows])},
            "tracks_chosen": {t: sum(r["tracks"].count(t) for r in rows) for t in by_track},
            "rows": rows}


def per_mca(cells: list[Any]) -> dict[str, dict[str, Any]]:
    """Bits of 91 and MF-equal cells of 7 per MCA, our MF and the thesis's per k, and the differing
    columns ("theta_E 1/0": cells where ours passes and the thesis's fails)."""
    out = {}
    for m in dict.fromkeys(c.mca for c in cells):
        mine = [c for c in cells if c.mca == m]
        diff: dict[str, int] = {}
        for c in mine:
            for col in c.mismatched:
                if col != "MF":
                    key = f"{col} {c.ours[col]}/{c.thesis[col]}"
                    diff[key] = diff.get(key, 0) + 1
        out[m] = {**score(mine), "ours_MF": [int(c.ours["MF"]) for c in mine],
                  "thesis_MF": [int(c.thesis["MF"]) for c in mine],
                  "differing": dict(sorted(diff.items(), key=lambda kv: -kv[1]))}
    return out


def reading_report(by_track: dict[str, list[Any]], n: int, seed: int, profile: Any) -> dict[str, Any]:
    """One C3* reading: the default reconstruction (nothing fitted), 2-fold and repeated splits."""
    from criteria.thesis_reproduction import rescore
    from mcas.plant.profile import load_plant_profile

    default = [rescore(c, load_plant_profile().limits, profile) for c in by_track["s-curve"]]
    two = split_scores(by_track, set(wb.CALIBRATION), profile)
    fold_a = calibrate(by_track, set(wb.CALIBRATION), profile)
    return {"criteria": profile.name,
            "default_reconstruction": {**score(default), "e_sh_column": _e_sh(default),
                                       "per_mca": per_mca(default)},
            "two_fold": two, "pre_registered_fit_per_mca": per_mca(fold_a["cells"]),
            "random_splits": random_splits(by_track, n, seed, profile)}


def _e_sh(cells: list[Any]) -> int:
    return sum(c.ours["e_sh"] == c.thesis["e_sh"] for c in cells)


def c3_decision(readings: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Per calibration (random splits, both ways): the reading better on the calibration half, held out."""
    rows = {r: rep["random_splits"]["rows"] for r, rep in readings.items()}
    names = list(readings)
    chosen_held, picks, better, worse = [], dict.fromkeys(names, 0), {"bits": 0, "MF_equal": 0}, \
        {"bits": 0, "MF_equal": 0}
    for i in range(len(rows[names[0]])):
        for side in (0, 1):
            cal = {r: (rows[r][i]["in_sample_MF_equal"][side], rows[r][i]["in_sample_bits"][side])
                   for r in names}
            pick = max(names, key=lambda r: (cal[r], r == names[0]))  # ties keep the first (current) reading
            picks[pick] += 1
            chosen_held.append(rows[pick][i]["held_out_MF_equal"][side])
            for key in better:
                a, b = (rows[r][i][f"held_out_{key}"][side] for r in names)
                better[key] += b > a
                worse[key] += b < a
    gains = better["bits"] > worse["bits"] and better["MF_equal"] >= worse["MF_equal"]
    adopt = names[1] if gains else names[0]
    return {"readings": names, "adopted": adopt,
            "rule": f"adopt {names[1]!r} when, held out, it agrees on more bits in more calibrations than "
                    "on fewer, and on more MF-equal cells at least as often as on fewer",
            "chosen_on_calibration_half": picks,
            "held_out_MF_equal_of_chosen": spread(chosen_held),
            f"{names[1]}_better_held_out": better, f"{names[1]}_worse_held_out": worse,
            "calibrations": 2 * len(rows[names[0]])}


def adrn_reading() -> dict[str, Any]:
    """ADRN's sway reading was chosen on its k = 0.4 row: the rows it was not chosen on (k >= 0.5)."""
    import dataclasses

    from criteria.thesis_reproduction import THESIS_SCALES, compare_cell
    from mcas.registry import get_mca

    spec = get_mca("ADRN")
    readings = {"printed": spec.preset("printed"), "thesis (k_y1 <-> k_y2)": spec.preset("thesis"),
                "no sway washout (k_y1 = k_y2 = 0)": dataclasses.replace(spec.preset("thesis"), k_y1=0.0,
                                                                         k_y2=0.0)}
    out = {}
    for name, params in readings.items():
        cells = [compare_cell("ADRN", s, params=params) for s in THESIS_SCALES]
        out[name] = {"chosen_on_k_0.4": score(cells[:1]), "not_chosen_on_k_0.5_1.0": score(cells[1:]),
                     "MF": [int(c.ours["MF"]) for c in cells]}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--splits", type=int, default=50, help="random 6/6 MCA splits (each run both ways)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tracks", default=",".join(wb.TRACK_CANDIDATES))
    ap.add_argument("--cache", default=None, help="pickle file keeping the simulated cells between runs")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    import criteria

    t0 = time.perf_counter()
    by_track = simulate_tracks(tuple(args.tracks.split(",")), Path(args.cache) if args.cache else None)
    readings = {r: reading_report(by_track, args.splits, args.seed, criteria.get_profile(p))
                for r, p in C3_READINGS.items()}
    result = {
        "description": "Out-of-sample agreement with Tab. B.11-B.22 of the calibrated reconstruction "
                       "(S-curve reading + workspace box chosen on half of the MCAs), per C3* reading",
        "command": "nice python benchmarks/fidelity_cv.py "
                   + " ".join(argv if argv is not None else sys.argv[1:]),
        "machine": machine(), "tracks": list(by_track), "pre_registered_halves": [list(wb.CALIBRATION),
                                                                                  list(wb.HELD_OUT)],
        "readings": readings, "c3_decision": c3_decision(readings), "adrn_reading": adrn_reading(),
    }
    result["adopted_reading"] = result["c3_decision"]["adopted"]
    result["wall_s"] = time.perf_counter() - t0
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({"wall_s": result["wall_s"], "c3_decision": result["c3_decision"],
                      **{r: {"default": rep["default_reconstruction"]["bits"],
                             "two_fold_pooled": rep["two_fold"]["pooled"],
                             "random_pooled": rep["random_splits"]["pooled_84"]}
                         for r, rep in readings.items()}}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
