"""The committed auto-tuned Tab. 5.11 (benchmarks/results/table_5_11.json) re-simulates to its stored MF,
and the robot can drive every cell."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import criteria
from mcas.algorithms.base import make_params
from mcas.pipeline import simulate_ride
from mcas.registry import get_mca
from mcas.tracks import get_track
from tuner.cost import study_profile

TABLE = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "table_5_11.json"


def _cells():
    data = json.loads(TABLE.read_text())
    return [(m, k, c) for m, row in data["cells"].items() for k, c in row.items()]


def test_file_records_its_commit_and_budget():
    data = json.loads(TABLE.read_text())
    assert len(data["commit"]) == 40 and data["budget"] > 0 and data["sampler"]
    for _, _, c in _cells():
        keys = {"params", "searched", "MF", "row", "k_S", "k_S1", "cost", "budget", "seed", "sampler"}
        assert keys <= set(c)


def test_high_cells_deliver_the_requested_scale():
    for m, k, c in _cells():
        if c["MF"] >= 14:
            assert 0.9 <= c["k_S1"] <= 1.0, (m, k, c["k_S1"])


@pytest.mark.parametrize("mca,k,cell", _cells(), ids=lambda v: v if isinstance(v, str) else "")
def test_stored_cell_resimulates_to_its_MF(mca, k, cell):
    spec = get_mca(mca)
    params = make_params(spec.params_type, cell["params"], where=f"{mca}@{k} params")
    motion = simulate_ride(spec, params, get_track("s-curve"), float(k))
    report = criteria.evaluate(motion, study_profile("default", cell["scale_criterion"]))
    assert report.MF == cell["MF"]
    # the compiled filter design keeps CLRN/CLG's high-pass DC zero exact: k_S moves by ~1e-9 there
    assert report.quantities.k_S1 == pytest.approx(cell["k_S1"], rel=1e-6)
    assert criteria.bits_table_row(report) == cell["row"]
    assert motion.robot.feasible, (mca, k, motion.robot.first_violation())  # the KR 500-1 can drive it
