"""Infer the unpublished workspace box (Pham 2014) from the thesis's C1* bits; prints JSON.

    nice python benchmarks/workspace_box.py [--write]

For each box coordinate c (x_E, y_E, z_E, φ_E, θ_E, ψ_E, α) every printed pass/fail bit of
Tab. B.11-B.22 bounds the limits from one side, given our simulated extremes of the thesis
preset's ride: a 1 says lower ≤ min c and max c ≤ upper, a 0 says min c < lower or max c > upper.
Candidate limits are the midpoints between neighbouring simulated extremes (and the current
default); the interval that explains the most bits of the *calibration* MCAs wins, ties broken
by the candidate closest to the current default box.  The φ_E/θ_E columns also hold the
|φ_S|, |θ_S| ≤ 30° tilt bound, which stays as it is.

First the track: the Fig. 5.12b curvature profile is not recoverable, so the reading of the
S-curve (``TRACK_CANDIDATES``) that explains most bits of the calibration half with the default box
is chosen; the box is then inferred on that track.

Calibration half (fixed by registry position before looking at any result: every other MCA,
starting with the first): CLRN, ADRN, OpS, OpT, OpTNon, MPC.  Held out: CLG, ADSK, OpRN, OpTYM,
ZyRo, exMPCFK.  The JSON reports, per coordinate, the bits each candidate explains on both
halves, and the whole-table agreement with the default and the calibrated box, per half.
``--write`` stores the calibrated box in ``mcas/plant/data/robocoaster_calibrated_box.yaml``
(used by ``mcatune validate thesis --box calibrated``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CALIBRATION = ("CLRN", "ADRN", "OpS", "OpT", "OpTNon", "MPC")
HELD_OUT = ("CLG", "ADSK", "OpRN", "OpTYM", "ZyRo", "exMPCFK")
BOX = ("x_E", "y_E", "z_E", "phi_E", "theta_E", "psi_E", "alpha")
TILT = {"phi_E": "max_abs_phi", "theta_E": "max_abs_theta"}
PLAUSIBLE = {"x_E": (-4.0, 4.0), "y_E": (-4.0, 4.0), "z_E": (1.0, 4.0), "phi_E": (-math.pi / 2, math.pi / 2),
             "theta_E": (-math.pi / 2, math.pi / 2), "psi_E": (-2 * math.pi, 2 * math.pi),
             "alpha": (-2 * math.pi, 2 * math.pi)}
"""Limits a candidate may take (a robot box, not a fit to a drifting ride): positions within 4 m of
the base axis, tilts within ±90°, α and ψ_E within one turn either way."""


def _predicted(cell: dict[str, Any], name: str, lo: float, hi: float, tilt_max: float) -> int:
    q = cell["quantities"]
    ok = lo <= q["pose_min"][name] and q["pose_max"][name] <= hi
    if name in TILT:
        ok = ok and q[TILT[name]] <= tilt_max
    return int(ok)


def explained(cells: list[dict[str, Any]], name: str, lo: float, hi: float, tilt_max: float) -> int:
    """Printed bits of column ``name`` that the box [lo, hi] reproduces."""
    return sum(_predicted(c, name, lo, hi, tilt_max) == c["thesis"][name] for c in cells)


def _candidates(values: list[float], default: float) -> list[float]:
    v = sorted(set(values))
    mids = [(a + b) / 2 for a, b in zip(v, v[1:], strict=False)]
    span = (v[-1] - v[0]) or 1.0
    return sorted({*mids, v[0] - 0.01 * span, v[-1] + 0.01 * span, default})


def _plausible(name: str, values: list[float], plausible: dict[str, tuple[float, float]]) -> list[float]:
    lo, hi = plausible[name]
    return [v for v in values if lo <= v <= hi]


def infer(cells: list[dict[str, Any]], default: dict[str, tuple[float, float]], tilt_max: float,
          held: list[dict[str, Any]], names: tuple[str, ...] = BOX,
          plausible: dict[str, tuple[float, float]] = PLAUSIBLE) -> dict[str, Any]:
    """Per coordinate of ``names``: the [lo, hi] explaining the most calibration bits of the column of
    the same name (ties: nearest the default), searched within ``plausible``."""
    out = {}
    for name in names:
        lo_d, hi_d = default[name]
        lows = _candidates([c["quantities"]["pose_min"][name] for c in cells], lo_d)
        highs = _candidates([c["quantities"]["pose_max"][name] for c in cells], hi_d)
        los, his = _plausible(name, lows, plausible), _plausible(name, highs, plausible)
        scored = []
        for lo in los:
            for hi in his:
                if lo < hi:
                    dist = abs(lo - lo_d) + abs(hi - hi_d)
                    scored.append((explained(cells, name, lo, hi, tilt_max), -dist, lo, hi))
        best = max(scored)
        top = sorted(scored, reverse=True)[:5]
        out[name] = {"default": [lo_d, hi_d], "calibrated": [best[2], best[3]],
                     "calibration_bits": {"default": explained(cells, name, lo_d, hi_d, tilt_max),
                                          "calibrated": best[0], "of": len(cells)},
                     "held_out_bits": {"default": explained(held, name, lo_d, hi_d, tilt_max),
                                       "calibrated": explained(held, name, best[2], best[3], tilt_max),
                                       "of": len(held)},
                     "candidates": [{"box": [lo, hi], "calibration_bits": n,
                                     "held_out_bits": explained(held, name, lo, hi, tilt_max)}
                                    for n, _, lo, hi in top]}
    return out


TRACK_CANDIDATES = ("s-curve", "s-curve-smooth", "s-curve:ramp=0.75", "s-curve:ramp=2.5", "s-curve:ramp=3.5",
                    "s-curve:ramp=4.3")
"""Readings of the unrecoverable Fig. 5.12b curvature profile: the default trapezoid (clothoid ramp
1.25 s), the smooth sin|sin| variant, and trapezoids with other ramp times (jerk A/t_r)."""


def make_track(name: str) -> Any:
    from mcas.tracks import get_track
    from mcas.tracks.s_curve import SCurveParams, s_curve

    if name.startswith("s-curve:ramp="):
        return s_curve(SCurveParams(ramp=float(name.split("=", 1)[1])))
    return get_track(name)


def select_track(names: tuple[str, ...], plant: Any) -> tuple[str, list[dict[str, Any]]]:
    """The track reading that explains most calibration bits (default box); every candidate's scores."""
    from criteria.thesis_reproduction import reproduce_thesis

    rows = []
    for name in names:
        rep = reproduce_thesis(track=make_track(name), plant=plant)
        rows.append({"track": name, "calibration": rep.for_mcas(CALIBRATION).total(),
                     "held_out": rep.for_mcas(HELD_OUT).total()})
    best = max(rows, key=lambda r: (r["calibration"]["bits_agree"], r["calibration"]["MF_equal"]))
    return best["track"], rows


