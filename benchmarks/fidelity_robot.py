"""The robot against the thesis: drivable cells, joint rules, and the shipped rides' tightest margins.

    nice python benchmarks/fidelity_robot.py [--splits 50] [--seed 0] [--out FILE]

(default ``--out benchmarks/results/fidelity_robot.json``)

1. **The thesis's cells.** Every MCA's ``thesis`` preset at k = 0.4 … 1.0 (``validate thesis
   --workspace robot``) on the default S-curve and on the smooth reading: whether the KR 500-1 can
   drive our ride (the KRSS check, ``mcas.plant.robot_check``), the first violations, and the
   agreement of the joint rules (``criteria.thesis_reproduction.JOINT_RULES``, nothing fitted) with
   the printed θ_E, α and C1 columns beside our box columns'.  The thesis says its rides were
   verified in KRSS, so a cell we cannot drive marks where our reconstruction differs from the thesis's.
2. **Fitted rules, cross-validated.** One interval on a single quantity per printed column, fitted
   like the workspace box (``workspace_box.infer``) on the calibration MCAs: on the box coordinate
   itself (θ_E, α) or on the best robot axis (A1 … A6 extremes, the axis chosen on the calibration
   half too); 2-fold on the pre-registered halves and over ``--splits`` random 6/6 MCA splits, both
   ways, scored on the held-out MCAs.
3. **The shipped rides.** Every cell of the re-run Tab. 5.11 (``benchmarks/results/table_5_11.json``)
   and every MCA's ``default`` preset at k = 0.4 and 0.6 on the S-curve: drivable, and the tightest
   margin (``RobotCheck.tightest``) and reach margin.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "benchmarks"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import workspace_box as wb  # noqa: E402
from fidelity_cv import machine, spread  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "fidelity_robot.json"
TABLE = ROOT / "benchmarks" / "results" / "table_5_11.json"
FITTED_COLUMNS = ("theta_E", "alpha")
AXES = ("A1", "A2", "A3", "A4", "A5", "A6")
AXIS_PLAUSIBLE = {a: (-720.0, 720.0) for a in AXES}
"""Axis intervals a fitted rule may take (deg): within two turns either way (no axis of the KR 500-1
turns further)."""


def thesis_plant() -> Any:
    from mcas.plant.profile import load_plant_profile

    return load_plant_profile().with_overrides(require_drivable=False)


def thesis_cells(track: str) -> Any:
    from criteria.thesis_reproduction import reproduce_thesis

    return reproduce_thesis(track=wb.make_track(track), plant=thesis_plant())


def _rule_cell(c: Any, column: str, quantity: str) -> dict[str, Any]:
    """A cell as ``workspace_box.infer`` reads it: the extremes of ``quantity`` and the printed bit."""
    if quantity in AXES:
        ax = c.robot["axes"][quantity]
        lo, hi = ax["min_deg"], ax["max_deg"]
    else:
        lo, hi = c.cue.pose_min[quantity], c.cue.pose_max[quantity]
    return {"mca": c.mca, "thesis": {quantity: int(c.thesis[column])},
            "quantities": {"pose_min": {quantity: lo}, "pose_max": {quantity: hi},
                           "max_abs_phi": c.cue.max_abs_phi, "max_abs_theta": c.cue.max_abs_theta}}


def _fit(cells: list[Any], column: str, quantities: tuple[str, ...], cal: set[str]) -> dict[str, Any]:
    """The interval rule on one of ``quantities`` explaining most calibration bits of ``column``."""
    from mcas.plant.profile import load_plant_profile

    limits = load_plant_profile().limits
    best = None
    for quantity in quantities:
        rc = [_rule_cell(c, column, quantity) for c in cells]
        default = {quantity: limits.box()[quantity]} if quantity not in AXES else {quantity: (-185.0, 185.0)}
        plausible = AXIS_PLAUSIBLE if quantity in AXES else wb.PLAUSIBLE
        fitted = wb.infer([r for r in rc if r["mca"] in cal], default, limits.tilt_max, [],
                          names=(quantity,), plausible=plausible)[quantity]
        lo, hi = fitted["calibrated"]
        held = [r for r in rc if r["mca"] not in cal]
        cand = {"quantity": quantity, "interval": [lo, hi],
                "in_sample": fitted["calibration_bits"]["calibrated"],
                "held_out": wb.explained(held, quantity, lo, hi, limits.tilt_max), "held_out_of": len(held)}
        if best is None or cand["in_sample"] > best["in_sample"]:
            best = cand
    return best


def fitted_rules(cells: list[Any], n: int, seed: int) -> dict[str, Any]:
    """Per printed column: the box coordinate's and the best axis's fitted interval, cross-validated."""
    mcas = sorted({c.mca for c in cells})
    rng = random.Random(seed)
    halves = [set(wb.CALIBRATION)] + [set(rng.sample(mcas, len(mcas) // 2)) for _ in range(n)]
    out = {}
    for column in FITTED_COLUMNS:
        res: dict[str, Any] = {}
        for name, quantities in (("box coordinate", (column,)), ("best robot axis", AXES)):
            pooled = []
            for i, half in enumerate(halves):
                fits = [_fit(cells, column, quantities, cal) for cal in (half, set(mcas) - half)]
                pooled.append(sum(f["held_out"] for f in fits))
                if i == 0:
                    res[name] = {"two_fold": {"fits": fits, "held_out_of_84": pooled[0]}}
            res[name]["random_splits_held_out_of_84"] = spread(pooled[1:])
        out[column] = res
    return out


def ride_margins(mca: str, params: Any, k: float) -> dict[str, Any]:
    """Drivable, tightest margin and reach margin of one ride on the S-curve with the packaged plant."""
    from mcas.pipeline import simulate_ride
    from mcas.registry import get_mca
    from mcas.tracks import get_track

    spec = get_mca(mca)
    check = simulate_ride(spec, params, get_track("s-curve"), k).robot
    return {"mca": spec.name, "k": f"{k:.2f}", "drivable": check.feasible,
            "first_violation": check.first_violation(), "tightest": check.tightest(),
            "reach_margin_m": float(check.reach.min())}


def table_5_11() -> dict[str, Any]:
    """Every stored cell of the re-run Tab. 5.11, re-simulated from its stored parameters."""
    from mcas.algorithms.base import make_params
    from mcas.registry import get_mca

    data = json.loads(TABLE.read_text())
    rows = [ride_margins(m, make_params(get_mca(m).params_type, c["params"], where=f"{m}@{k}"), float(k))
            | {"MF": c["MF"]} for m, row in data["cells"].items() for k, c in row.items()]
    return {"source": str(TABLE.relative_to(ROOT)), "commit": data["commit"], "budget": data["budget"],
            "cells": len(rows), "drivable": sum(r["drivable"] for r in rows),
            "tightest_five": sorted(rows, key=lambda r: r["tightest"]["fraction"])[:5],
            "closest_reach_five": sorted(rows, key=lambda r: r["reach_margin_m"])[:5], "rows": rows}


def default_presets() -> dict[str, Any]:
    """Every MCA's shipped ``default`` preset at k = 0.4 and 0.6."""
    from mcas.registry import get_mca, mca_names

    rows = [ride_margins(m, get_mca(m).preset("default"), k) for m in mca_names() for k in (0.4, 0.6)]
    return {"cells": len(rows), "drivable": sum(r["drivable"] for r in rows), "rows": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--splits", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    thesis = {}
    fitted = None
    for track in ("s-curve", "s-curve-smooth"):
        rep = thesis_cells(track)
        summary = rep.robot()
        summary["undrivable_cells"] = [f"{c.mca}@{c.scale}" for c in rep.cells if not c.robot["drivable"]]
        thesis[track] = summary
        if track == "s-curve":
            fitted = fitted_rules(list(rep.cells), args.splits, args.seed)
        print(f"{track}: drivable {summary['drivable']}/{summary['cells']}", file=sys.stderr, flush=True)
    result = {
        "description": "KR 500-1 (KRSS check) against the thesis's cells; joint rules beside the box; the "
                       "shipped rides' tightest margins",
        "command": "nice python benchmarks/fidelity_robot.py " + " ".join(argv if argv is not None
                                                                          else sys.argv[1:]),
        "machine": machine(), "thesis_cells": thesis, "fitted_rules": fitted,
        "table_5_11": table_5_11(), "default_presets": default_presets(),
    }
    result["wall_s"] = time.perf_counter() - t0
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({"thesis_drivable": {t: s["drivable"] for t, s in thesis.items()},
                      "table_5_11_drivable": result["table_5_11"]["drivable"],
                      "defaults_drivable": result["default_presets"]["drivable"]}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
