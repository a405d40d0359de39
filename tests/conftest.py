"""Shared fixtures: database URLs for the store tests (SQLite file and, when available, PostgreSQL).

`.ci/run` starts a real PostgreSQL server and exports MCATUNE_TEST_PG_URL; without it the
PostgreSQL cases are skipped locally (and fail in CI, where CI=true demands them).
"""

from __future__ import annotations

import os

import pytest

PG_URL = os.environ.get("MCATUNE_TEST_PG_URL")


def _reset_postgres(url: str) -> None:
    from sqlalchemy import create_engine, text

    engine = create_engine(url)
    with engine.begin() as conn:
        conn.execute(text("DROP SCHEMA public CASCADE"))
        conn.execute(text("CREATE SCHEMA public"))
    engine.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    """A fresh, empty database URL of each supported kind."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'store.db'}"
    if not PG_URL:
        if os.environ.get("CI") == "true":
            pytest.fail("MCATUNE_TEST_PG_URL must be set in CI (.ci/run starts PostgreSQL)")
        pytest.skip("no PostgreSQL server (set MCATUNE_TEST_PG_URL)")
    _reset_postgres(PG_URL)
    return PG_URL


@pytest.fixture(autouse=True)
def _private_default_db(tmp_path, monkeypatch):
    """Commands without --db write to a per-test SQLite file, never to ./mcatune.db."""
    monkeypatch.setenv("MCATUNE_DB", f"sqlite:///{tmp_path / 'default.db'}")


def skipped_services(reasons: list[str]) -> list[str]:
    """One line per missing service that made tests skip, saying how to provide it."""
    pg = sum("PostgreSQL" in r for r in reasons)
    browser = sum("chromium" in r or "playwright" in r for r in reasons)
    lines = []
    if pg:
        lines.append(f"{pg} PostgreSQL tests skipped: `sudo bash .ci/postgres.sh` starts a server and "
                     "prints its URL; export MCATUNE_TEST_PG_URL=<that URL> (the outage tests also need "
                     "initdb/pg_ctl)")
    if browser:
        lines.append(f"{browser} browser tests skipped: `sudo apt-get install chromium` (Playwright drives "
                     "/usr/bin/chromium; never `playwright install`)")
    return lines


def pytest_terminal_summary(terminalreporter):
    reports = terminalreporter.stats.get("skipped", [])
    reasons = [str(r.longrepr[2]) if isinstance(r.longrepr, tuple) else str(r.longrepr) for r in reports]
    for line in skipped_services(reasons):
        terminalreporter.write_line("mcatune: " + line, yellow=True)
