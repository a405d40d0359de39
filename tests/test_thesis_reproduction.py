"""The thesis's own parameters against Tab. B.11-B.22 (criteria.thesis_reproduction, validate thesis)."""

from __future__ import annotations

import json
import re

import pytest

from criteria.report import TABLE_COLUMNS
from criteria.thesis_reproduction import THESIS_SCALES, compare_cell, reproduce_thesis, thesis_bits
from mcas.errors import McatuneError
from mcas.registry import mca_names
from service.cli import main

BITS_FLOOR = 791
"""Committed agreement (of 1,092 bits incl. the MF column) with C3* read on the lateral shape error
(``THESIS_CRITERIA``; 785 with lateral and surge); raise it as the reproduction improves."""

MF_EQUAL_FLOOR = 24
"""Committed number of the 84 cells whose MF equals the thesis's."""


@pytest.fixture(scope="module")
def reproduction():
    return reproduce_thesis()


def test_packaged_bits_cover_every_mca_and_scale():
    bits = thesis_bits()["bits"]
    assert set(bits) == set(mca_names())
    for rows in bits.values():
        assert tuple(rows) == THESIS_SCALES
        for row in rows.values():
            assert set(row) == set(TABLE_COLUMNS)
            mf = 8 * all(row[c] for c in TABLE_COLUMNS[:7]) + 2 * row["k_S"] + row["k_a"]
            assert row["MF"] - mf in (0, 4)  # the G2 bit depends on C2*/C3*; the rest is the row's


def test_agreement_does_not_fall(reproduction):
    total = reproduction.total()
    assert total["bits_total"] == 1092 and total["cells"] == 84
    assert total["bits_agree"] >= BITS_FLOOR
    assert total["MF_equal"] >= MF_EQUAL_FLOOR
    per = reproduction.per_mca()
    assert sum(s["bits_agree"] for s in per.values()) == total["bits_agree"]


def test_a_cell_counts_its_mismatches():
    cell = compare_cell("ZyRo", "0.40")
    assert cell.thesis == {c: thesis_bits()["bits"]["ZyRo"]["0.40"][c] for c in TABLE_COLUMNS}
    assert cell.agree == 13 - len(cell.mismatched)
    assert cell.MF_equal == ("MF" not in cell.mismatched)
    assert set(cell.quantities) >= {"k_S", "k_S1", "pose_min", "pose_max"}


def test_a_preset_reading_is_an_assumption_and_the_printed_values_stay_runnable():
    reading = compare_cell("ADRN", "0.40")
    assert any("k_y1 = 0.04, k_y2 = 0.0001" in a for a in reading.assumptions)
    assert reading.ours == reading.thesis  # the reading reproduces the k = 0.4 row
    printed = compare_cell("ADRN", "0.40", preset="printed")
    assert not any("k_y1 = 0.04" in a for a in printed.assumptions)
    assert printed.ours["e_sh"] == 0 and printed.thesis["e_sh"] == 1


def test_unknown_scale_is_named():
    with pytest.raises(McatuneError, match="scale"):
        compare_cell("CLRN", "0.45")


