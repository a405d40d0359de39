"""Hardening of the service: bounded reads, connection limits, database faults as 503, headers.

In-process (TestClient) for what one app shows; real ``mcatune serve`` subprocesses on loopback
for what needs sockets (half-sent requests, event-stream caps, PostgreSQL going down).  Every
request loop is bounded.
"""

from __future__ import annotations

import gc
import math
import os
import socket
import sqlite3
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
httpx = pytest.importorskip("httpx")
from fastapi.testclient import TestClient  # noqa: E402
from sqlalchemy import event  # noqa: E402
from test_api_e2e import Proc, _env, free_port, wait_serving  # noqa: E402

from service.api import ApiSettings, create_app  # noqa: E402
from service.cli import main  # noqa: E402
from studies.store import Store, StoreError  # noqa: E402

TOKEN = "hardening-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def csv_text(n: int = 400, Ts: float = 0.0125) -> str:
    return "t[s],f_y[m/s^2],omega_x[rad/s]\n" + "".join(f"{i * Ts!r},{math.sin(i / 40):.6f},0\n"
                                                        for i in range(n))


def body(**over):
    return {"mca": "ZyRo", "preset": "AT2", "budget": 20, "seed": 1, **over}


@pytest.fixture
def db(tmp_path):
    return f"sqlite:///{tmp_path / 'api.db'}"


@pytest.fixture
def client(db):
    with TestClient(create_app(ApiSettings(db_url=db, token=TOKEN, max_body_bytes=1 << 20)),
                    raise_server_exceptions=False) as c:
        yield c


def statements(engine):
    """A list that collects every SQL statement the engine runs from now on."""
    seen: list[str] = []
    event.listen(engine, "before_cursor_execute", lambda _c, _cur, stmt, *_a: seen.append(stmt))
    return seen


# -- 1: bounded open reads ------------------------------------------------------------------------
def test_study_list_and_table_page_in_sql_without_the_config(client):
    for i in range(3):
        r = client.post("/api/studies", json=body(track_csv=csv_text(), name=f"s{i}", scale=0.4),
                        headers=AUTH)
        assert r.status_code == 202, r.text
    store = client.app.state.store
    seen = statements(store.engine)
    page = client.get("/api/studies", params={"limit": 1, "offset": 1}).json()
    assert page["total"] == 3 and [s["name"] for s in page["studies"]] == ["s1"]
    reads = [s for s in seen if "FROM study" in s and "count" not in s.lower()]
    whole = [s.replace("JSON_EXTRACT(study.config, ?)", "") for s in reads]  # a few small fields (kind)
    assert reads and all("config" not in s.replace(" AS config_", "") and "LIMIT" in s for s in whole), reads
    seen.clear()
    assert client.get("/api/table").status_code == 200
    small = [s.replace("JSON_EXTRACT(study.config, ?)", "") for s in seen]
    assert seen and not any("study.config" in s for s in small), seen


