"""Errors as data: one root (McatuneError) for every user-caused problem, the only family the faces
answer as bad input (API 422, CLI exit 2) with its full dotted field; anything else is an internal
error with an id (API 500, CLI exit 70 without a traceback), which the fuzzing test then reports."""

from __future__ import annotations

import ast
import pickle
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

import criteria  # noqa: E402
from mcas.errors import FieldError, McatuneError  # noqa: E402
from mcas.tracks import TrackCSVError  # noqa: E402
from service.api import ApiSettings, create_app  # noqa: E402
from service.cli import EX_SOFTWARE, main  # noqa: E402
from studies.config import Study, StudyConfigError  # noqa: E402
from tuner.samplers import SETTING_NAMES  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mcas", "criteria", "tuner", "studies", "service", "live")
TOKEN = "errors-as-data-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def client(tmp_path):
    settings = ApiSettings(db_url=f"sqlite:///{tmp_path / 'api.db'}", token=TOKEN, max_budget=500)
    with TestClient(create_app(settings), raise_server_exceptions=False) as c:
        yield c


def _classes_subclassing(name: str):
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")) if (ROOT / package).is_dir() else ():
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.ClassDef) and any(
                        isinstance(b, ast.Name) and b.id == name for b in node.bases):
                    yield f"{path.relative_to(ROOT)}:{node.lineno} {node.name}"


def test_no_package_class_subclasses_value_error_directly():
    assert list(_classes_subclassing("ValueError")) == []
    assert len(list(_classes_subclassing("McatuneError"))) >= 27  # the domain errors, under one root


def test_an_error_keeps_its_field_through_pickling_and_placing():
    err = pickle.loads(pickle.dumps(TrackCSVError("not a number: 'x'", row=3, column="f_y")))
    assert isinstance(err, TrackCSVError) and err.row == 3 and err.column == "f_y"
    placed = McatuneError("must be > 0", field="archive_size").within("sampler_options")
    assert (placed.field, placed.message) == ("sampler_options.archive_size", "must be > 0")
    assert str(placed) == "sampler_options.archive_size: must be > 0"
    assert not isinstance(FieldError("a", "b"), ValueError)  # a numpy ValueError is never taken for one


def _broadcast_bug(*_args, **_kwargs):
    return np.ones(3) + np.ones(4)  # ValueError: operands could not be broadcast together


def test_a_numpy_error_behind_the_api_is_a_500_with_an_id_not_a_422(client, monkeypatch, caplog):
    assert client.post("/api/simulate", json={"mca": "CLRN"}, headers=AUTH).status_code == 200
    monkeypatch.setattr(criteria, "evaluate", _broadcast_bug)
    r = client.post("/api/simulate", json={"mca": "CLRN"}, headers=AUTH)
    assert r.status_code == 500, r.text
    body = r.json()
    assert len(body["error_id"]) == 12 and body["error_id"] in body["message"]
    assert "broadcast" not in r.text  # the bug's text stays in the server log
    logged = [rec for rec in caplog.records if body["error_id"] in rec.getMessage()]
    assert logged and "broadcast" in str(logged[0].exc_info[1])


def test_a_numpy_error_behind_the_cli_is_an_internal_error_not_exit_2(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("MCATUNE_LOG_DIR", str(tmp_path))
    monkeypatch.delenv("MCATUNE_DEBUG", raising=False)
    monkeypatch.setattr(criteria, "evaluate", _broadcast_bug)
    code = main(["simulate", "--mca", "CLRN"])
    err = capsys.readouterr().err
    assert code == EX_SOFTWARE != 2
    last = err.strip().splitlines()[-1]  # (a fresh install first says it compiles its kernels)
    assert last.startswith("mcatune: internal error, please report it (id ") and "Traceback" not in err
    (log,) = tmp_path.glob("mcatune-error-*.log")
    assert log.stem.removeprefix("mcatune-error-") in err
    assert "Traceback" in log.read_text() and "broadcast" in log.read_text()


def test_the_fuzzing_check_reports_a_server_bug(monkeypatch, tmp_path):
    """The schemathesis run fails on the injected bug (it passed while the bug answered a 422): its
    in-process client re-raises what the server's 500 handler logged."""
    schemathesis = pytest.importorskip("schemathesis")
    app = create_app(ApiSettings(db_url=f"sqlite:///{tmp_path / 'st.db'}", token=TOKEN))
    operation = schemathesis.openapi.from_asgi("/openapi.json", app)["/api/simulate"]["POST"]
    case = operation.Case(body={"mca": "CLRN"})
    case.call_and_validate(headers=AUTH)  # no bug: every check passes
    monkeypatch.setattr(criteria, "evaluate", _broadcast_bug)
    with pytest.raises(ValueError, match="broadcast"):
        operation.Case(body={"mca": "CLRN"}).call_and_validate(headers=AUTH)


# -- nested options: the full dotted path -------------------------------------------------------
BAD_SETTINGS = {"strategy": "best9bin", "mutation": 2.5, "local_search_evals": 1, "restart_patience": 2,
                "restart_tol": 2, "broad_share": 2, "early_share": 2, "snap_band": 2}
"""A bad value of the settings that take -3 as a value, or a text / pair."""


@pytest.mark.parametrize(("sampler", "name"), sorted({(s, n) for s, names in SETTING_NAMES.items()
                                                      for n in names}))
def test_every_bad_sampler_setting_is_named_by_its_full_path(sampler, name):
    value = BAD_SETTINGS.get(name, -3)
    with pytest.raises(StudyConfigError) as err:
        Study.submit({"mca": "ZyRo", "preset": "AT2", "budget": 4, "sampler": sampler,
                      "sampler_options": {name: value}})
    assert err.value.field == f"sampler_options.{name}", err.value


def test_archive_size_minus_3_has_its_full_path_at_the_api_and_the_cli(client, capsys, tmp_path):
    r = client.post("/api/studies", json={"mca": "ZyRo", "preset": "AT2", "budget": 4,
                                          "sampler_options": {"archive_size": -3}}, headers=AUTH)
    assert r.status_code == 422
    assert r.json()["message"] == "sampler_options.archive_size: must be an integer >= 1, got -3"
    assert r.json()["detail"][0]["loc"] == ["body", "sampler_options", "archive_size"]
    code = main(["tune", "--mca", "ZyRo", "--preset", "AT2", "--budget", "4", "--backend", "sequential",
                 "--no-progress", "--sampler-option", "archive_size=-3",
                 "--db", f"sqlite:///{tmp_path / 'cli.db'}"])
    assert code == 2
    assert capsys.readouterr().err.strip() == \
        "mcatune: error: sampler_options.archive_size: must be an integer >= 1, got -3"
