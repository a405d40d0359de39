"""Helpers of the dashboard's browser tests: a real ``mcatune serve`` and ``mcatune worker`` on
loopback, and Debian's Chromium driven by Playwright (Playwright's own browser download is not
available: the tests launch ``/usr/bin/chromium``).

Browser tests skip when Chromium or Playwright is missing, but FAIL when ``CI=true``.
Screenshots and logs go to ``$MCATUNE_TEST_OUTPUT`` (default: a pytest temporary directory).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from loopback import free_port, stop_process

TOKEN = "dashboard-test-token-0123456789"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
ROOT = Path(__file__).resolve().parents[1]
TERMINAL = ("done", "failed", "cancelled")


def browser_or_skip() -> None:
    reason = None
    if not Path(CHROMIUM).exists():
        reason = f"{CHROMIUM} is missing (apt-get install -y chromium)"
    else:
        try:
            import playwright.sync_api  # noqa: F401
        except ImportError:
            reason = "playwright is not installed (pip install playwright; never 'playwright install')"
    if reason:
        if os.environ.get("CI") == "true":
            pytest.fail(f"browser tests need Chromium and Playwright in CI: {reason}")
        pytest.skip(reason)


def output_dir(tmp_path_factory) -> Path:
    path = Path(os.environ.get("MCATUNE_TEST_OUTPUT") or tmp_path_factory.mktemp("dashboard-output"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MCATUNE_")}
    env.update({"MCATUNE_TOKEN": TOKEN, "MCATUNE_API_SSE_POLL_S": "0.2",
                "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")})
    return env


class Proc:
    """``python -m service.cli ARGS`` with its output in a log file (no pipe can block it); as a context
    manager, stopped on exit."""

    def __init__(self, args: list[str], log: Path):
        self.log_path = log
        self.log = open(log, "w")
        self.popen = subprocess.Popen([sys.executable, "-m", "service.cli", *args], cwd=ROOT, env=_env(),
                                      stdout=self.log, stderr=subprocess.STDOUT)

    def stop(self) -> None:
        stop_process(self.popen)
        self.log.close()

    def __enter__(self) -> Proc:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


class Server(Proc):
    """``mcatune serve`` on a free loopback port, with an httpx client that carries the token; as a
    context manager, ready on entry (stopped at once if it never is) and stopped on exit."""

    def __init__(self, db_url: str, log: Path):
        import httpx

        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        super().__init__(["serve", "--host", "127.0.0.1", "--port", str(self.port), "--db", db_url], log)
        self.http = httpx.Client(base_url=self.base, timeout=30, headers={"Authorization": f"Bearer {TOKEN}"})

    def wait_ready(self, timeout_s: float = 60.0) -> Server:
        import httpx

        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            if self.popen.poll() is not None:
                raise RuntimeError(f"mcatune serve exited with {self.popen.returncode}; see {self.log_path}")
            try:
                if self.http.get("/api/health").status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"mcatune serve did not answer within {timeout_s} s; see {self.log_path}")

    def stop(self) -> None:
        self.http.close()
        super().stop()

    def __enter__(self) -> Server:
        try:
            return self.wait_ready()
        except BaseException:
            self.stop()
            raise


def worker(db_url: str, log: Path) -> Proc:
    return Proc(["worker", "--backend", "sequential", "--db", db_url, "--poll", "0.2"], log)


def wait_done(http, ids, timeout_s: float = 180.0) -> list[str]:
    t_end = time.monotonic() + timeout_s
    statuses: list[str] = []
    while time.monotonic() < t_end:
        statuses = [http.get(f"/api/studies/{i}").json()["status"] for i in ids]
        if all(s in TERMINAL for s in statuses):
            return statuses
        time.sleep(0.2)
    raise AssertionError(f"studies not finished after {timeout_s} s: {statuses}")


@contextmanager
def chromium() -> Iterator:
    """Debian's Chromium under Playwright (call :func:`browser_or_skip` first); closed, and Playwright
    stopped, on exit."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()


def new_page(browser, width: int = 1280, height: int = 800):
    """A page and the list its uncaught JavaScript errors are collected in."""
    page = browser.new_page(viewport={"width": width, "height": height}, accept_downloads=True)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    return page, errors
