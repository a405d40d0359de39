"""The thesis's own parameters against Tab. B.11-B.22 (criteria.thesis_reproduction, validate thesis)."""

from __future__ import annotations

import json

import pytest

from criteria.report import TABLE_COLUMNS
from criteria.thesis_reproduction import THESIS_SCALES, compare_cell, reproduce_thesis, thesis_bits
from mcas.errors import McatuneError
from mcas.registry import mca_names
from service.cli import main

BITS_FLOOR = 785
"""Committed agreement (of 1,092 bits incl. the MF column); raise it as the reproduction improves."""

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


HELD_OUT_FLOOR = 431
"""Committed held-out agreement (CLG, ADSK, OpRN, OpTYM, ZyRo, exMPCFK: 546 bits) with the calibrated
reconstruction (smooth S-curve, calibrated box); the default track and box give 418 there."""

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