def test_cli_json_and_held_out(capsys):
    assert main(["validate", "thesis", "--mca", "CLRN,ZyRo", "--held-out", "ZyRo", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out["per_mca"]) == ["CLRN", "ZyRo"]
    assert out["held_out"]["mcas"] == ["ZyRo"] and out["held_out"]["cells"] == 7
    assert out["calibration"]["mcas"] == ["CLRN"]
    assert out["total"]["bits_agree"] == out["held_out"]["bits_agree"] + out["calibration"]["bits_agree"]
    assert len(out["cells"]) == 14 and out["assumptions"]


def test_cli_human_and_bad_mca(capsys):
    assert main(["validate", "thesis", "--mca", "OpS"]) == 0
    assert "total:" in capsys.readouterr().out
    assert main(["validate", "thesis", "--mca", "nope"]) == 2
    assert "nope" in capsys.readouterr().err


HELD_OUT_FLOOR = 432
"""Committed held-out agreement (CLG, ADSK, OpRN, OpTYM, ZyRo, exMPCFK: 546 bits) with the calibrated
reconstruction (smooth S-curve, calibrated box); one split's figure: the cross-validated ones are
benchmarks/results/fidelity_cv.json's (tested below)."""

HELD_OUT_MF_FLOOR = 20
"""Held-out cells (of 42) whose MF equals the thesis's with the calibrated reconstruction (default: 6)."""


def test_calibrated_box_reports_held_out_half(capsys):
    from service.validate_cmd import BOX_HELD_OUT

    assert main(["validate", "thesis", "--box", "calibrated", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"] == "robocoaster-calibrated-box" and out["track"] == "s-curve-smooth"
    assert out["held_out"]["mcas"] == BOX_HELD_OUT.split(",")
    assert set(out["calibration"]["mcas"]).isdisjoint(out["held_out"]["mcas"])
    assert out["held_out"]["bits_agree"] >= HELD_OUT_FLOOR
    assert out["held_out"]["MF_equal"] >= HELD_OUT_MF_FLOOR
    assert any("inferred from the thesis's C1* bits" in a for a in out["assumptions"])
    assert main(["validate", "thesis", "--box", "calibrated", "--plant", "x.yaml"]) == 2


def test_the_comparison_reads_c3_lateral_and_the_other_reading_is_an_option(capsys):
    from criteria.thesis_reproduction import THESIS_CRITERIA

    assert THESIS_CRITERIA == "lateral-C3"
    assert main(["validate", "thesis", "--mca", "OpTNon", "--json"]) == 0
    lateral = json.loads(capsys.readouterr().out)
    assert lateral["criteria"] == "lateral-C3"
    assert any("lateral only" in a for a in lateral["assumptions"])
    assert main(["validate", "thesis", "--mca", "OpTNon", "--criteria", "default", "--json"]) == 0
    both = json.loads(capsys.readouterr().out)
    assert both["criteria"] == "default"
    assert [c["ours"]["e_sh"] for c in lateral["cells"]] >= [c["ours"]["e_sh"] for c in both["cells"]]


def test_stored_cross_validation_is_out_of_sample_and_below_the_in_sample_figure():
    from pathlib import Path

    data = json.loads((Path(__file__).resolve().parents[1] / "benchmarks" / "results" /
                       "fidelity_cv.json").read_text())
    for rep in data["readings"].values():
        two = rep["two_fold"]
        assert two["pooled"]["cells"] == 84 and two["a"]["held_out"]["cells"] == 42
        assert set(two["a"]["calibration_mcas"]).isdisjoint(two["b"]["calibration_mcas"])
        held = two["a"]["held_out"]["MF_equal"] + two["b"]["held_out"]["MF_equal"]
        assert two["pooled"]["MF_equal"] == held
        rs = rep["random_splits"]
        assert rs["splits"] >= 50 and len(rs["rows"]) == rs["splits"]
        medians = (rs[part]["MF_equal_of_42"]["median"] for part in ("held_out_half", "in_sample_half"))
        assert next(medians) < next(medians)
    assert data["adopted_reading"] == "lateral"


def test_rescore_with_the_same_box_and_profile_is_the_simulated_row(reproduction):
    from criteria.thesis_reproduction import rescore
    from mcas.plant.profile import load_plant_profile

    limits = load_plant_profile().limits
    for cell in reproduction.cells:
        assert rescore(cell, limits).ours == cell.ours, (cell.mca, cell.scale)


def test_rescore_under_another_box_equals_simulating_on_that_plant():
    from importlib import resources

    from criteria.thesis_reproduction import rescore
    from mcas.plant.profile import load_plant_profile
    from service.validate_cmd import CALIBRATED_BOX

    calibrated = load_plant_profile(text=resources.files("mcas.plant").joinpath(CALIBRATED_BOX).read_text())
    for mca, k in (("ADRN", "0.70"), ("OpT", "0.50"), ("ZyRo", "1.00")):
        simulated = compare_cell(mca, k, plant=calibrated)
        assert rescore(compare_cell(mca, k), calibrated.limits).ours == simulated.ours


def test_lateral_c3_reading_drops_only_the_surge_shape_error(reproduction):
    import criteria
    from criteria.thesis_reproduction import rescore
    from mcas.plant.profile import load_plant_profile

    lateral, limits = criteria.get_profile("lateral-C3"), load_plant_profile().limits
    for cell in reproduction.cells:
        row = rescore(cell, limits, lateral).ours
        assert row["e_sh"] == int(cell.cue.e_f_sh <= lateral.delta_O * lateral.k_e)
        assert {c: v for c, v in row.items() if c not in ("e_sh", "MF")} == \
            {c: v for c, v in cell.ours.items() if c not in ("e_sh", "MF")}
        assert row["e_sh"] >= cell.ours["e_sh"] and row["MF"] >= cell.ours["MF"]


def test_cross_validation_never_reads_the_held_out_bits(reproduction):
    import dataclasses
    import importlib.util
    from pathlib import Path

    import criteria

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "fidelity_cv.py"
    spec = importlib.util.spec_from_file_location("fidelity_cv", path)
    cv = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cv)
    cal = set(cv.wb.CALIBRATION)
    cells = list(reproduction.cells)
    flipped = [c if c.mca in cal else dataclasses.replace(c, thesis={k: 1 - v if k != "MF" else 15 - v
                                                                     for k, v in c.thesis.items()})
               for c in cells]
    prof = criteria.get_profile("default")
    a = cv.calibrate({"s-curve": cells}, cal, prof)
    b = cv.calibrate({"s-curve": flipped}, cal, prof)
    assert a["box"] == b["box"] and a["track"] == b["track"]
    # ... and the held-out score is the agreement of those cells only
    s = cv.split_scores({"s-curve": cells}, cal, prof)
    assert s["a"]["held_out"]["cells"] == s["b"]["held_out"]["cells"] == 42
    assert s["pooled"]["bits"] == s["a"]["held_out"]["bits"] + s["b"]["held_out"]["bits"]
    assert s["a"]["all_84"]["bits"] == s["a"]["in_sample"]["bits"] + s["a"]["held_out"]["bits"]


def test_fidelity_page_tables_are_the_stored_json():
    """docs/FIDELITY.md's tables are what benchmarks.pages renders; no in-sample "target met"."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root))
    from benchmarks import pages

    text = (root / "docs" / "FIDELITY.md").read_text()
    assert pages.refresh(text) == text, "run python -m benchmarks.pages"
    names = set(pages.names_in(text))
    assert {f"fidelity.{n}" for n in ("headline", "c3", "per_mca", "adrn", "box", "robot")} <= names
    for page in (text, (root / "README.md").read_text()):
        assert "target met" not in re.sub(r'not\s+"target met"', "", page)
        assert not re.search(r"43\s*(≥|>=)\s*42", page)


def test_workspace_robot_reports_drivability_and_joint_rules_beside_the_box(capsys):
    from criteria.thesis_reproduction import JOINT_RULE_COLUMNS, JOINT_RULES

    assert main(["validate", "thesis", "--mca", "ZyRo,OpS", "--workspace", "robot", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    robot = out["robot"]
    assert out["workspace"] == "robot" and robot["cells"] == 14
    assert robot["drivable"] == sum(c["robot"]["drivable"] for c in out["cells"])
    for c in out["cells"]:
        r = c["robot"]
        assert r["rules"]["drivable"] == int(r["drivable"])
        assert (r["first_violation"] is None) == r["drivable"]
        # the rules are nested: drivable => reach+range+speed => reach+range
        assert r["rules"]["drivable"] <= r["rules"]["reach+range+speed"] <= r["rules"]["reach+range"]
    for col in JOINT_RULE_COLUMNS:
        a = robot["agreement"][col]
        assert set(a) == {"box", *JOINT_RULES} and all(0 <= v <= 14 for v in a.values())
    theta = sum(c["ours"]["theta_E"] == c["thesis"]["theta_E"] for c in out["cells"])
    assert robot["agreement"]["theta_E"]["box"] == theta
    drive = sum(c["robot"]["drivable"] == c["thesis"]["alpha"] for c in out["cells"])
    assert robot["agreement"]["alpha"]["drivable"] == drive
    # the bits still judge C1* on the box columns: the same as without the robot
    assert main(["validate", "thesis", "--mca", "ZyRo,OpS", "--json"]) == 0
    box = json.loads(capsys.readouterr().out)
    assert box["total"] == out["total"] and "robot" not in box and "robot" not in box["cells"][0]
    assert main(["validate", "thesis", "--mca", "ZyRo", "--workspace", "robot"]) == 0
    assert "drivable in" in capsys.readouterr().out


def test_stored_box_fit_is_the_shipped_calibrated_box():
    from importlib import resources
    from pathlib import Path

    import yaml

    from service.validate_cmd import CALIBRATED_BOX

    fit = json.loads((Path(__file__).resolve().parents[1] / "benchmarks" / "results" /
                      "workspace_box.json").read_text())
    shipped = yaml.safe_load(resources.files("mcas.plant").joinpath(CALIBRATED_BOX).read_text())["limits"]
    for name, d in fit["box"].items():
        assert [round(v, 4) for v in d["calibrated"]] == pytest.approx(shipped[name], abs=1e-4), name