def main(argv: list[str] | None = None) -> int:
    import yaml

    from criteria.thesis_reproduction import reproduce_thesis
    from mcas.plant.profile import WorkspaceLimits, load_plant_profile

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="store the calibrated box in the package")
    ap.add_argument("--tracks", default=",".join(TRACK_CANDIDATES),
                    help="track readings to choose from on the calibration half (first = default)")
    args = ap.parse_args(argv)
    plant = load_plant_profile()
    track_name, track_rows = select_track(tuple(args.tracks.split(",")), plant)
    track = make_track(track_name)
    rep = reproduce_thesis(plant=plant, track=track)
    cells = [c.as_dict() for c in rep.cells]
    cal = [c for c in cells if c["mca"] in CALIBRATION]
    held = [c for c in cells if c["mca"] in HELD_OUT]
    box = infer(cal, plant.limits.box(), plant.limits.tilt_max, held)
    limits = WorkspaceLimits(**{n: tuple(box[n]["calibrated"]) for n in BOX}, tilt_max=plant.limits.tilt_max)
    calibrated = plant.with_overrides(limits=limits)
    rep_cal = reproduce_thesis(plant=calibrated, track=track)
    result = {
        "calibration_mcas": list(CALIBRATION), "held_out_mcas": list(HELD_OUT),
        "track": track_name, "track_candidates": track_rows, "box": box,
        "agreement": {
            "default_box": {"calibration": rep.for_mcas(CALIBRATION).total(),
                            "held_out": rep.for_mcas(HELD_OUT).total(), "all": rep.total()},
            "calibrated_box": {"calibration": rep_cal.for_mcas(CALIBRATION).total(),
                               "held_out": rep_cal.for_mcas(HELD_OUT).total(), "all": rep_cal.total()}},
    }
    if args.write:
        path = ROOT / "mcas" / "plant" / "data" / "robocoaster_calibrated_box.yaml"
        data = yaml.safe_load((ROOT / "mcas" / "plant" / "data" / "robocoaster.yaml").read_text())
        data["name"] = "robocoaster-calibrated-box"
        data.pop("robot", None)  # the robot is the packaged one (read from robocoaster.yaml)
        data["limits"] = {**{n: [float(round(v, 4)) for v in box[n]["calibrated"]] for n in BOX},
                          "tilt_max": plant.limits.tilt_max}
        held_share = result["agreement"]["calibrated_box"]["held_out"]["bits_share"]
        data["assumptions"] = [
            "plant: workspace box inferred from the thesis's C1* bits (Tab. B.11-B.22) by "
            f"benchmarks/workspace_box.py on track {track_name!r}, calibrated on {', '.join(CALIBRATION)}; "
            "held-out "
            f"{', '.join(HELD_OUT)} agree on {100 * held_share:.1f} % of their bits; not Pham 2014's "
            "published limits", *plant.assumptions[1:]]
        header = ("# Robocoaster with the workspace box inferred from the thesis's C1* bits\n"
                  "# (generated by benchmarks/workspace_box.py --write; see docs/FIDELITY.md).\n")
        path.write_text(header + yaml.safe_dump(data, sort_keys=False))
        result["written"] = str(path.relative_to(ROOT))
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
