"""Schemathesis over the OpenAPI schema, in-process (from_asgi), with a valid token: no 5xx for any input.

There are no workers here: ``POST /api/studies`` and ``/api/sweeps`` only queue studies, and
the test checks afterwards that none of them ever started (status queued or cancelled).
"""

from __future__ import annotations

import pytest

schemathesis = pytest.importorskip("schemathesis")
from hypothesis import HealthCheck, Phase, settings  # noqa: E402
from schemathesis.errors import FailureGroup  # noqa: E402

from service.api import ApiSettings, create_app  # noqa: E402

TOKEN = "schemathesis-token-0123456789"


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    db = tmp_path_factory.mktemp("st") / "api.db"
    # small limits keep every generated request cheap; the event stream of a queued study ends fast
    return create_app(ApiSettings(db_url=f"sqlite:///{db}", token=TOKEN, max_budget=1000, max_sweep_cells=4,
                                  sse_poll_s=0.05, sse_max_duration_s=0.2))


schema = schemathesis.pytest.from_fixture("api_schema")


@pytest.fixture(scope="module")
def api_schema(app):
    return schemathesis.openapi.from_asgi("/openapi.json", app)


@schema.parametrize()
@settings(max_examples=150, deadline=None, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=list(HealthCheck))
def test_no_server_error_for_any_input(case):
    # every check but positive_data_acceptance: the schema cannot state that a preset or a
    # parameter name must belong to the chosen MCA, so schema-valid bodies may rightly get a 422
    try:
        case.call_and_validate(headers={"Authorization": f"Bearer {TOKEN}"},
                               excluded_checks=[schemathesis.checks.positive_data_acceptance])
    except FailureGroup as group:
        # a 431 (request line and headers past max_header_bytes, documented on every operation)
        # rejects a schema-violating request as a 422 would; the negative-data check's list lacks it
        if not all(f.code == "ST201" and f.status_code == 431 for f in group.exceptions):
            raise


def test_generated_studies_were_only_queued(app):
    rows = app.state.store.list_studies()
    assert {r["status"] for r in rows} <= {"queued", "cancelled"}
    assert all(r["n_trials"] == 0 for r in rows)
