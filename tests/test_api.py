"""Contract tests of the REST API in-process (FastAPI TestClient): each endpoint, bad input, security."""

from __future__ import annotations

import math
import os
import stat

import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from service.api import ApiSettings, SettingsError, create_app  # noqa: E402
from service.api.security import TokenFileError, ensure_token_file  # noqa: E402
from studies.store import Store  # noqa: E402

TOKEN = "contract-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
CSV = "t[s],f_y[m/s^2],omega_x[rad/s]\n" + "".join(f"{i * 0.0125:.4f},{math.sin(i / 40):.6f},0\n"
                                                    for i in range(800))


@pytest.fixture
def settings(tmp_path):
    return ApiSettings(db_url=f"sqlite:///{tmp_path / 'api.db'}", token=TOKEN, max_budget=500,
                       sse_poll_s=0.05, sse_max_duration_s=0.3, max_csv_bytes=64 << 10,
                       max_body_bytes=128 << 10)


@pytest.fixture
def client(settings):
    with TestClient(create_app(settings)) as c:
        yield c


def study(client, **over):
    body = {"mca": "ZyRo", "preset": "AT2", "budget": 20, "seed": 1, **over}
    return client.post("/api/studies", json=body, headers=AUTH)


# -- catalogue ----------------------------------------------------------------------------------
def test_health_lists_the_limits_in_force(client):
    h = client.get("/api/health").json()
    assert h["status"] == "ok" and h["database"] == "ok"
    assert any("500 evaluations" in a for a in h["assumptions"])


def test_mcas_have_schemas_presets_and_tuning_presets(client):
    mcas = {m["name"]: m for m in client.get("/api/mcas").json()}
    assert len(mcas) == 12 and "exMPCFK" in mcas
    zyro = mcas["ZyRo"]
    gamma = next(p for p in zyro["params"] if p["name"] == "gamma")
    assert gamma["default"] == 20.0 and gamma["unit"] == "1/s" and gamma["bounds"] == [0.01, 100.0]
    assert gamma["limits"] == [0.0, 1e5]  # open upper end: 10^3 x the upper tuning bound (LIMIT_DECADES)
    assert {"default", "thesis"} <= set(zyro["presets"]) and "AT1" in zyro["tuning_presets"]


def test_tracks(client):
    tracks = {t["name"]: t for t in client.get("/api/tracks").json()}
    assert tracks["s-curve"]["n_samples"] == 3571 and tracks["s-curve"]["Ts"] == 0.0125
    assert tracks["s-curve"]["duration_s"] == pytest.approx(3570 * 0.0125)


def test_openapi_and_docs_without_cdn(client):
    spec = client.get("/openapi.json").json()
    assert "/api/studies/{study_id}/events" in spec["paths"]
    assert spec["components"]["schemas"]["StudyRequest"]["properties"]["budget"]["maximum"] == 500
    docs = client.get("/docs").text
    if "/docs/static/" in docs:  # swagger-ui-py installed: local assets only
        assert "cdn" not in docs.lower()
        assert client.get("/docs/static/swagger-ui-bundle.js").status_code == 200


# -- simulate -------------------------------------------------------------------------------------
def test_simulate_matches_the_cli_keys(client):
    r = client.post("/api/simulate", json={"mca": "zyro", "scale": 0.4}, headers=AUTH)
    assert r.status_code == 200, r.text
    out = r.json()
    for key in ("mca", "scale", "MF", "level", "G", "bits", "k_S", "k_a", "e_f_sh", "penalties", "runtime_s",
                "assumptions", "performance_indicator", "good_criterion"):
        assert key in out
    assert out["mca"] == "ZyRo" and len(out["G"]) == 4 and "series" not in out
    robot = out["robot"]   # the KRSS check, axes in degrees
    assert robot["feasible"] is True and out["drivable"] is True and out["feasible"] is True
    assert set(robot["axes"]) == {f"A{i}" for i in range(1, 7)}
    assert robot["axes"]["A1"]["range_deg"] == [-185.0, 185.0] and robot["first_violation"] is None


