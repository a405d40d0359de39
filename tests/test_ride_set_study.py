"""A ride set is a study: one model behind the CLI and the API, per-ride results in every trial,
the export, and the single-track study unchanged (SQLite and PostgreSQL where a store is used)."""

from __future__ import annotations

import csv
import io
import json

import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from mcas.tracks import get_track, write_track_csv  # noqa: E402
from service.api import ApiSettings, create_app  # noqa: E402
from service.cli import main  # noqa: E402
from studies.config import RIDE_SET_FIELDS, Study, StudyConfigError  # noqa: E402
from studies.runner import run_study  # noqa: E402
from studies.store import Store  # noqa: E402
from tuner.cost import evaluate  # noqa: E402

TOKEN = "ride-set-study-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
RIDES = {"mca": "CLRN", "scale": 0.5, "budget": 4, "seed": 3, "batch_size": 2,
         "tracks": ["s-curve", "corner"]}
SHORT_CSV = "t[s],f_y[m/s^2]\n0,1\n"
FLAT_CSV = "t[s],f_y[m/s^2]\n0,0\n0.1,0\n0.2,0\n"


@pytest.fixture
def client(tmp_path):
    settings = ApiSettings(db_url=f"sqlite:///{tmp_path / 'api.db'}", token=TOKEN, max_budget=500)
    with TestClient(create_app(settings)) as c:
        yield c


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_api_and_the_cli_store_the_same_ride_set_study(client, capsys, tmp_path, monkeypatch):
    """The same ride set (a built-in ride and a CSV ride, quantile aggregate) from both faces: the same
    stored configuration, and the same trials with the same per-ride results."""
    monkeypatch.chdir(tmp_path)
    write_track_csv(get_track("lane-change"), tmp_path / "ride.csv")
    text = (tmp_path / "ride.csv").read_text()
    db = f"sqlite:///{tmp_path / 'cli.db'}"
    code, out, err = run(capsys, "tune", "--mca", "clrn", "--scale", "0.5", "--tracks", "s-curve,ride.csv",
                         "--aggregate", "q0.75", "--budget", "4", "--seed", "3", "--batch-size", "2",
                         "--backend", "sequential", "--no-progress", "--db", db, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["stored"] is True and d["aggregate"] == "q0.75" and [r["track"] for r in d["rides"]] == [
        "s-curve", "ride.csv"]
    r = client.post("/api/studies", headers=AUTH, json={
        **RIDES, "tracks": ["s-curve", "ride.csv"], "tracks_csv": {"ride.csv": text}, "aggregate": "quantile",
        "q": 0.75})
    assert r.status_code == 202, r.text
    api_store, cli_store = client.app.state.store, Store(db)
    api_row, cli_row = api_store.get_study(r.json()["id"]), cli_store.get_study(d["study_id"])
    assert api_row["config"] == cli_row["config"]
    assert api_row["config"]["tracks_csv"] == {"ride.csv": text}  # the CSV snapshot, stored with the study
    assert api_row["track"] == cli_row["track"] == "s-curve,ride.csv"
    assert run_study(api_store, api_row["id"]).status == "done"
    key = [(t["number"], t["cost"], t["MF"], t["rides"]) for t in api_store.trials(api_row["id"])]
    assert key == [(t["number"], t["cost"], t["MF"], t["rides"]) for t in cli_store.trials(d["study_id"])]
    best = client.get(f"/api/studies/{api_row['id']}").json()["best"]
    assert [ride["MF"] for ride in best["rides"]] == [ride["MF"] for ride in d["rides"]]


@pytest.mark.parametrize(("over", "message"), [
    ({"tracks": ["s-curve", "nope"]}, "tracks.1: unknown track 'nope'"),
    ({"tracks": ["s-curve", "s-curve"]}, "tracks.1: 's-curve' is listed twice"),
    ({"aggregate": "median"}, "body.aggregate: Input should be 'worst', 'mean' or 'quantile'"),
    ({"aggregate": "quantile"}, "q: required with aggregate 'quantile', and only with it"),
    ({"aggregate": "quantile", "q": 1.0}, "body.q: Input should be less than 1"),
    ({"feasibility": "some"}, "body.feasibility: Input should be 'every-ride' or 'mf'"),
    ({"scales": [0.4, 0.5]}, "scales: give either scale or scales"),
    ({"tracks": ["s-curve", "/etc/ride.csv"]}, "body.tracks.1: a ride name uses letters, digits"),
    ({"tracks": ["s-curve", "lab.csv"]}, "tracks.1: a CSV ride needs its text in tracks_csv"),
    ({"tracks": ["s-curve", "x.csv"], "tracks_csv": {"x.csv": SHORT_CSV}}, "tracks_csv.x.csv: "),
    ({"tracks_csv": {"y.csv": FLAT_CSV}}, "tracks_csv.y.csv: not a ride of tracks"),
    ({"tracks": [], "aggregate": "mean"}, "aggregate: applies to a ride set only: give tracks"),
    ({"track": "corner"}, "track: give either track or tracks"),
])
def test_bad_ride_set_input_is_422_naming_the_field_and_nothing_is_stored(client, over, message):
    r = client.post("/api/studies", json={**RIDES, **over}, headers=AUTH)
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith(message), r.text
    assert client.get("/api/studies").json()["total"] == 0


@pytest.mark.parametrize(("argv", "over"), [
    (["--tracks", "s-curve,nope"], {"tracks": ["s-curve", "nope"]}),
    (["--tracks", "s-curve,s-curve"], {"tracks": ["s-curve", "s-curve"]}),
    (["--tracks", "s-curve,corner", "--aggregate", "median"], {"aggregate": "median"}),
    (["--tracks", "s-curve,corner", "--aggregate", "q2"], {"aggregate": "quantile", "q": 2.0}),
])
def test_the_same_bad_ride_set_gets_the_same_field_and_message_from_cli_and_api(client, capsys, tmp_path,
                                                                               argv, over):
    db = f"sqlite:///{tmp_path / 'cli.db'}"
    code, _, err = run(capsys, "tune", "--mca", "CLRN", "--scale", "0.5", "--budget", "4", "--backend",
                       "sequential", "--no-progress", "--db", db, *argv)
    assert code == 2 and err.startswith("mcatune: error: "), err
    r = client.post("/api/studies", json={**RIDES, **over}, headers=AUTH)
    assert r.status_code == 422
    assert err.removeprefix("mcatune: error: ").strip() == r.json()["message"].removeprefix("body.")
    assert json.loads(run(capsys, "studies", "list", "--json", "--db", db)[1]) == []


def test_every_trial_of_a_ride_set_study_stores_mf_per_ride(db_url):
    """The trial's columns hold the aggregate ('worst': the largest ride cost, the lowest ride MF), its
    ``rides`` each ride's scores, which are the one cost function's on that ride; the best is the best
    aggregate."""
    store = Store(db_url)
    config = Study.submit(RIDES)
    sid = store.create_study(config.store_fields(), config.as_dict())
    assert run_study(store, sid).status == "done"
    trials = store.trials(sid)
    assert len(trials) == 4
    for t in trials:
        assert [ride["track"] for ride in t["rides"]] == ["s-curve", "corner"]
        assert t["MF"] == min(ride["MF"] for ride in t["rides"])
        assert t["cost"] == pytest.approx(max(ride["cost"] for ride in t["rides"]))
    t = trials[1]
    for problem, ride in zip(config.ride_set().problems, t["rides"], strict=True):
        ev = evaluate(problem, t["params"])
        assert (ev.MF, list(ev.G)) == (ride["MF"], ride["G"]) and ev.cost == pytest.approx(ride["cost"])
    study = store.get_study(sid)
    assert study["best_cost"] == min(t["cost"] for t in trials) and study["track"] == "s-curve,corner"
    assert store.get_artifact(sid, "best_ride")["report"]["MF"] == next(
        t for t in trials if t["number"] == study["best_number"])["rides"][0]["MF"]  # the first ride's


def test_a_single_track_study_stores_no_ride_set_fields(db_url):
    store = Store(db_url)
    single = {key: value for key, value in RIDES.items() if key != "tracks"}
    config = Study.submit(single)
    assert not set(RIDE_SET_FIELDS) & set(config.as_dict()) and config.ride_set() is None
    sid = store.create_study(config.store_fields(), config.as_dict())
    assert run_study(store, sid).status == "done"
    assert all(t["rides"] is None for t in store.trials(sid))
    assert not set(RIDE_SET_FIELDS) & set(store.get_study(sid)["config"])


def test_export_writes_the_per_ride_results(capsys, tmp_path):
    db = f"sqlite:///{tmp_path / 'x.db'}"
    store = Store(db)
    config = Study.submit({**RIDES, "tracks": ["s-curve", "corner", "slalom"], "aggregate": "mean"})
    sid = store.create_study(config.store_fields(), config.as_dict())
    assert run_study(store, sid).status == "done"
    stored = store.trials(sid)
    code, out, _ = run(capsys, "studies", "export", sid[:8], "--db", db)
    rows = list(csv.DictReader(io.StringIO(out)))
    assert code == 0 and len(rows) == 4
    for row, t in zip(rows, stored, strict=True):
        for ride in t["rides"]:
            assert int(row[f"ride.{ride['track']}.MF"]) == ride["MF"]
            assert float(row[f"ride.{ride['track']}.cost"]) == pytest.approx(ride["cost"])
            assert row[f"ride.{ride['track']}.G"] == "".join(map(str, ride["G"]))
        assert float(row["cost"]) == pytest.approx(sum(r["cost"] for r in t["rides"]) / 3)  # 'mean'
    code, out, _ = run(capsys, "studies", "export", sid[:8], "--db", db, "--format", "json")
    assert [t["rides"] for t in json.loads(out)["trials"]] == [t["rides"] for t in stored]


def test_a_database_at_0003_upgrades_and_keeps_its_trials(db_url):
    """Migration 0004 adds ``trial.rides`` to an existing store: old trials read back with none."""
    from importlib import resources

    from alembic import command
    from alembic.config import Config

    store = Store(db_url, upgrade=False)
    cfg = Config()
    cfg.set_main_option("script_location", str(resources.files("studies").joinpath("migrations")))
    with store.transaction() as conn:
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, "0003")
    with store.transaction() as conn:
        conn.exec_driver_sql(
            "INSERT INTO study (id, name, status, mca, preset, track, sampler, budget, batch_size, config, "
            "n_trials, created_at, updated_at) VALUES ('s1', '', 'done', 'CLRN', 'default', 's-curve', "
            "'mvmo', 1, 1, '{}', 1, CURRENT_TIMESTAMP, CURRENT_TIMESTAMP)")
        conn.exec_driver_sql(
            "INSERT INTO trial (study_id, number, batch, params, status, feasible, \"MF\", created_at) "
            "VALUES ('s1', 0, 0, '{}', 'ok', true, 14, CURRENT_TIMESTAMP)")
    store.upgrade()
    (t,) = store.trials("s1")
    assert t["MF"] == 14 and t["rides"] is None


def test_the_model_refuses_what_no_ride_set_can_run():
    with pytest.raises(StudyConfigError, match="^scales: the problem searches the outer scale k"):
        Study.submit({"mca": "ZyRo", "preset": "AT1", "budget": 4, "tracks": ["s-curve"],
                            "scales": [0.4]})
    several = Study.submit({**RIDES, "scale": None, "scales": [0.4, 0.6]})
    assert several.ride_set().names == ("s-curve@0.4", "corner@0.4", "s-curve@0.6", "corner@0.6")
    assert several.store_fields()["scale"] is None  # no fixed-k column of the MF table
