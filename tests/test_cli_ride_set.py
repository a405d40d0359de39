"""Ride sets at the CLI: `tracks`, `simulate --tracks` (held-out report), `tune --tracks --aggregate`."""

from __future__ import annotations

import json

import pytest

from mcas.tracks import track_names
from service.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_tracks_lists_every_ride_with_its_facts(capsys):
    code, out, _ = run(capsys, "tracks", "--json")
    rows = {r["name"]: r for r in json.loads(out)}
    assert code == 0 and tuple(rows) == track_names()
    assert rows["s-curve"]["peak_f_y"] == pytest.approx(2.575)
    assert rows["s-curve"]["peak_jerk"] == pytest.approx(2.06, abs=1e-6)
    assert rows["country-road"]["duration_s"] > 50
    code, out, _ = run(capsys, "tracks")
    assert "iso-double-lane-change" in out and "peak jerk" in out


def test_simulate_tracks_is_the_single_ride_score_per_ride(capsys):
    code, out, _ = run(capsys, "simulate", "--mca", "clrn", "--scale", "0.4", "--tracks", "s-curve,corner",
                       "--json")
    d = json.loads(out)
    assert code == 0 and [r["track"] for r in d["rides"]] == ["s-curve", "corner"]
    for r in d["rides"]:
        _, one, _ = run(capsys, "simulate", "--mca", "clrn", "--scale", "0.4", "--track", r["track"],
                        "--json")
        assert json.loads(one)["MF"] == r["MF"]
    assert d["worst_MF"] == min(r["MF"] for r in d["rides"]) and d["rides"][0]["role"] is None


def test_tune_tracks_reports_per_ride_and_feeds_a_held_out_report(capsys, tmp_path):
    code, out, _ = run(capsys, "tune", "--mca", "clrn", "--scale", "0.5", "--tracks", "s-curve,corner",
                       "--aggregate", "worst", "--budget", "4", "--seed", "0", "--backend", "sequential",
                       "--no-progress", "--json")
    assert code == 0
    d = json.loads(out)
    assert [r["track"] for r in d["rides"]] == ["s-curve", "corner"] and d["evaluations"] == 4
    assert d["best"]["MF"] == d["worst_MF"] == min(r["MF"] for r in d["rides"])
    assert d["best"]["cost"] == pytest.approx(max(r["cost"] for r in d["rides"]))  # 'worst' aggregate
    assert d["stored"] is True and any("ride set: 2 rides" in a for a in d["assumptions"])
    params = tmp_path / "tuned.json"
    params.write_text(out)
    code, out, _ = run(capsys, "simulate", "--mca", "clrn", "--scale", "0.5", "--params", str(params),
                       "--tracks", "s-curve,corner,slalom", "--json")
    rep = json.loads(out)
    assert code == 0 and [r["role"] for r in rep["rides"]] == ["tuned", "tuned", "held out"]
    assert [r["MF"] for r in rep["rides"][:2]] == [r["MF"] for r in d["rides"]]  # the same parameter set
    assert rep["held_out_worst_MF"] == rep["rides"][2]["MF"]


def test_mf_first_drops_the_exponential_penalties(capsys):
    code, out, _ = run(capsys, "tune", "--mca", "clrn", "--scale", "0.5", "--tracks",
                       "s-curve,double-lane-change", "--budget", "2", "--seed", "0", "--backend",
                       "sequential", "--no-progress", "--mf-first", "--json")
    d = json.loads(out)
    from tuner.ride_set import MF_FIRST_WEIGHTS

    assert code == 0 and d["weights"] == MF_FIRST_WEIGHTS.as_dict()  # stored with the study
    assert d["best"]["cost"] < 1e6  # 1000 per missing MF point + violation: no e^x^2 overflow


@pytest.mark.parametrize(("argv", "message"), [
    (("--tracks", "s-curve,,corner"), "--tracks"),
    (("--tracks", "s-curve,corner", "--aggregate", "median"), "error: aggregate: Input should be"),
    (("--tracks", "s-curve,corner", "--aggregate", "q1.5"), "error: q: Input should be less than 1"),
    (("--tracks", "s-curve,s-curve"), "error: tracks.1: 's-curve' is listed twice"),
    (("--tracks", "s-curve,nope"), "error: tracks.1: unknown track 'nope'"),
    (("--tracks", "s-curve,missing.csv"), "error: tracks.1: no such file missing.csv"),
])
def test_bad_ride_set_input_exits_2_naming_the_field_and_stores_nothing(capsys, tmp_path, argv, message):
    db = f"sqlite:///{tmp_path / 'rs.db'}"
    code, _, err = run(capsys, "tune", "--mca", "clrn", "--budget", "2", "--backend", "sequential",
                       "--no-progress", "--db", db, *argv)
    assert code == 2 and message in err, err
    code, out, _ = run(capsys, "studies", "list", "--json", "--db", db)
    assert code == 0 and json.loads(out) == []