def test_the_api_and_the_cli_show_a_study_without_its_idempotency_key(client, settings, capsys):
    import json

    from service.cli import main

    key = "lab-pc-secret-retry-key-0001"
    sid = client.post("/api/studies", json={"mca": "ZyRo", "preset": "AT2", "budget": 20},
                      headers={**AUTH, "Idempotency-Key": key}).json()["id"]
    faces = [client.get("/api/studies").json()["studies"][0], client.get(f"/api/studies/{sid}").json()]
    for argv in (["list", "--json"], ["show", sid, "--json"]):
        capsys.readouterr()
        assert main(["studies", *argv, "--db", settings.db_url]) == 0
        out = json.loads(capsys.readouterr().out)
        faces.append(out[0] if argv[0] == "list" else out["study"])
    for face in faces:
        assert face["id"] == sid and not [k for k in face if k.startswith("idempotency")], sorted(face)
        assert key not in json.dumps(face)


def test_simulate_uploaded_csv_with_series(client):
    r = client.post("/api/simulate", json={"mca": "CLG", "track_csv": CSV, "series": True}, headers=AUTH)
    assert r.status_code == 200, r.text
    series = r.json()["series"]
    assert len(series["t"]) == 800 and series["f_Vy"][40] == pytest.approx(0.4 * math.sin(1.0), abs=1e-6)
    assert len(series["axes_deg"]) == 800 and len(series["axes_deg"][0]) == 6


def test_simulate_params_override_and_bad_params(client):
    ok = client.post("/api/simulate", json={"mca": "ZyRo", "params": {"gamma": 5.0}}, headers=AUTH)
    assert ok.status_code == 200 and ok.json()["params"]["gamma"] == 5.0
    neg = client.post("/api/simulate", json={"mca": "ZyRo", "params": {"gamma": -1}}, headers=AUTH)
    assert neg.status_code == 422 and neg.json()["message"].startswith("params.gamma:")
    unknown = client.post("/api/simulate", json={"mca": "ZyRo", "params": {"nope": 1}}, headers=AUTH)
    assert unknown.status_code == 422 and "nope" in unknown.json()["message"]


@pytest.mark.parametrize("body, field", [
    ({"mca": "NoSuch"}, "mca"),
    ({"mca": "ZyRo", "scale": 0}, "body.scale"),
    ({"mca": "ZyRo", "scale": 2.0}, "body.scale"),
    ({"mca": "ZyRo", "preset": "nope"}, "preset"),
    ({"mca": "ZyRo", "preset": "thesis", "params": {"gamma": 1}}, "params"),
    ({"mca": "ZyRo", "track": "/etc/passwd.csv"}, "body.track"),
    ({"mca": "ZyRo", "track": "s-curve", "track_csv": CSV}, "track_csv"),
    ({"mca": "ZyRo", "track_csv": "/etc/hosts.csv"}, "track_csv"),  # never read as a path
    ({"mca": "ZyRo", "track_csv": "t[s],f_y[m/s^2]\n0,0\n0.0125,oops\n"}, "track_csv"),
    ({"mca": "ZyRo", "criteria": "nope"}, "criteria"),
    ({"mca": "ZyRo", "colour": "red"}, "body.colour"),
])
def test_simulate_bad_input_is_422_naming_the_field(client, body, field):
    r = client.post("/api/simulate", json=body, headers=AUTH)
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith(f"{field}:") or r.json()["message"].startswith(f"{field}.")


def test_csv_error_names_row_and_column(client):
    r = client.post("/api/simulate", json={"mca": "ZyRo", "track_csv": "t[s],f_y[m/s^2]\n0,0\n0.0125,oops\n"},
                    headers=AUTH)
    assert "data row 2" in r.json()["message"] and "'f_y'" in r.json()["message"]


@pytest.mark.parametrize("path, prefix", [("/api/simulate", b'{"mca": "ZyRo", '),
                                          ("/api/studies", b'{"mca": "ZyRo", "budget": 5, ')])
def test_nan_and_infinity_are_rejected(client, path, prefix):
    for literal in (b"NaN", b"Infinity", b"-Infinity", b"1e999"):
        r = client.post(path, content=prefix + b'"scale": ' + literal + b"}",
                        headers={**AUTH, "content-type": "application/json"})
        assert r.status_code == 422 and r.json()["message"].startswith("body.scale:"), literal
    r = client.post("/api/simulate", content=b'{"mca": "ZyRo", "params": {"gamma": NaN}}',
                    headers={**AUTH, "content-type": "application/json"})
    assert r.status_code == 422 and r.json()["message"].startswith("body.params.gamma")


