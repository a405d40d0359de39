"""One clear line for the usual mistakes: a value no member of a union takes, a missing token (naming
where the token came from), a body that is not JSON (line and column), a missing file, the valid
names as words."""

from __future__ import annotations

import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from service.api import ApiSettings, create_app  # noqa: E402
from service.cli import main  # noqa: E402
from service.cli_common import COMPILE_NOTICE  # noqa: E402

TOKEN = "messages-token-0123456789abc"
TUNE = ["tune", "--mca", "ZyRo", "--preset", "AT2", "--budget", "2", "--backend", "sequential",
        "--no-progress"]


def _cli_error(capsys, argv, tmp_path) -> str:
    code = main([*argv, "--db", f"sqlite:///{tmp_path / 'm.db'}"] if argv[0] == "tune" else argv)
    err = capsys.readouterr().err.removeprefix(COMPILE_NOTICE + "\n")  # said once, on a fresh install
    assert code == 2 and err.count("\n") == 1, err  # exit 2, one line
    return err.strip()


def _client(tmp_path, **settings) -> TestClient:
    return TestClient(create_app(ApiSettings(db_url=f"sqlite:///{tmp_path / 'api.db'}", token=TOKEN,
                                             **settings)))


def test_a_value_that_is_neither_a_number_nor_true_false_gets_one_line(capsys, tmp_path):
    err = _cli_error(capsys, [*TUNE, "--param", "q1=abc"], tmp_path)
    assert err == "mcatune: error: params.q1: expected a number or true/false, got 'abc'"


def test_a_missing_token_names_where_the_server_took_its_token_from(tmp_path):
    with _client(tmp_path) as client:
        r = client.post("/api/studies", json={"mca": "ZyRo", "budget": 2})
        assert r.status_code == 401 and r.json()["message"].endswith("(writes need MCATUNE_TOKEN)")
    source = f"the token in {tmp_path / 'token'}"
    with _client(tmp_path, token_source=source) as client:
        r = client.post("/api/studies", json={"mca": "ZyRo", "budget": 2})
        assert r.status_code == 401
        assert r.json()["message"] == f"Authorization: missing bearer token (writes need {source})"


def test_a_body_that_is_not_json_is_named_by_line_and_column(tmp_path):
    body = b'{"mca": "ZyRo",\n "budget": }'
    with _client(tmp_path) as client:
        r = client.post("/api/studies", content=body, headers={"Authorization": f"Bearer {TOKEN}",
                                                               "Content-Type": "application/json"})
    assert r.status_code == 422
    assert r.json()["message"] == "body: not valid JSON at line 2, column 12 (character 27): Expecting value"
    assert body[27:28] == b"}"  # the character the decoder stopped at


@pytest.mark.parametrize("argv", [["simulate", "--mca", "CLRN", "--track", "nofile.csv"],
                                  [*TUNE, "--track", "nofile.csv"]])
def test_a_missing_track_file_is_named_without_errno(capsys, tmp_path, argv):
    assert _cli_error(capsys, argv, tmp_path) == "mcatune: error: track: no such file nofile.csv"


def test_preset_names_are_listed_as_words(capsys, tmp_path):
    err = _cli_error(capsys, ["tune", "--mca", "ZyRo", "--preset", "AT9", "--budget", "2"], tmp_path)
    assert err == "mcatune: error: preset: unknown tuning preset 'AT9' for ZyRo; " \
                  "known: default, frontier, AT1, AT2, AT3"
    err = _cli_error(capsys, ["simulate", "--mca", "ZyRo", "--preset", "AT9"], tmp_path)
    assert "known: " in err and "['" not in err and "('" not in err


def test_an_output_file_that_cannot_be_written_names_its_flag(capsys, tmp_path):
    out = tmp_path / "no-such-dir" / "ride.csv"
    err = _cli_error(capsys, ["simulate", "--mca", "CLRN", "--export", str(out)], tmp_path)
    assert err == f"mcatune: error: --export: cannot write {out}: No such file or directory"
