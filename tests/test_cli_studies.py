"""`mcatune studies list|show|export` on a stored study: JSON that parses, CSV per trial, the best ride."""

from __future__ import annotations

import csv
import io
import json

import pytest

from service.cli import main
from studies.store import Store


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """One finished 6-trial study in its own SQLite file (the CLI's --db)."""
    db = f"sqlite:///{tmp_path_factory.mktemp('studies') / 's.db'}"
    code = main(["tune", "--mca", "clrn", "--preset", "AT2", "--budget", "6", "--seed", "4",
                 "--backend", "sequential", "--no-progress", "--json", "--db", db])
    assert code == 0
    [study] = Store(db).list_studies()
    return db, study["id"]


def studies(capsys, stored, *argv):
    db, sid = stored
    argv = [sid if a == "ID" else a for a in argv]
    capsys.readouterr()
    code = main(["studies", *argv, "--db", db])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_list_and_show_json_parse_with_timestamps(capsys, stored):
    code, out, _ = studies(capsys, stored, "list", "--json")
    assert code == 0
    [row] = json.loads(out)
    assert row["mca"] == "CLRN" and row["status"] == "done" and row["n_trials"] == 6
    assert row["created_at"].startswith("20") and "T" in row["created_at"]  # ISO 8601 text
    code, out, _ = studies(capsys, stored, "show", row["id"][:8], "--json")
    assert code == 0
    shown = json.loads(out)
    assert shown["study"]["id"] == row["id"] and shown["study"]["updated_at"] >= row["created_at"]
    assert shown["best"]["cost"] == pytest.approx(row["best_cost"])


def test_export_json_and_csv_hold_every_trial(capsys, stored, tmp_path):
    code, out, _ = studies(capsys, stored, "export", "ID", "--format", "json")
    assert code == 0
    data = json.loads(out)
    assert [t["number"] for t in data["trials"]] == list(range(6))
    assert data["study"]["preset"] == "AT2" and all(isinstance(t["created_at"], str) for t in data["trials"])
    target = tmp_path / "trials.csv"
    code, out, _ = studies(capsys, stored, "export", "ID", "--out", str(target))
    assert code == 0 and out == ""
    rows = list(csv.DictReader(io.StringIO(target.read_text())))
    assert [int(r["number"]) for r in rows] == list(range(6))
    assert {"param.hp_omega_n", "cost", "MF", "k_S", "status"} <= set(rows[0])
    by_number = {t["number"]: t for t in data["trials"]}
    assert all(float(r["cost"]) == pytest.approx(by_number[int(r["number"])]["cost"]) for r in rows)


def test_export_best_ride_writes_the_rsi_csv(capsys, stored, tmp_path):
    ride = tmp_path / "best.csv"
    code, _, _ = studies(capsys, stored, "export", "ID", "--best-ride", str(ride),
                         "--out", str(tmp_path / "t.csv"))
    assert code == 0
    lines = ride.read_text().splitlines()
    assert lines[0] == ("t[s],x_E[m],y_E[m],z_E[m],phi_E[rad],theta_E[rad],psi_E[rad],"
                        "A1[deg],A2[deg],A3[deg],A4[deg],A5[deg],A6[deg]")
    times = [float(line.split(",")[0]) for line in lines[1:]]
    assert len(times) > 100 and times[1] == pytest.approx(0.012)  # the default RSI cycle
    # the axis values drive the KR 500-1 to the exported pose
    from mcas.plant.kinematics import forward_many, kr500_1, radians
    from mcas.plant.rsi_export import read_rsi_axes, read_rsi_csv

    _, pose = read_rsi_csv(ride)
    _, axes = read_rsi_axes(ride)
    P, _ = forward_many(kr500_1(), radians(axes))
    assert abs(P - pose[:, :3]).max() < 1e-6


def test_unknown_study_exits_2(capsys, stored):
    code, out, err = studies(capsys, stored, "show", "nope")
    assert code == 2 and out == "" and "unknown study 'nope'" in err


def test_cancel_of_a_finished_study_says_so(capsys, stored):
    code, out, _ = studies(capsys, stored, "cancel", "ID")
    assert code == 0 and out.strip() == f"study {stored[1]} is already done: nothing to cancel"
    code, out, _ = studies(capsys, stored, "show", "ID", "--json")
    assert json.loads(out)["study"]["status"] == "done"


@pytest.mark.parametrize(("url", "reason"), [
    ("postgresql+psycopg://mcatune:s3cret@127.0.0.1:1/x", "Connection refused"),
    ("no-such-url", "Could not parse"),
    ("sqlite:////no/such/dir/x.db", "unable to open database file"),
])
def test_unusable_database_is_one_line_naming_db_without_the_password(capsys, url, reason):
    code = main(["studies", "list", "--db", url])
    out = capsys.readouterr()
    assert code == 2 and out.out == ""
    assert out.err.startswith("mcatune: error: --db: cannot open the study database ") and reason in out.err
    assert "s3cret" not in out.err and "Traceback" not in out.err and len(out.err.splitlines()) == 1