def test_oversize_csv_and_body_are_413(client, settings):
    big_csv = CSV * 6
    assert settings.max_csv_bytes < len(big_csv) < settings.max_body_bytes
    r = client.post("/api/simulate", json={"mca": "ZyRo", "track_csv": big_csv}, headers=AUTH)
    assert r.status_code == 413 and r.json()["message"].startswith("track_csv:")
    huge = b'{"mca": "ZyRo", "track_csv": "' + b"1" * settings.max_body_bytes + b'"}'
    assert client.post("/api/simulate", content=huge,
                       headers={**AUTH, "content-type": "application/json"}).status_code == 413

    def chunks():  # no Content-Length: the limit is counted on the stream
        yield b'{"mca": "ZyRo", "track_csv": "'
        for _ in range(40):
            yield b"1" * 8192
        yield b'"}'
    r = client.post("/api/simulate", content=chunks(), headers={**AUTH, "content-type": "application/json"})
    assert r.status_code == 413


def test_undecodable_body_is_400_naming_the_body(client):
    r = client.post("/api/studies", content=b"\xff\xfe{",
                    headers={**AUTH, "content-type": "application/json"})
    assert r.status_code in (400, 422) and r.json()["message"].startswith("body")


# -- security -------------------------------------------------------------------------------------
@pytest.mark.parametrize("path", ["/api/studies", "/api/sweeps", "/api/simulate",
                                  "/api/studies/x/cancel", "/api/studies/x/resume"])
def test_every_write_needs_the_token(client, path):
    assert client.post(path, json={}).status_code == 401
    r = client.post(path, json={}, headers={"Authorization": "Bearer not-the-token-at-all"})
    assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
    assert client.post(path, json={}, headers={"Authorization": f"Basic {TOKEN}"}).status_code == 401


def test_no_cors_unless_configured(settings):
    with TestClient(create_app(settings)) as c:
        r = c.get("/api/health", headers={"Origin": "http://evil.example"})
        assert "access-control-allow-origin" not in r.headers
    with TestClient(create_app(settings.model_copy(update={"cors_origins": ("http://lab.local",)}))) as c:
        r = c.get("/api/health", headers={"Origin": "http://lab.local"})
        assert r.headers["access-control-allow-origin"] == "http://lab.local"


def test_token_file_created_0600_then_reused(tmp_path):
    path = tmp_path / "cfg" / "token"
    token, created = ensure_token_file(path)
    assert created and len(token) >= 40 and stat.S_IMODE(path.stat().st_mode) == 0o600
    again, created2 = ensure_token_file(path)
    assert again == token and not created2
    os.chmod(path, 0o644)
    with pytest.raises(TokenFileError, match="chmod 600"):
        ensure_token_file(path)


def test_app_refuses_to_start_without_a_token(tmp_path):
    with pytest.raises(SettingsError, match="token"):
        create_app(ApiSettings(db_url=f"sqlite:///{tmp_path / 'x.db'}"))
    with pytest.raises(SettingsError, match="token"):
        ApiSettings(token="short")


@pytest.mark.parametrize("env, field", [({"MCATUNE_API_MAX_BUDGET": "lots"}, "MCATUNE_API_MAX_BUDGET"),
                                        ({"MCATUNE_API_MAX_BUDGET": "0"}, "max_budget"),
                                        ({"MCATUNE_API_SSE_POLL_S": "inf"}, "sse_poll_s")])
def test_settings_from_env_name_the_field(env, field):
    with pytest.raises(SettingsError, match=field):
        ApiSettings.from_env(env)


def test_settings_from_env_reads_the_variables():
    s = ApiSettings.from_env({"MCATUNE_TOKEN": TOKEN, "MCATUNE_API_MAX_BUDGET": "77",
                              "MCATUNE_CORS_ORIGINS": "http://a, http://b", "MCATUNE_DB": "sqlite:///x.db"})
    assert (s.token, s.max_budget, s.cors_origins, s.db_url) == (TOKEN, 77, ("http://a", "http://b"),
                                                                  "sqlite:///x.db")


