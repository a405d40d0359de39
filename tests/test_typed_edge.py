"""The typed edge: one study model behind the CLI and the API (same field, same message), strict
types, NUL-free text, a refused weak token, dependency overrides, one replay of a trial."""

from __future__ import annotations

import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from service.api import ApiSettings, SettingsError, create_app  # noqa: E402
from service.api.deps import get_store  # noqa: E402
from service.cli import main  # noqa: E402
from studies.config import Study, StudyConfigError  # noqa: E402
from studies.store import Store  # noqa: E402

TOKEN = "typed-edge-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
BASE = {"mca": "ZyRo", "preset": "AT2", "budget": 3}
BASE_ARGV = ["tune", "--mca", "ZyRo", "--preset", "AT2", "--budget", "3", "--backend", "sequential",
             "--no-progress"]


@pytest.fixture
def client(tmp_path):
    settings = ApiSettings(db_url=f"sqlite:///{tmp_path / 'api.db'}", token=TOKEN, max_budget=500)
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.mark.parametrize(("argv", "over"), [
    (["--budget", "0"], {"budget": 0}),
    (["--scale", "2.0"], {"scale": 2.0}),
    (["--seed", "-1"], {"seed": -1}),
    (["--batch-size", "0"], {"batch_size": 0}),
    (["--preset", "AT9"], {"preset": "AT9"}),
    (["--preset", "AT1", "--scale", "0.5"], {"preset": "AT1", "scale": 0.5}),
    (["--sampler-option", "bogus=1"], {"sampler_options": {"bogus": 1}}),
    (["--sampler", "de", "--sampler-option", "strategy=best9bin"],
     {"sampler": "de", "sampler_options": {"strategy": "best9bin"}}),
    (["--param", "gamma=-1"], {"params": {"gamma": -1}}),
    (["--param", "nope=1"], {"params": {"nope": 1}}),
    (["--param", 'q1="1"'], {"params": {"q1": "1"}}),
    (["--param", "gamma=true"], {"params": {"gamma": True}}),
    (["--param", "q1=1", "--param", "q2=1", "--param", "r1=1", "--param", "r2=1", "--param", "c=1",
      "--param", "gamma=1"], {"params": {"q1": 1, "q2": 1, "r1": 1, "r2": 1, "c": 1, "gamma": 1}}),
])
def test_the_same_bad_study_gets_the_same_field_and_message_from_cli_and_api(client, capsys, tmp_path,
                                                                           argv, over):
    code = main([*BASE_ARGV, *argv, "--db", f"sqlite:///{tmp_path / 'cli.db'}"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("mcatune: error: "), err
    cli = err.removeprefix("mcatune: error: ").strip()
    r = client.post("/api/studies", json={**BASE, **over}, headers=AUTH)
    assert r.status_code == 422, r.text
    api = r.json()["message"].removeprefix("body.")  # FastAPI's own location prefix of a body field
    assert cli == api
    with pytest.raises(StudyConfigError) as exc:  # and the model itself says the same, as data
        Study.submit({**BASE, **over})
    assert f"{exc.value.field}: {exc.value.message}" == cli


@pytest.mark.parametrize(("over", "field"), [
    ({"budget": True}, "body.budget"), ({"budget": "5"}, "body.budget"), ({"budget": 5.0}, "body.budget"),
    ({"scale": "0.4"}, "body.scale"), ({"scale": True}, "body.scale"),
    ({"params": {"q1": "1"}}, "body.params.q1"), ({"seed": "1"}, "body.seed"),
    ({"workers": True}, "body.workers"), ({"weights": {"P": "1"}}, "body.weights.P"),
])
def test_loosely_typed_values_are_422_naming_the_field(client, over, field):
    r = client.post("/api/studies", json={**BASE, **over}, headers=AUTH)
    assert r.status_code == 422, r.text
    union = field == "body.params.q1"  # a number or true/false: one line naming both
    expected = f"{field}: expected a number or true/false, got '1'" if union else \
        f"{field}: Input should be a valid"
    assert r.json()["message"].startswith(expected), r.text
    assert client.get("/api/studies").json()["total"] == 0


def test_nul_characters_in_text_are_422_naming_the_field(client):
    r = client.post("/api/studies", json={**BASE, "name": "a\x00b"}, headers=AUTH)
    assert r.status_code == 422 and r.json()["message"] == "body.name: must not contain NUL characters"
    for body, field in (({"rater": "a\x00", "score": 2.0, "ride": "x"}, "body.rater"),
                        ({"rater": "a", "score": 2.0, "ride": "x\x00"}, "body.ride"),
                        ({"rater": "a", "score": 2.0, "ride": "x", "comment": "\x00"}, "body.comment"),
                        ({"rater": "a", "score": 2.0, "study_id": "\x00"}, "body.study_id")):
        r = client.post("/api/ratings", json=body, headers=AUTH)
        assert r.status_code == 422 and r.json()["message"] == f"{field}: must not contain NUL characters"
    for path, field in (("/api/studies/a%00b", "path.study_id"),
                        ("/api/studies/a%00b/trials", "path.study_id"),
                        ("/api/studies?sweep_id=a%00", "query.sweep_id"),
                        ("/api/ratings?ride=a%00", "query.ride"),
                        ("/api/dashboard/studies/a%00/convergence", "path.study_id")):
        r = client.get(path)
        assert r.status_code == 422, path
        assert r.json()["message"] == f"{field}: must not contain NUL characters", path
    assert client.get("/api/studies").json()["total"] == 0


@pytest.mark.parametrize("token", ["", " " * 20, "a" * 40, "0123012301230123", "abcdefgh ijklmnopq",
                                   "short-Token1"])
def test_a_blank_or_predictable_token_is_refused_at_start(token):
    with pytest.raises(SettingsError, match=r"^token: "):
        ApiSettings.from_env({"MCATUNE_TOKEN": token})
    with pytest.raises(SettingsError, match=r"^token: "):
        ApiSettings(token=token)
    assert ApiSettings.from_env({"MCATUNE_TOKEN": TOKEN}).token == TOKEN


def test_the_store_is_a_dependency_tests_can_override(client, tmp_path):
    other = Store(f"sqlite:///{tmp_path / 'other.db'}")
    sid = other.create_study(Study.submit(BASE).store_fields(), Study.submit(BASE).as_dict())
    assert client.get("/api/studies").json()["total"] == 0
    client.app.dependency_overrides[get_store] = lambda: other
    try:
        assert [s["id"] for s in client.get("/api/studies").json()["studies"]] == [sid]
        assert client.get(f"/api/studies/{sid}").json()["config"]["mca"] == "ZyRo"
    finally:
        client.app.dependency_overrides.clear()


def test_trials_and_best_ride_come_through_their_response_models(client):
    from studies.replay import replay
    from studies.runner import run_study
    from studies.trials import StoredTrial

    sid = client.post("/api/studies", json={**BASE, "budget": 4, "seed": 1}, headers=AUTH).json()["id"]
    assert run_study(client.app.state.store, sid).status == "done"
    spec = client.get("/openapi.json").json()["components"]["schemas"]
    assert spec["TrialsPage"]["properties"]["trials"]["items"] == {"$ref": "#/components/schemas/StoredTrial"}
    assert "BestRide" in spec
    trials = client.get(f"/api/studies/{sid}/trials").json()["trials"]
    assert all(set(t) == set(StoredTrial.model_fields) for t in trials)
    ride = client.get(f"/api/studies/{sid}/best/timeseries").json()
    study = Study.submit(client.get(f"/api/studies/{sid}").json()["config"])
    again = replay(study, ride["params"])  # the one replay: the stored ride is the one it gives
    assert again.report.MF == ride["report"]["MF"] and again.series()["S_y"] == ride["series"]["S_y"]


def test_resume_of_a_study_a_live_worker_runs_is_refused_like_the_api(capsys, tmp_path):
    import os
    import socket

    url = f"sqlite:///{tmp_path / 's.db'}"
    store = Store(url)
    study = Study.submit(BASE)
    for owner in ("elsewhere:1", f"{socket.gethostname()}:{os.getpid()}"):  # another host; a live process
        sid = store.create_study(study.store_fields(), study.as_dict())
        assert store.lease_job(owner, 120, study_id=sid) == sid
        code = main(["studies", "resume", sid, "--backend", "sequential", "--no-progress", "--db", url])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith(f"mcatune: error: study_id: study {sid!r} is running"), err
        assert store.get_study(sid)["job"]["lease_owner"] == owner  # the lease was left alone


@pytest.mark.parametrize("bad,listed", [
    ({"params": {"nope": 1}}, "known: c, gamma, q1, q2, r1, r2"),
    ({"weights": {"P2": 1}}, "valid: P, fsh, omega, omega_dot, sc, tr, Wo, MF"),
    ({"sampler_options": {"nope": 1}}, "valid: "),
])
def test_choices_are_listed_as_words_not_as_a_python_list(bad, listed):
    """An error lists the valid names as ``a, b, c`` (it printed ``['a', 'b']``)."""
    with pytest.raises(StudyConfigError) as err:
        Study.submit({"mca": "zyro", "preset": "AT2", "budget": 4, **bad})
    assert listed in str(err.value) and "['" not in str(err.value) and "('" not in str(err.value)


def test_an_unknown_preset_lists_the_presets_as_words(capsys):
    assert main(["simulate", "--mca", "zyro", "--preset", "nope"]) == 2
    err = capsys.readouterr().err
    assert "known: default, " in err and "['" not in err


def test_a_tuning_preset_given_as_a_parameter_preset_says_where_it_belongs(client, capsys):
    code = main(["simulate", "--mca", "zyro", "--preset", "AT1"])
    err = capsys.readouterr().err
    assert code == 2 and "preset: 'AT1' is a tuning preset of ZyRo (mcatune tune --preset AT1)" in err
    assert "parameter presets: default" in err
    r = client.post("/api/simulate", json={"mca": "ZyRo", "preset": "AT1"}, headers=AUTH)
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "preset"]
    assert "tuning preset" in r.json()["message"]