# -- 5, 6, 8, 9: database faults ------------------------------------------------------------------
def test_locked_sqlite_answers_503_with_retry_after_within_10_s(client, db):
    path = db.removeprefix("sqlite:///")
    holder = sqlite3.connect(path, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    try:
        t0 = time.monotonic()
        r = client.post("/api/studies", json=body(), headers=AUTH)
        elapsed = time.monotonic() - t0
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    assert r.status_code == 503 and int(r.headers["Retry-After"]) > 0, r.text
    assert "locked" in r.json()["message"] and elapsed < 10
    assert client.post("/api/studies", json=body(), headers=AUTH).status_code == 202  # and it recovers


def test_health_finds_a_corrupt_sqlite_file_and_reads_answer_503(client, db):
    for _ in range(30):
        r = client.post("/api/studies", json=body(track_csv=csv_text(2000)), headers=AUTH)
        assert r.status_code == 202
    store = client.app.state.store
    with store.engine.connect() as conn:
        conn.exec_driver_sql("PRAGMA wal_checkpoint(TRUNCATE)")
    store.engine.dispose()
    path = Path(db.removeprefix("sqlite:///"))
    data = bytearray(path.read_bytes())
    page = 4096
    for p in range(2, len(data) // page):  # every page but the header and the schema: the tables break
        data[p * page:p * page + 64] = b"\xa5" * 64
    path.write_bytes(bytes(data))
    h = client.get("/api/health")
    assert h.status_code == 503 and h.json()["status"] == "degraded", h.text
    r = client.get("/api/studies")
    assert r.status_code == 503 and "Retry-After" in r.headers, r.text


def test_deleted_sqlite_file_is_detected_and_never_recreated(client, db, tmp_path):
    sid = client.post("/api/studies", json=body(), headers=AUTH).json()["id"]
    assert client.get("/api/health").status_code == 200
    path = Path(db.removeprefix("sqlite:///"))
    path.unlink()
    h = client.get("/api/health").json()
    assert h["status"] == "degraded" and "deleted" in h["database"], h
    r = client.post("/api/studies", json=body(), headers=AUTH)
    assert r.status_code == 503 and "Retry-After" in r.headers, r.text
    assert client.get(f"/api/studies/{sid}").status_code in (200, 503)
    assert not path.exists()
    # a worker on that path refuses to start an empty database of its own
    assert main(["worker", "--once", "--wait-db", "0", "--db", db]) == 2
    assert not path.exists()


def test_sqlite_file_is_created_0600(tmp_path):
    Store(f"sqlite:///{tmp_path / 'new.db'}")
    assert stat.S_IMODE((tmp_path / "new.db").stat().st_mode) == 0o600


@pytest.mark.parametrize("argv", [["worker", "--once"], ["studies", "list"]])
def test_not_a_sqlite_file_is_one_line_and_exit_2(tmp_path, capsys, argv):
    junk = tmp_path / "notes.txt"
    junk.write_text("these are my notes, not a database\n" * 200)
    assert main([*argv, "--db", f"sqlite:///{junk}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a database" in err[0], err


def test_serve_on_a_non_sqlite_file_exits_2_before_any_token(tmp_path):
    junk = tmp_path / "notes.txt"
    junk.write_text("these are my notes, not a database\n" * 200)
    env = {k: v for k, v in os.environ.items() if k != "MCATUNE_TOKEN"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1])
    token_file = tmp_path / "token"
    p = subprocess.run([os.sys.executable, "-m", "service.cli", "serve", "--port", str(free_port()), "--db",
                        f"sqlite:///{junk}", "--token-file", str(token_file)], env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a database" in lines[0] and "Bearer" not in p.stderr, p.stderr
    assert not token_file.exists()


# -- 7: a ride that cannot be simulated -----------------------------------------------------------
@pytest.mark.parametrize("Ts", [1e300, 1e-300])
def test_unsimulable_track_is_refused_at_submit_like_simulate(client, Ts):
    csv = csv_text(50, Ts)
    for path in ("/api/studies", "/api/simulate"):
        r = client.post(path, json={**body(), "track_csv": csv} if path == "/api/studies"
                        else {"mca": "ZyRo", "scale": 0.4, "track_csv": csv}, headers=AUTH)
        assert r.status_code == 422, (path, r.text)
        assert r.json()["message"].startswith("track_csv: sample time"), (path, r.text)
    assert client.get("/api/studies").json()["total"] == 0


# -- 11: 500 closes the connection; 405 lists the methods -----------------------------------------
def test_500_answers_connection_close_and_405_has_allow(client):
    def boom():
        raise RuntimeError("boom")

    client.app.add_api_route("/api/boom", boom)
    r = client.get("/api/boom")
    assert r.status_code == 500 and r.headers["Connection"] == "close"
    r = client.post("/api/health", headers=AUTH)
    assert r.status_code == 405 and r.headers["Allow"] == "GET"
    r = client.get("/api/studies/x/cancel")
    assert r.status_code == 405 and r.headers["Allow"] == "POST"


# -- 14: headers, Host check, LIKE prefixes -------------------------------------------------------
def test_security_headers_and_host_check(client):
    for path in ("/api/health", "/dashboard/", "/docs"):
        h = client.get(path).headers
        assert "frame-ancestors 'none'" in h["Content-Security-Policy"], path
        assert h["X-Frame-Options"] == "DENY" and h["X-Content-Type-Options"] == "nosniff"
    assert client.get("/api/health", headers={"Host": "localhost:8000"}).status_code == 200
    assert client.get("/api/health", headers={"Host": "[::1]:8000"}).status_code == 200
    r = client.get("/api/studies", headers={"Host": "rebind.attacker.example:8000"})
    assert r.status_code == 400 and "host" in r.text.lower()


def test_any_host_when_asked(db):
    from service.api.guards import Limits

    app = create_app(ApiSettings(db_url=db, token=TOKEN), limits=Limits(allowed_hosts=("*",)))
    with TestClient(app) as c:
        assert c.get("/api/health", headers={"Host": "lab-pc.example:8000"}).status_code == 200


def test_id_prefixes_are_not_like_patterns(tmp_path):
    store = Store(f"sqlite:///{tmp_path / 's.db'}")
    fields = {"mca": "ZyRo", "preset": "AT2", "track": "s-curve", "sampler": "tpe", "budget": 5,
              "batch_size": 1}
    sid = store.create_study(fields, {})
    assert store.find_study(sid[:6]) == sid
    for pattern in ("%", "_", sid[:5] + "_"):
        with pytest.raises(StoreError, match="unknown study"):
            store.find_study(pattern)


# -- 21: SSE ids --------------------------------------------------------------------------------
def test_event_ids_never_repeat(client):
    sid = client.post("/api/studies", json=body(), headers=AUTH).json()["id"]
    client.post(f"/api/studies/{sid}/cancel", headers=AUTH)
    text = client.get(f"/api/studies/{sid}/events").text
    ids = [line for line in text.splitlines() if line.startswith("id: ")]
    assert "event: cancelled" in text and ids and len(ids) == len(set(ids)), text


# -- servers on loopback -------------------------------------------------------------------------

def serve(procs, tmp_path: Path, db: str, *extra: str, **env: str) -> str:
    port = free_port()
    p = Proc(["serve", "--port", str(port), "--db", db, *extra], tmp_path / f"serve-{port}.log",
             _env(MCATUNE_TOKEN=TOKEN, **env))
    procs.append(p)
    return wait_serving(p, f"http://127.0.0.1:{port}", healthy=(200, 503))


@pytest.fixture
def procs():
    started: list[Proc] = []
    yield started
    for p in started:
        p.stop()


def test_half_sent_requests_are_dropped_and_others_get_through(procs, tmp_path, db):
    base = serve(procs, tmp_path, db, "--limit-concurrency", "40", MCATUNE_API_REQUEST_TIMEOUT_S="1")
    port = int(base.rsplit(":", 1)[1])
    socks = []
    try:
        for _ in range(60):  # more than the connection limit, each stuck in its request header
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            s.sendall(b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            socks.append(s)
        time.sleep(2.0)
        t0 = time.monotonic()
        r = httpx.get(f"{base}/api/studies", timeout=5)
        assert r.status_code == 200 and time.monotonic() - t0 < 1.0, r.text
        closed = 0
        for s in socks:  # the server closed the stuck connections
            s.settimeout(2)
            try:
                closed += s.recv(1) == b""
            except (ConnectionResetError, TimeoutError):
                pass
        assert closed >= 50
        sid = httpx.post(f"{base}/api/studies", json=body(), headers=AUTH, timeout=10).json()["id"]
        stream = Stream(base, sid, "127.0.0.1")  # a complete request whose answer lasts: never cut
        socks.append(stream.sock)
        time.sleep(2.5)
        stream.sock.settimeout(0.5)
        try:
            alive = stream.sock.recv(4096) != b""
        except TimeoutError:
            alive = True
        assert stream.status == 200 and alive
    finally:
        for s in socks:
            s.close()


class Stream:
    """A raw event-stream connection from a given loopback source address; ``status`` of its answer."""

    def __init__(self, base: str, sid: str, source: str) -> None:
        host, port = base.removeprefix("http://").split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=10, source_address=(source, 0))
        self.sock.sendall(f"GET /api/studies/{sid}/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode())
        self.status = int(self.sock.recv(4096).split(b"\r\n", 1)[0].split()[1])

    def close(self) -> None:
        self.sock.close()


_open_stream = Stream


def test_event_streams_are_capped_globally_and_per_client(procs, tmp_path, db):
    base = serve(procs, tmp_path, db, "--max-event-streams", "6",
                 MCATUNE_API_MAX_EVENT_STREAMS_PER_CLIENT="3")
    sid = httpx.post(f"{base}/api/studies", json=body(), headers=AUTH, timeout=10).json()["id"]
    socks = []
    try:
        socks += [_open_stream(base, sid, "127.0.0.1") for _ in range(3)]
        assert [s.status for s in socks] == [200] * 3
        over = _open_stream(base, sid, "127.0.0.1")
        socks.append(over)
        assert over.status == 429
        socks += [_open_stream(base, sid, "127.0.0.2") for _ in range(3)]
        assert [s.status for s in socks[-3:]] == [200] * 3
        full = _open_stream(base, sid, "127.0.0.3")
        socks.append(full)
        assert full.status == 503
        t0 = time.monotonic()
        r = httpx.get(f"{base}/api/studies/{sid}", headers=AUTH, timeout=5)
        assert r.status_code == 200 and time.monotonic() - t0 < 0.5
        for s in socks[:3]:
            s.close()
        deadline = time.monotonic() + 10  # closed streams give their slots back
        while time.monotonic() < deadline:
            again = _open_stream(base, sid, "127.0.0.1")
            socks.append(again)
            if again.status == 200:
                break
            time.sleep(0.2)
        assert again.status == 200
    finally:
        for s in socks:
            s.close()


# -- 13: idempotency; 3: 64-bit seeds (both databases) -----------------------------------------
def test_retry_with_the_same_idempotency_key_returns_the_same_study(db_url):
    with TestClient(create_app(ApiSettings(db_url=db_url, token=TOKEN))) as c:
        key = {"Idempotency-Key": "lab-pc-7f3a-0001", **AUTH}
        first = c.post("/api/studies", json=body(), headers=key)
        again = c.post("/api/studies", json=body(), headers=key)
        other = c.post("/api/studies", json=body(), headers={**AUTH, "Idempotency-Key": "lab-pc-7f3a-0002"})
        plain = c.post("/api/studies", json=body(), headers=AUTH)
        assert first.status_code == again.status_code == 202
        assert first.json()["id"] == again.json()["id"] != other.json()["id"] != plain.json()["id"]
        assert c.get("/api/studies").json()["total"] == 3
        assert c.post("/api/studies", json=body(), headers={**AUTH, "Idempotency-Key": "x" * 201}
                      ).status_code == 422


def test_seed_up_to_2_32_minus_1_is_stored(db_url):
    with TestClient(create_app(ApiSettings(db_url=db_url, token=TOKEN))) as c:
        r = c.post("/api/studies", json=body(seed=2**32 - 1), headers=AUTH)
        assert r.status_code == 202, r.text
        assert c.get(f"/api/studies/{r.json()['id']}").json()["seed"] == 2**32 - 1


# -- 6: PostgreSQL down: 503 everywhere, then recovery -------------------------------------------
def _pg_bin() -> Path | None:
    import glob
    import shutil

    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/pg_ctl"))
    path = Path(found[-1]).parent if found else (Path(shutil.which("pg_ctl")).parent if shutil.which("pg_ctl")
                                                 else None)
    return path if path and (path / "initdb").exists() else None


class OwnPostgres:
    """A throwaway PostgreSQL cluster on a free loopback port that a test may stop and start."""

    def __init__(self, bindir: Path) -> None:
        import pwd
        import tempfile

        self.bindir, self.port = bindir, free_port()
        self.dir = Path(tempfile.mkdtemp(prefix="mcatune-pg-", dir="/tmp"))
        self.as_user: list[str] = []
        if os.geteuid() == 0:  # initdb refuses root: run the cluster as the postgres user
            pw = pwd.getpwnam("postgres")
            os.chown(self.dir, pw.pw_uid, pw.pw_gid)
            self.as_user = ["runuser", "-u", "postgres", "--"]
        self._run("initdb", "-D", str(self.dir / "data"), "-U", "mcatune", "--auth=trust")
        self.start()
        self.url = f"postgresql+psycopg://mcatune@127.0.0.1:{self.port}/postgres"

    def _run(self, tool: str, *args: str) -> None:
        subprocess.run([*self.as_user, str(self.bindir / tool), *args], check=True, capture_output=True,
                       timeout=120)

    def start(self) -> None:
        self._run("pg_ctl", "-D", str(self.dir / "data"), "-w", "-l", str(self.dir / "log"), "-o",
                  f"-p {self.port} -k {self.dir} -c listen_addresses=127.0.0.1", "start")

    def stop(self) -> None:
        self._run("pg_ctl", "-D", str(self.dir / "data"), "-w", "-m", "fast", "stop")


@pytest.fixture(scope="module")
def own_pg():
    pytest.importorskip("psycopg")
    bindir = _pg_bin()
    if bindir is None:
        if os.environ.get("CI") == "true":
            pytest.fail("PostgreSQL server binaries (initdb, pg_ctl) are needed in CI")
        pytest.skip("no PostgreSQL server binaries (initdb, pg_ctl) to start a cluster of our own")
    pg = OwnPostgres(bindir)
    yield pg
    try:
        pg.stop()
    except subprocess.CalledProcessError:
        pass
    import shutil

    shutil.rmtree(pg.dir, ignore_errors=True)


DB_READS = ("/api/studies", "/api/studies/{sid}", "/api/studies/{sid}/trials",
            "/api/studies/{sid}/best/timeseries", "/api/table", "/api/ratings", "/api/ratings/icc",
            "/api/studies/{sid}/analysis",
            "/api/studies/{sid}/events", "/api/dashboard/studies/{sid}/convergence",
            "/api/dashboard/studies/{sid}/parameters", "/api/dashboard/studies/{sid}/track")
DB_WRITES = ("/api/studies", "/api/studies/{sid}/cancel", "/api/studies/{sid}/resume", "/api/ratings")


def test_postgres_down_answers_503_everywhere_and_recovers(own_pg):
    app = create_app(ApiSettings(db_url=own_pg.url, token=TOKEN))
    with TestClient(app, raise_server_exceptions=False) as c:
        sid = c.post("/api/studies", json=body(), headers=AUTH).json()["id"]
        own_pg.stop()
        try:
            t0 = time.monotonic()
            answers = {f"GET {p}": c.get(p.format(sid=sid)) for p in DB_READS}
            rating = {"ride": sid, "study_id": sid, "rater": "R1", "score": 2.0}
            answers |= {f"POST {p}": c.post(p.format(sid=sid), json=rating if "ratings" in p else body(),
                                            headers=AUTH) for p in DB_WRITES}
            elapsed = time.monotonic() - t0
            health = c.get("/api/health")
        finally:
            own_pg.start()
        wrong = {k: (r.status_code, r.text[:120]) for k, r in answers.items()
                 if r.status_code != 503 or "Retry-After" not in r.headers}
        assert not wrong, wrong
        assert health.status_code == 503 and health.json()["status"] == "degraded"
        assert elapsed < 10 * len(answers)
        deadline = time.monotonic() + 30
        while c.get("/api/health").status_code != 200 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert c.get(f"/api/studies/{sid}").status_code == 200
        assert c.post("/api/studies", json=body(), headers=AUTH).status_code == 202


# -- 4: a stalled database: the other endpoints answer at once, its own requests 503 in bounded time
def _cluster_pids(pg: OwnPostgres) -> list[int]:
    """The postmaster and every backend of the throwaway cluster."""
    main_pid = int((pg.dir / "data" / "postmaster.pid").read_text().split()[0])
    kids = subprocess.run(["pgrep", "-P", str(main_pid)], capture_output=True, text=True).stdout.split()
    return [main_pid, *map(int, kids)]


def test_a_stalled_postgres_leaves_other_endpoints_fast_and_answers_503_in_time(procs, tmp_path, own_pg):
    import signal
    from concurrent.futures import ThreadPoolExecutor

    base = serve(procs, tmp_path, own_pg.url, MCATUNE_API_RESPONSE_TIMEOUT_S="3")
    sid = httpx.post(f"{base}/api/studies", json=body(), headers=AUTH, timeout=10).json()["id"]
    assert httpx.get(f"{base}/api/studies/{sid}", timeout=10).status_code == 200
    pids = _cluster_pids(own_pg)
    for pid in pids:  # the server stops answering, its TCP connections stay open
        os.kill(pid, signal.SIGSTOP)
    try:
        with ThreadPoolExecutor(1) as pool:
            t0 = time.monotonic()
            stalled = pool.submit(httpx.get, f"{base}/api/studies/{sid}", timeout=20)
            time.sleep(0.5)
            others = {p: httpx.get(base + p, timeout=5, follow_redirects=True) for p in
                      ("/api/tracks", "/api/mcas", "/dashboard/")}
            others_s = time.monotonic() - t0 - 0.5
            answer = stalled.result(timeout=20)
            answer_s = time.monotonic() - t0
        health = httpx.get(f"{base}/api/health", timeout=20)
    finally:
        for pid in pids:
            os.kill(pid, signal.SIGCONT)
    assert {p: r.status_code for p, r in others.items()} == dict.fromkeys(others, 200)
    assert others_s < 2.0, others_s
    assert answer.status_code == 503 and answer.headers["Retry-After"] == "5", answer.text
    assert "response_timeout_s" in answer.json()["message"] and 2.5 < answer_s < 10, answer_s
    assert health.status_code == 503
    deadline = time.monotonic() + 30
    while httpx.get(f"{base}/api/health", timeout=10).status_code != 200 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert httpx.get(f"{base}/api/studies/{sid}", timeout=10).status_code == 200


def test_list_pollers_share_one_store_read_and_see_this_servers_writes_at_once(db):
    # list_cache_s leaves room for a slow moment of the box: the 20 polls take about 0.1 s
    app = create_app(ApiSettings(db_url=db, token=TOKEN, list_cache_s=2.0))
    other = Store(db)  # a worker's writes come from another process's store
    with TestClient(app) as c:
        first = c.post("/api/studies", json=body(), headers=AUTH).json()["id"]
        assert c.get("/api/studies").json()["total"] == 1
        seen = statements(app.state.store.engine)
        other.create_study(*_study_fields(other, first))
        cached = [c.get("/api/studies").json()["total"] for _ in range(20)]
        assert cached == [1] * 20 and not seen  # 20 polls inside list_cache_s: no store read
        time.sleep(2.1)
        assert c.get("/api/studies").json()["total"] == 2  # after list_cache_s, the worker's change shows
        c.post("/api/studies", json=body(seed=2), headers=AUTH)
        assert c.get("/api/studies").json()["total"] == 3  # this server's own write: at once
    with TestClient(create_app(ApiSettings(db_url=db, token=TOKEN, list_cache_s=0))) as c:
        assert c.get("/api/studies").json()["total"] == 3
        other.create_study(*_study_fields(other, first))
        assert c.get("/api/studies").json()["total"] == 4  # list_cache_s = 0: no cache


def _study_fields(store: Store, like: str) -> tuple[dict, dict]:
    """The store fields and configuration of a copy of study ``like`` (a new row, as a worker's)."""
    row = store.get_study(like)
    fields = {k: row[k] for k in ("name", "mca", "scale", "preset", "track", "sampler", "seed", "budget")}
    return fields, row["config"]


# -- issue 29: faults and protocol, against running servers where the socket matters --------------
def _checkpointed(path: Path) -> bytes:
    """The file's bytes once its WAL is folded in (the rows then live in the main file)."""
    with sqlite3.connect(path) as conn:
        conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    return path.read_bytes()


def _first(base: str, path: str, status: int, timeout_s: float = 10.0) -> httpx.Response:
    """GET ``path`` until it answers ``status`` (bounded); the last answer."""
    deadline = time.monotonic() + timeout_s
    while True:
        r = httpx.get(base + path, timeout=10)
        if r.status_code == status or time.monotonic() > deadline:
            return r
        time.sleep(0.2)


def test_a_truncated_sqlite_file_put_back_is_served_again_without_a_restart(procs, tmp_path, db):
    base = serve(procs, tmp_path, db)
    for seed in range(5):
        r = httpx.post(f"{base}/api/studies", json=body(seed=seed), headers=AUTH, timeout=10)
        assert r.status_code == 202
    path = Path(db.removeprefix("sqlite:///"))
    saved = _checkpointed(path)
    os.truncate(path, 4096)
    broken = httpx.get(f"{base}/api/health", timeout=10)
    assert broken.status_code == 503 and "malformed" in broken.json()["database"], broken.text
    with open(path, "r+b") as f:  # put back in place (same inode): a fresh connection finds it sound
        f.write(saved)
    with sqlite3.connect(path) as conn:
        assert conn.execute("PRAGMA quick_check").fetchone() == ("ok",)
    healed = _first(base, "/api/health", 200)
    assert healed.status_code == 200 and healed.json()["status"] == "ok", healed.text
    assert httpx.get(f"{base}/api/studies", timeout=10).json()["total"] == 5
    assert httpx.post(f"{base}/api/studies", json=body(seed=9), headers=AUTH, timeout=10).status_code == 202


def _immutable(paths: list[Path], on: bool) -> bool:
    """``chattr +i`` / ``-i`` (root on ext4 here); False where the file system or user cannot."""
    r = subprocess.run(["chattr", "+i" if on else "-i", *map(str, paths)], capture_output=True)
    return r.returncode == 0


def test_health_proves_it_can_write_an_immutable_database_is_degraded(procs, tmp_path, db):
    base = serve(procs, tmp_path, db)
    assert httpx.post(f"{base}/api/studies", json=body(), headers=AUTH, timeout=10).status_code == 202
    path = Path(db.removeprefix("sqlite:///"))
    _checkpointed(path)
    files = sorted(path.parent.glob(path.name + "*"))  # the file, its WAL and shared-memory index
    if not _immutable(files, True):
        pytest.skip("chattr +i is not available here (needs root and a file system with the flag)")
    try:
        write = httpx.post(f"{base}/api/studies", json=body(seed=2), headers=AUTH, timeout=10)
        health = httpx.get(f"{base}/api/health", timeout=10)
    finally:
        _immutable(files, False)
    assert write.status_code == 503, write.text
    assert health.status_code == 503 and health.json()["status"] == "degraded", health.text
    assert "writes fail" in health.json()["database"], health.text
    healed = _first(base, "/api/health", 200)  # writable again: healthy without a restart
    assert healed.status_code == 200 and healed.json()["status"] == "ok", healed.text
    assert httpx.post(f"{base}/api/studies", json=body(seed=3), headers=AUTH, timeout=10).status_code == 202


HOLDER = ("import sqlite3, sys; c = sqlite3.connect(sys.argv[1]); c.execute('SELECT count(*) FROM study')"
          ".fetchall(); print('open', flush=True); sys.stdin.read()")
"""Another process with the database open (its WAL and shared-memory index stay in place)."""


def test_a_connection_that_failed_on_an_immutable_file_lets_go_of_it_at_once(tmp_path):
    """The failed statement's cursor is closed with its connection: with the garbage collector off,
    nothing opened while the file was immutable (its read-only shared-memory index, which every later
    connection of the process would share) outlives the failure."""
    path = tmp_path / "api.db"
    store = Store(f"sqlite:///{path}")
    store.close()
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(path)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    files = []
    gc.disable()
    try:
        assert holder.stdout.readline() == "open\n"
        files = sorted(tmp_path.glob("api.db*"))  # the file, its WAL and shared-memory index
        if not _immutable(files, True):
            pytest.skip("chattr +i is not available here (needs root and a file system with the flag)")
        with pytest.raises(StoreError, match="writes fail: attempt to write a readonly database"):
            store.check()  # opened read-only: the file is immutable
        _immutable(files, False)
        store.check()
    finally:
        gc.enable()
        _immutable(files, False)
        holder.communicate("", timeout=10)
        store.close()


def test_an_idempotency_key_reused_with_a_different_body_is_a_409(client):
    key = {"Idempotency-Key": "lab-pc-7f3a-0003", **AUTH}
    first = client.post("/api/studies", json=body(), headers=key)
    reordered = client.post("/api/studies", json=dict(reversed(list(body().items()))), headers=key)
    other = client.post("/api/studies", json=body(seed=2), headers=key)
    assert first.status_code == reordered.status_code == 202 and first.json()["id"] == reordered.json()["id"]
    assert other.status_code == 409, other.text
    assert other.json()["message"] == ("Idempotency-Key: key reused with a different request (it queued "
                                       f"study {first.json()['id']})"), other.text
    assert client.get("/api/studies").json()["total"] == 1


@pytest.mark.parametrize("cells, field", [({"mcas": ["ZyRo", "zyro"], "scales": [0.4]}, "mcas.1"),
                                          ({"mcas": ["ZyRo"], "scales": [0.4, 0.4]}, "scales.1")])
def test_a_sweep_refuses_duplicate_mcas_and_scales_like_duplicate_tracks(client, cells, field):
    r = client.post("/api/sweeps", json={"preset": "AT2", "budget": 20, "seed": 1, **cells}, headers=AUTH)
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith(f"{field}: ") and "listed twice" in r.json()["message"], r.text
    assert client.get("/api/studies").json()["total"] == 0


@pytest.mark.parametrize("ride", ["../../etc/passwd.csv", "/etc/passwd.csv", "rides\\\\lab.csv",
                                  ".hidden.csv", "a\\nb.csv", "lab ride.csv"])
@pytest.mark.parametrize("path", ["/api/studies", "/api/sweeps"])
def test_ride_names_that_look_like_paths_are_refused_naming_the_field(client, ride, path):
    cells = {"mca": "ZyRo"} if path == "/api/studies" else {"mcas": ["ZyRo"], "scales": [0.4]}
    rides = {"tracks": ["s-curve", ride], "tracks_csv": {ride: csv_text()}}
    r = client.post(path, json={"preset": "AT2", "budget": 20, "seed": 1, **cells, **rides}, headers=AUTH)
    assert r.status_code == 422, r.text
    message = r.json()["message"]
    assert message.startswith("body.tracks.1: a ride name uses letters, digits"), message
    assert client.get("/api/studies").json()["total"] == 0


def test_safe_ride_names_are_stored_and_exported_as_given(client):
    rides = {"tracks": ["s-curve", "Lab_ride-2.v1.csv"], "tracks_csv": {"Lab_ride-2.v1.csv": csv_text()}}
    r = client.post("/api/studies", json={**body(), **rides}, headers=AUTH)
    assert r.status_code == 202, r.text
    assert client.get(f"/api/studies/{r.json()['id']}").json()["config"]["tracks"] == rides["tracks"]


def test_every_parameter_of_every_mca_has_finite_limits_around_its_bounds():
    from mcas.registry import MCAS

    for spec in MCAS.values():
        for entry in spec.schema():
            if isinstance(entry["default"], bool):
                continue
            lo, hi = entry["limits"]
            where = f"{spec.name}.{entry['name']}"
            assert math.isfinite(lo) and math.isfinite(hi) and lo < hi, (where, lo, hi)
            assert lo <= entry["bounds"][0] <= entry["bounds"][1] <= hi, (where, entry["bounds"], lo, hi)
            assert lo <= entry["default"] <= hi, (where, entry["default"], lo, hi)


@pytest.mark.parametrize("over, field", [
    ({"space": {"q1": {"low": 1.0, "high": 1e308, "log": True}}}, "space.q1"),
    ({"params": {"gamma": 1e308}}, "params.gamma"),
    ({"params": {"r2": 1e12}}, "params.r2")])
def test_a_range_or_held_value_beyond_the_limits_is_a_422_naming_it(client, over, field):
    r = client.post("/api/studies", json={**body(), **over}, headers=AUTH)
    assert r.status_code == 422, r.text
    assert r.json()["message"].startswith(f"{field}: ") and "admissible range" in r.json()["message"], r.text


def _raw_request(port: int, head: bytes, body: bytes = b"") -> tuple[int, bytes]:
    """Send ``head`` (and ``body``) on a fresh loopback connection; (status, answer) read until close
    or 10 s (a server that stops reading mid-request closes; what it answered first is kept)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    try:
        try:
            s.sendall(head + body)
        except (BrokenPipeError, ConnectionResetError):
            pass
        answer = b""
        try:
            while b"\r\n\r\n" not in answer:
                chunk = s.recv(65536)
                if not chunk:
                    break
                answer += chunk
        except (ConnectionResetError, TimeoutError):
            pass
    finally:
        s.close()
    return (int(answer.split(b" ", 2)[1]) if answer.startswith(b"HTTP/1.1 ") else 0), answer


def test_headers_over_the_limit_answer_431_from_the_server(procs, tmp_path, db):
    base = serve(procs, tmp_path, db)
    port = int(base.rsplit(":", 1)[1])
    start = b"GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n"
    status, answer = _raw_request(port, start + b"X-Big: " + b"a" * (8 << 20) + b"\r\n\r\n")
    assert status == 431 and b"max_header_bytes" in answer, answer[:300]
    many = b"".join(b"X-Many-%d: %s\r\n" % (i, b"b" * 200) for i in range(200))  # 40 KB in small headers
    status, answer = _raw_request(port, start + many + b"\r\n")
    assert status == 431, answer[:300]
    status, answer = _raw_request(port, start + b"X-Fine: " + b"c" * 20_000 + b"\r\n\r\n")
    assert status == 200, answer[:300]
    csv = csv_text(8000).encode()  # a large body in the same packet as its small head is no header
    post = (b"POST /api/simulate HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Type: "
            b"application/json\r\nAuthorization: Bearer " + TOKEN.encode() + b"\r\n"
            b"Content-Length: %d\r\n\r\n")
    payload = b'{"mca": "ZyRo", "scale": 0.4, "track_csv": ' + json_text(csv) + b"}"
    status, answer = _raw_request(port, post % len(payload), payload)
    assert status == 200, answer[:300]
    limits = httpx.get(f"{base}/api/health", timeout=10).json()["assumptions"]
    assert any("32768 bytes (431 beyond; max_header_bytes)" in a for a in limits), limits


def json_text(raw: bytes) -> bytes:
    import json

    return json.dumps(raw.decode()).encode()


def test_headers_over_the_limit_answer_431_in_the_app(client):
    r = client.get("/api/health", headers={"X-Big": "a" * 40_000})
    assert r.status_code == 431 and "max_header_bytes" in r.json()["message"], r.text
    assert client.get("/api/health", headers={"X-Fine": "a" * 20_000}).status_code == 200


def _worker(tmp_path: Path, db: str, *extra: str) -> subprocess.Popen:
    env = _env()
    env.pop("MCATUNE_DB", None)
    return subprocess.Popen([os.sys.executable, "-m", "service.cli", "worker", "--once", "--db", db, *extra],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_worker_started_before_its_database_waits_for_it(tmp_path):
    db = f"sqlite:///{tmp_path / 'later.db'}"
    worker = _worker(tmp_path, db)
    try:
        first = worker.stderr.readline()  # the worker has looked for the file (and, before, given up)
        Store(db).close()  # what `mcatune serve` does first: create and migrate
        out, err = worker.communicate(timeout=120)
    finally:
        worker.kill()
    assert worker.returncode == 0, first + err
    assert "waiting up to 60 s for the study database" in first and "; --wait-db)" in first, first
    assert "the queue is empty" in err, err


def test_a_worker_waits_a_bounded_time_then_exits_2(tmp_path):
    db = f"sqlite:///{tmp_path / 'never.db'}"
    t0 = time.monotonic()
    worker = _worker(tmp_path, db, "--wait-db", "1")
    try:
        out, err = worker.communicate(timeout=120)
    finally:
        worker.kill()
    assert worker.returncode == 2 and time.monotonic() - t0 < 60, err
    assert err.strip().splitlines()[-1].startswith("mcatune: error: --db: ") and "no such file" in err, err
    assert not (tmp_path / "never.db").exists()


BLAS_REPORT = """
import json, sys
from service.cli import main
code = main(["simulate", "--mca", "ZyRo", "--scale", "0.4", "--json"])
from threadpoolctl import threadpool_info
pools = [(p["internal_api"], p["num_threads"]) for p in threadpool_info() if p["user_api"] == "blas"]
print(json.dumps(pools), file=sys.stderr)
sys.exit(code)
"""


def test_a_cli_process_runs_blas_single_threaded():
    env = {k: v for k, v in _env().items() if not k.endswith(("_NUM_THREADS", "_MAXIMUM_THREADS"))}
    p = subprocess.run([os.sys.executable, "-c", BLAS_REPORT], env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    import json

    pools = json.loads(p.stderr.strip().splitlines()[-1])
    assert pools and all(n == 1 for _, n in pools), pools