# -- studies ----------------------------------------------------------------------------------------
def test_submit_is_202_queued_and_runs_nothing(client):
    r = study(client, workers=4)
    assert r.status_code == 202 and r.json()["status"] == "queued"
    s = client.get(f"/api/studies/{r.json()['id']}").json()
    assert s["status"] == "queued" and s["n_trials"] == 0 and s["batch_size"] == 4 and s["best"] is None
    assert s["config"]["preset"] == "AT2" and s["job"]["state"] == "queued"


def test_submit_without_batch_size_leaves_it_to_the_worker(client):
    r = study(client)
    s = client.get(f"/api/studies/{r.json()['id']}").json()
    assert s["batch_size"] is None and s["config"]["batch_size"] is None
    rows = client.get("/api/studies").json()["studies"]
    assert [x["batch_size"] for x in rows if x["id"] == r.json()["id"]] == [None]


def test_submit_with_sampler_options_stores_them(client):
    options = {"local_search_prob": 0.05, "local_search_evals": 200}
    r = study(client, sampler="mvmo-sh", sampler_options=options)
    assert r.status_code == 202, r.text
    s = client.get(f"/api/studies/{r.json()['id']}").json()
    assert s["config"]["sampler_options"] == {"local_search_prob": 0.05, "local_search_evals": 200}


@pytest.mark.parametrize("over, field", [
    ({"mca": "Nope"}, "mca:"),
    ({"budget": 0}, "body.budget:"),
    ({"budget": 501}, "body.budget:"),  # the server's max_budget
    ({"budget": 2.5}, "body.budget:"),
    ({"workers": 65}, "body.workers:"),
    ({"batch_size": 257}, "body.batch_size:"),
    ({"sampler": "sgd"}, "body.sampler:"),
    ({"seed": -1}, "body.seed:"),
    ({"preset": "AT9"}, "preset:"),
    ({"preset": "AT1", "scale": 0.5}, "scale:"),  # AT1 tunes k
    ({"scale": "half"}, "body.scale:"),
    ({"weights": {"P": -1}}, "body.weights.P:"),
    ({"weights": {"bogus": 1}}, "weights.bogus:"),
    ({"space": {"gamma": {"low": 5, "high": 1}}}, "space.gamma:"),
    ({"space": {"nope": {"low": 0, "high": 1}}}, "space.nope:"),
    ({"space": {"gamma": {"low": 0, "high": 1, "extra": 1}}}, "body.space.gamma.extra:"),
    ({"track": "../../etc/passwd.csv"}, "body.track:"),
    ({"plant": "/etc/robot.yaml"}, "body.plant:"),
    ({"sampler_options": {"bogus": 1}}, "sampler_options.bogus:"),
    ({"sampler": "mvmo-sh", "sampler_options": {"local_search_prob": 2}},
     "sampler_options.local_search_prob: must be in [0, 1], got 2"),
    ({"sampler_options": {"fs_fin": {"deep": 1}}}, "body.sampler_options.fs_fin"),
    ({"sampler_options": {"fs_fin": "Infinity"}}, "sampler_options"),
    ({"sampler_options": [1]}, "body.sampler_options:"),
    ({"sampler_options": {"fs_fin": 10**400}}, "sampler_options.fs_fin: must be finite"),
])
def test_study_bad_input_is_422_naming_the_field(client, over, field):
    before = len(client.get("/api/studies").json()["studies"])
    r = client.post("/api/studies", json={"mca": "ZyRo", "preset": "AT2", "budget": 20, **over}, headers=AUTH)
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith(field), r.json()["message"]
    assert len(client.get("/api/studies").json()["studies"]) == before


def test_list_filters_and_pages(client):
    ids = [study(client, seed=i).json()["id"] for i in range(5)]
    page = client.get("/api/studies", params={"offset": 1, "limit": 2}).json()
    assert page["total"] == 5 and [s["id"] for s in page["studies"]] == ids[1:3]
    client.post(f"/api/studies/{ids[0]}/cancel", headers=AUTH)
    assert [s["id"] for s in client.get("/api/studies", params={"status": "cancelled"}).json()["studies"]] \
        == ids[:1]
    assert client.get("/api/studies", params={"limit": 0}).status_code == 422
    assert client.get("/api/studies", params={"status": "sleeping"}).status_code == 422