def test_the_table_holds_one_track_and_brackets_the_thesis_only_on_its_ride(tmp_path, capsys):
    db = f"sqlite:///{tmp_path / 't.db'}"
    for track in ("s-curve", "slalom"):
        assert main(["tune", "--mca", "clrn", "--scale", "0.5", "--budget", "3", "--seed", "0", "--track",
                     track, "--backend", "sequential", "--no-progress", "--db", db]) == 0
    capsys.readouterr()
    assert main(["table", "--db", db, "--json"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert main(["table", "--db", db, "--track", "slalom", "--json"]) == 0
    slalom = json.loads(capsys.readouterr().out)
    assert default["track"] == "s-curve" and slalom["track"] == "slalom"
    ids = [t["cells"]["CLRN"]["0.50"]["study_id"] for t in (default, slalom)]
    assert ids[0] != ids[1]
    assert main(["table", "--db", db, "--track", "slalom"]) == 0
    text = capsys.readouterr().out
    assert "on slalom" in text and "thesis" not in text and "(" not in text.splitlines()[-1]


def test_a_worker_says_where_it_takes_studies_from_and_when_the_queue_is_empty(tmp_path, capsys):
    db = f"sqlite:///{tmp_path / 'w.db'}"
    Store(db)
    assert main(["worker", "--once", "--db", db]) == 0
    cap = capsys.readouterr()
    assert cap.out == ""  # stdout carries only the JSON line of each finished study
    assert "takes queued studies from " + db in cap.err and "sequential backend" in cap.err
    assert "the queue is empty; 0 studies run" in cap.err


def test_a_sweep_on_another_track_tables_its_own_cells(tmp_path, capsys):
    db = f"sqlite:///{tmp_path / 's.db'}"
    assert main(["sweep", "--mcas", "clrn", "--scales", "0.5", "--budget", "2", "--track", "slalom",
                 "--backend", "sequential", "--no-progress", "--json", "--db", db]) == 0
    table = json.loads(capsys.readouterr().out)["table"]
    assert table["track"] == "slalom" and table["cells"]["CLRN"]["0.50"]["MF"] is not None


@pytest.mark.parametrize("mcas, scales, message", [("ZyRo,zyro", "0.4", "mcas.1: 'zyro' is listed twice"),
                                                    ("ZyRo", "0.4,0.4", "scales.1: 0.4 is listed twice")])
def test_a_sweep_refuses_an_mca_or_scale_listed_twice_like_the_api(tmp_path, capsys, mcas, scales, message):
    db = tmp_path / "s.db"
    assert main(["sweep", "--mcas", mcas, "--scales", scales, "--budget", "2", "--db", f"sqlite:///{db}"]) \
        == 2
    assert capsys.readouterr().err.strip() == f"mcatune: error: {message}"
    assert not db.exists()  # refused before any study is stored


def test_a_ride_set_sweep_and_tune_scales_from_the_cli(tmp_path, capsys):
    db = f"sqlite:///{tmp_path / 'r.db'}"
    run = ["--backend", "sequential", "--no-progress", "--json", "--db", db]
    assert main(["sweep", "--mcas", "clrn", "--scales", "0.5", "--budget", "2", "--tracks", "s-curve,corner",
                 "--aggregate", "mean", *run]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["table"]["track"] == "s-curve,corner" and out["table"]["ride_set"]
    assert out["table"]["cells"]["CLRN"]["0.50"]["MF"] is not None
    assert main(["table", "--db", db]) == 0   # the s-curve table points at the ride set's
    assert "mcatune table --track s-curve,corner" in capsys.readouterr().out
    assert main(["tune", "--mca", "clrn", "--budget", "2", "--tracks", "s-curve,corner", "--scales",
                 "0.4,0.6", *run]) == 0
    tuned = json.loads(capsys.readouterr().out)
    assert tuned["scales"] == [0.4, 0.6]
    assert [r["track"] for r in tuned["rides"]] == ["s-curve@0.4", "corner@0.4", "s-curve@0.6", "corner@0.6"]
    for argv, message in ((["--scales", "0.4,0.6"], "scales: applies to a ride set only"),
                          (["--tracks", "s-curve,corner", "--scales", "0.4,big"], "--scales: expected")):
        assert main(["tune", "--mca", "clrn", "--budget", "2", *argv, "--db", db]) == 2
        assert message in capsys.readouterr().err
