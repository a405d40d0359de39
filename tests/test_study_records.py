"""A stored study is a versioned record: each earlier shape of the stored config (as the versions of
``studies/config.py`` wrote it) is migrated explicitly, listed, shown on the dashboard and resumed
without a 422; reading never validates again, so a rule tightened after storing leaves the stored
study alone while a new one is refused."""

from __future__ import annotations

import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

import studies.config as study_config  # noqa: E402
from mcas.errors import FieldError  # noqa: E402
from service.api import ApiSettings, create_app  # noqa: E402
from studies.config import SCHEMA_VERSION, Study, migrate  # noqa: E402
from studies.runner import run_study  # noqa: E402

TOKEN = "study-records-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
CSV = "t[s],f_y[m/s^2]\n" + "".join(f"{i * 0.0125:.4f},{0.5 if 20 < i < 60 else 0.0}\n" for i in range(120))

FIRST = {"mca": "zyro", "budget": 3, "preset": "AT2", "scale": None, "track": "s-curve", "plant": None,
         "sampler": "mvmo", "seed": 1, "batch_size": 1, "weights": {}, "space": {}, "name": "first",
         "sweep_id": None}
"""The first stored shape (the dataclass study config of 2026-12-13: its ``as_dict`` of every field)."""
PAST_SHAPES = {
    "first (d02fffd)": FIRST,
    "start_from_preset (9eb7705)": {**FIRST, "start_from_preset": True},
    "sampler_options (f29e970)": {**FIRST, "start_from_preset": True, "sampler_options": {"archive_size": 4}},
    "track_csv (a43cca1)": {**FIRST, "start_from_preset": True, "sampler_options": {},
                            "track": "/gone/lab-ride.csv", "track_csv": CSV},
    "plant_yaml (a501a76)": {**FIRST, "start_from_preset": True, "sampler_options": {}, "track_csv": None,
                             "plant_yaml": None},
    "params (52ee5e2)": {**FIRST, "start_from_preset": True, "sampler_options": {}, "track_csv": None,
                         "plant_yaml": None, "params": {"gamma": 30.0}, "mca": "ZyRo",
                         "space": {"q1": {"low": 10.0, "high": 500.0}}},
    "pydantic, batch size null (2727622)": {**FIRST, "mca": "ZyRo", "start_from_preset": True,
                                            "sampler_options": {}, "track_csv": None, "plant_yaml": None,
                                            "params": {}, "batch_size": None,
                                            "space": {"q1": {"low": 10.0, "high": 500.0, "log": False}}},
    "ride set (8c8a0c7)": {**FIRST, "mca": "ZyRo", "start_from_preset": True, "sampler_options": {},
                           "track_csv": None, "plant_yaml": None, "params": {}, "track": "s-curve",
                           "tracks": ["s-curve", "corner"], "tracks_csv": {}, "aggregate": "worst",
                           "q": None, "feasibility": "every-ride", "scales": []},
    "looser rules than today's": {**FIRST, "start_from_preset": True, "name": "n" * 250},
}
DASHBOARD_GETS = ("track", "convergence", "panels", "parameters", "best/params.yaml")


@pytest.fixture
def app(tmp_path):
    return create_app(ApiSettings(db_url=f"sqlite:///{tmp_path / 'api.db'}", token=TOKEN))


def _store_as_it_was(store, config):
    """Insert a record exactly as an older mcatune stored it (no validation, no migration)."""
    return store.create_study(Study.stored(config).store_fields(), config)


def _readable_and_resumable(client, store, sid):
    assert sid in {s["id"] for s in client.get("/api/studies").json()["studies"]}
    shown = client.get(f"/api/studies/{sid}")
    assert shown.status_code == 200, shown.text
    assert client.get(f"/api/dashboard/studies/{sid}/track").status_code == 200
    assert run_study(store, sid).status == "done"
    for path in DASHBOARD_GETS:
        r = client.get(f"/api/dashboard/studies/{sid}/{path}")
        assert r.status_code == 200, (path, r.text)
    return shown.json()


@pytest.mark.parametrize("shape", list(PAST_SHAPES))
def test_a_record_of_each_past_shape_lists_shows_and_resumes(app, shape):
    with TestClient(app) as client:
        store = app.state.store
        sid = _store_as_it_was(store, PAST_SHAPES[shape])
        _readable_and_resumable(client, store, sid)


def test_migration_is_explicit_and_keeps_what_the_record_meant():
    first = migrate(FIRST)
    assert first["schema_version"] == SCHEMA_VERSION == 1
    assert first["start_from_preset"] is False  # the first studies started from a random point
    later = migrate(PAST_SHAPES["start_from_preset (9eb7705)"])
    assert later["start_from_preset"] is True and later["sampler_options"] == {} and later["tracks"] == []
    today = Study.submit({"mca": "ZyRo", "preset": "AT2", "budget": 3}).as_dict()
    assert {name: migrate(today)[name] for name in today} == today  # today's record: unchanged
    with pytest.raises(FieldError, match="schema_version: a record of version 7"):
        migrate({**FIRST, "schema_version": 7})


def test_a_new_record_carries_its_version_and_reads_back_as_stored():
    study = Study.submit({"mca": "zyro", "preset": "AT2", "budget": 3, "track": "corner"})
    record = study.as_dict()
    assert record["schema_version"] == SCHEMA_VERSION and record["mca"] == "ZyRo"
    assert Study.stored(record).as_dict() == record


def test_a_rule_tightened_after_storing_leaves_the_stored_study_alone(app, monkeypatch):
    body = {"mca": "ZyRo", "preset": "AT2", "budget": 3, "seed": 2, "sampler_options": {"archive_size": 5}}
    with TestClient(app) as client:
        r = client.post("/api/studies", json=body, headers=AUTH)
        assert r.status_code == 202, r.text
        sid = r.json()["id"]
        monkeypatch.setattr(study_config, "MAX_COUNT_SETTING", 4)  # today's rule: archive_size <= 4
        again = client.post("/api/studies", json=body, headers=AUTH)
        assert again.status_code == 422
        assert again.json()["message"] == "sampler_options.archive_size: at most 4, got 5"
        shown = _readable_and_resumable(client, app.state.store, sid)
        assert shown["config"]["sampler_options"] == {"archive_size": 5}