def test_unknown_study_is_404_everywhere(client):
    for path in ("", "/trials", "/best/timeseries", "/events"):
        r = client.get(f"/api/studies/nope{path}")
        assert r.status_code == 404 and r.json()["message"].startswith("study_id:")
    assert client.post("/api/studies/nope/cancel", headers=AUTH).status_code == 404


def _run_here(client, sid: str) -> None:
    """Run a queued study in this process (what a worker does) on the app's store."""
    from studies.runner import run_study

    assert run_study(client.app.state.store, sid).status == "done"


def test_trials_best_and_timeseries_after_a_run(client):
    sid = study(client, budget=6).json()["id"]
    assert client.get(f"/api/studies/{sid}/best/timeseries").status_code == 404  # not yet
    _run_here(client, sid)
    s = client.get(f"/api/studies/{sid}").json()
    assert s["status"] == "done" and s["n_trials"] == 6 and s["progress"] == 1.0
    page = client.get(f"/api/studies/{sid}/trials", params={"offset": 2, "limit": 3}).json()
    assert page["total"] == 6 and [t["number"] for t in page["trials"]] == [2, 3, 4]
    best = s["best"]
    trials = client.get(f"/api/studies/{sid}/trials").json()["trials"]
    assert best["params"] == trials[best["number"]]["params"]
    ride = client.get(f"/api/studies/{sid}/best/timeseries").json()
    assert ride["params"] == best["params"] and len(ride["series"]["t"]) == 3571


def test_events_stream_progress_and_final_event(client):
    sid = study(client, budget=4).json()["id"]
    queued = client.get(f"/api/studies/{sid}/events").text  # a queued study: progress, then timeout
    assert "event: progress" in queued and queued.rstrip().split("\n\n")[-1].startswith("event: timeout")
    _run_here(client, sid)
    done = client.get(f"/api/studies/{sid}/events").text
    blocks = done.strip().split("\n\n")
    assert blocks[-1].startswith("id: 4\nevent: done") and '"n_trials":4' in blocks[-1]


def test_cancel_queued_then_idempotent(client):
    sid = study(client).json()["id"]
    r = client.post(f"/api/studies/{sid}/cancel", headers=AUTH).json()
    assert r == {"id": sid, "status": "cancelled", "cancel_requested": True}
    assert client.post(f"/api/studies/{sid}/cancel", headers=AUTH).json()["status"] == "cancelled"
    assert "event: cancelled" in client.get(f"/api/studies/{sid}/events").text


def test_resume_a_cancelled_study_continues_it_exactly(client):
    store = client.app.state.store
    ref = study(client, budget=8, batch_size=2).json()["id"]
    _run_here(client, ref)
    sid = study(client, budget=8, batch_size=2).json()["id"]
    assert client.post(f"/api/studies/{sid}/resume", headers=AUTH).status_code == 409  # queued: in hand
    from studies.runner import run_study

    def stop_half_way(p):
        if p.done >= 4:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        run_study(store, sid, progress=stop_half_way)
    s = client.get(f"/api/studies/{sid}").json()
    assert s["status"] == "cancelled" and s["n_trials"] == 4 and "interrupted" in s["error"]
    r = client.post(f"/api/studies/{sid}/resume", headers=AUTH)
    assert r.status_code == 202 and r.json() == {"id": sid, "status": "queued"}
    assert client.get(f"/api/studies/{sid}").json()["error"] is None
    _run_here(client, sid)
    key = [(t["number"], t["params"], t["cost"]) for t in store.trials(sid)]
    assert key == [(t["number"], t["params"], t["cost"]) for t in store.trials(ref)]
    r = client.post(f"/api/studies/{sid}/resume", headers=AUTH)
    assert r.status_code == 409 and r.json()["message"].startswith("study_id:") and "is done" in r.text
    assert client.post("/api/studies/nope/resume", headers=AUTH).status_code == 404


def test_study_on_an_uploaded_track_is_tuned_on_that_track(client):
    r = study(client, track_csv=CSV, budget=4)
    assert r.status_code == 202, r.text
    sid = r.json()["id"]
    detail = client.get(f"/api/studies/{sid}").json()
    assert detail["track"] == "upload.csv" and detail["config"]["track_csv"] == CSV
    _run_here(client, sid)
    ride = client.get(f"/api/studies/{sid}/best/timeseries").json()
    assert len(ride["series"]["t"]) == 800  # the uploaded ride, not the s-curve (3571 samples)


@pytest.mark.parametrize(("extra", "status", "message"), [
    ({"track": "s-curve", "track_csv": CSV}, 422, "track_csv: give either"),
    ({"track_csv": "/etc/hosts.csv"}, 422, "track_csv: expected CSV text"),  # never read as a path
    ({"track_csv": "t[s],f_y[m/s^2]\n0,0\n0.0125,oops\n0.025,0\n"}, 422, "track_csv: <text>: data row 2"),
    ({"track_csv": "t[s],f_y[m/s^2]\n" + "0,0\n" * 20_000}, 413, "track_csv:"),
])
def test_bad_uploaded_study_track_names_track_csv_and_stores_nothing(client, extra, status, message):
    bodies = {"/api/studies": {"mca": "ZyRo", "preset": "AT2"},
              "/api/sweeps": {"mcas": ["ZyRo"], "scales": [0.4]}}
    for path, body in bodies.items():
        r = client.post(path, json={**body, "budget": 4, **extra}, headers=AUTH)
        assert r.status_code == status and r.json()["message"].startswith(message), r.text
    assert client.get("/api/studies").json()["studies"] == []


def test_mpc_on_an_uploaded_ride_it_cannot_run_is_422_and_stores_nothing(client):
    ride = "t[s],f_y[m/s^2]\n" + "".join(f"{i * 0.05:.2f},{math.sin(i / 10):.4f}\n" for i in range(200))
    r = study(client, mca="MPC", preset="default", track_csv=ride, budget=4)
    assert r.status_code == 422 and r.json()["message"].startswith("track:") and "MPC.T_mpc" in r.text, r.text
    r = client.post("/api/sweeps", json={"mcas": ["ZyRo", "exMPCFK"], "scales": [0.4], "budget": 4,
                                         "track_csv": ride}, headers=AUTH)
    assert r.status_code == 422 and "exMPCFK.T_mpc" in r.text, r.text
    assert client.get("/api/studies").json()["studies"] == []
    assert study(client, track_csv=ride, budget=4).status_code == 202  # ZyRo runs on it
    r = study(client, mca="MPC", preset="default", track_csv=ride, budget=4, params={"T_mpc": 0.1})
    assert r.status_code == 202, r.text  # 0.1 s is two samples of the ride
    assert client.get(f"/api/studies/{r.json()['id']}").json()["config"]["params"] == {"T_mpc": 0.1}


@pytest.mark.parametrize(("params", "message"), [
    ({"nope": 1}, "params.nope: not a parameter of ZyRo"),
    ({"gamma": -2}, "params.gamma: -2.0 outside its admissible range"),
    ({"gamma": "x"}, "params.gamma"),
    ({"gamma": True}, "params.gamma: expected a number, got True"),
    ([1], "params"),
])
def test_bad_held_params_are_422_naming_the_parameter(client, params, message):
    r = study(client, params=params)
    assert r.status_code == 422 and message in r.json()["message"], r.text
    r = client.post("/api/sweeps", json={"mcas": ["ZyRo"], "scales": [0.4], "budget": 4, "params": {"c": 1}},
                    headers=AUTH)
    assert r.status_code == 422 and "params" in r.text  # per MCA, so not a sweep field
    assert client.get("/api/studies").json()["studies"] == []


def test_held_values_the_mca_cannot_run_are_refused_before_any_evaluation(client):
    r = study(client, mca="exMPCFK", preset="default", params={"N": 3.5})
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith("params.N: expected a whole number"), r.text
    r = client.post("/api/simulate", json={"mca": "MPC", "params": {"Np": 12.2}}, headers=AUTH)
    assert r.status_code == 422 and "params.Np: expected a whole number" in r.text, r.text
    assert study(client, mca="exMPCFK", preset="default", params={"N": 3}).status_code == 202
    r = study(client, mca="MPC", preset="default", params={"Np": 4, "Nc": 6})
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith("params: MPC.Nc: control horizon 6"), r.text
    r = study(client, mca="exMPCFK", preset="default", params={"r1": 0})
    assert r.status_code == 422 and "exMPCFK.r1/r2: input weights must be > 0" in r.text, r.text
    r = study(client, mca="MPC", preset="default", params={"T_mpc": 1e6})  # 8e7 track samples per step
    assert r.status_code == 422, r.text
    assert r.json()["message"] == "params.T_mpc: 1000000.0 outside its admissible range [0.001, 2.0]", r.text
    r = study(client, mca="ADRN", preset="default", params={"p1_max": 0.5})  # p10 = 0.92 outside
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith("params.p10: 0.92 outside [p1_min, p1_max]"), r.text


def test_sweep_queues_one_study_per_cell_and_table(client):
    r = client.post("/api/sweeps", json={"mcas": ["ZyRo", "clg"], "scales": [0.4, 0.6], "budget": 3,
                                         "seed": 2}, headers=AUTH)
    assert r.status_code == 202, r.text
    ids, sweep = r.json()["ids"], r.json()["sweep_id"]
    rows = client.get("/api/studies", params={"sweep_id": sweep}).json()["studies"]
    assert len(ids) == 4 and {(s["mca"], s["scale"]) for s in rows} == {
        ("ZyRo", 0.4), ("ZyRo", 0.6), ("CLG", 0.4), ("CLG", 0.6)}
    _run_here(client, ids[0])
    table = client.get("/api/table", params={"sweep_id": sweep}).json()
    assert table["cells"]["ZyRo"]["0.40"]["study_id"] == ids[0] and "thesis" in table


def test_sweep_on_a_ride_set_queues_ride_set_cells_and_tables_them_by_their_rides(client):
    r = client.post("/api/sweeps", json={"mcas": ["CLRN"], "scales": [0.4, 0.5], "budget": 2, "seed": 1,
                                         "tracks": ["s-curve", "corner"], "aggregate": "mean"}, headers=AUTH)
    assert r.status_code == 202, r.text
    ids, sweep = r.json()["ids"], r.json()["sweep_id"]
    configs = [client.get(f"/api/studies/{sid}").json()["config"] for sid in ids]
    assert [(c["scale"], c["tracks"], c["aggregate"]) for c in configs] == [
        (0.4, ["s-curve", "corner"], "mean"), (0.5, ["s-curve", "corner"], "mean")]
    _run_here(client, ids[0])
    table = client.get("/api/table", params={"sweep_id": sweep}).json()   # the sweep's own rides
    assert table["track"] == "s-curve,corner" and table["ride_set"] and table["tracks"] == ["s-curve,corner"]
    assert table["cells"]["CLRN"]["0.40"]["study_id"] == ids[0]
    plain = client.get("/api/table").json()                               # default: the s-curve
    assert plain["track"] == "s-curve" and not plain["ride_set"] and plain["cells"] == {}
    assert plain["tracks"] == ["s-curve,corner"]
    r = client.post("/api/sweeps", json={"mcas": ["CLRN"], "scales": [0.4], "budget": 2,
                                         "tracks": ["s-curve", "nope"]}, headers=AUTH)
    assert r.status_code == 422 and r.json()["message"].startswith("tracks.1:"), r.text
    r = client.post("/api/sweeps", json={"mcas": ["CLRN"], "scales": [0.4], "budget": 2,
                                         "tracks": ["s-curve", "mine.csv"]}, headers=AUTH)
    assert r.status_code == 422 and r.json()["message"].startswith("tracks.1: a CSV ride needs"), r.text
    assert client.get("/api/studies").json()["total"] == 2


def test_sweep_bad_cell_names_its_index_and_writes_nothing(client):
    r = client.post("/api/sweeps", json={"mcas": ["ZyRo", "Nope"], "scales": [0.4], "budget": 3},
                    headers=AUTH)
    assert r.status_code == 422 and r.json()["message"].startswith("mcas.1:")
    eight = [0.1 * i for i in range(1, 9)]  # x 12 MCAs: over max_sweep_cells
    r = client.post("/api/sweeps", json={"mcas": ["all"], "scales": eight, "budget": 3}, headers=AUTH)
    assert r.status_code == 422 and r.json()["message"].startswith(("mcas", "body.mcas", "body.scales"))
    assert client.get("/api/studies").json()["total"] == 0


def test_store_is_shared_with_workers(settings):
    """The API and a worker process only meet in the database: a study queued here is leasable there."""
    app = create_app(settings)
    with TestClient(app) as c:
        sid = study(c).json()["id"]
    assert Store(settings.db_url).lease_job("elsewhere", 5) == sid
