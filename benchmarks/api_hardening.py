"""Open reads and idle event streams against a real ``mcatune serve`` on loopback; prints JSON.

Two measurements, each on a fresh SQLite file and a fresh server started from ``--source``
(a source tree; default this one, so the base commit can be measured side by side):

* ``list``: ``--studies`` (250) stored studies, each carrying a ``--csv-kb`` (250) KB track CSV in
  its configuration; ``--clients`` (20) concurrent clients (``--client raw``: keep-alive sockets,
  the default; ``httpx``: httpx clients), ``--requests`` (50) each, back to
  back, ``GET /api/studies?limit=1`` (what the dashboard polls): p50/p99/max latency, non-2xx
  answers, requests per second and the server's CPU time per request (``/proc/<pid>/stat``: what
  bounds the back-to-back latency, p50 ≈ clients × CPU per request), the server's RSS before and
  after (``/proc/<pid>/status`` VmRSS); then the same
  clients polling every ``--interval`` s (1 s; the dashboard polls every 3 s).
* ``streams``: ``--streams`` (1000) idle event streams opened on one queued study (raw sockets
  from 127.0.0.2.., ``--per-source`` (50) each, under the per-client cap), then ``--probes`` (50)
  sequential authenticated ``GET /api/studies/{id}``: p50/p99/max latency and their status codes,
  against the same probes before any stream was opened (a control on a shared machine).

    python benchmarks/api_hardening.py [--source DIR] [--studies 250] [--streams 1000]

Only loopback traffic; every loop is bounded.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import socket
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np
from provenance import stamp

ROOT = Path(__file__).resolve().parents[1]
TOKEN = "benchmark-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def csv_text(kb: int) -> str:
    rows, i = ["t[s],f_y[m/s^2],omega_x[rad/s]"], 0
    while sum(len(r) + 1 for r in rows) < kb * 1000:
        rows.append(f"{i * 0.0125:.4f},{math.sin(i / 40):.6f},{math.cos(i / 90) * 0.1:.6f}")
        i += 1
    return "\n".join(rows) + "\n"


def seed(source: Path, db: str, n: int, kb: int) -> None:
    """``n`` queued studies whose stored configuration carries a ``kb`` KB CSV (the store's own API)."""
    code = f"""
import sys
sys.path.insert(0, {str(source)!r})
from studies.store import Store
store = Store({db!r})
csv = sys.stdin.read()
for i in range({n}):
    store.create_study({{"mca": "ZyRo", "preset": "AT2", "track": "upload.csv", "sampler": "tpe",
                        "budget": 400, "batch_size": 1, "name": f"bench-{{i}}", "scale": 0.4}},
                       {{"mca": "ZyRo", "track": "upload.csv", "track_csv": csv, "budget": 400}})
"""
    subprocess.run([sys.executable, "-c", code], input=csv_text(kb), text=True, check=True)


class Server:
    def __init__(self, source: Path, db: str, tmp: Path, *extra: str) -> None:
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "MCATUNE_TOKEN": TOKEN, "PYTHONPATH": str(source)}
        self.log = open(tmp / f"serve-{self.port}.log", "w")
        self.proc = subprocess.Popen([sys.executable, "-m", "service.cli", "serve", "--port", str(self.port),
                                      "--db", db, *extra], cwd=tmp, env=env, stdout=self.log,
                                     stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 300  # a loaded shared machine starts slowly
        while time.monotonic() < deadline and self.proc.poll() is None:
            try:
                if httpx.get(f"{self.base}/api/health", timeout=5).status_code == 200:
                    return
            except httpx.TransportError:
                time.sleep(0.2)
        raise RuntimeError(f"server did not start: {(tmp / f'serve-{self.port}.log').read_text()}")

    def rss_mb(self) -> float:
        for line in Path(f"/proc/{self.proc.pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
        return float("nan")

    def cpu_s(self) -> float:
        """The server process's user + system CPU time so far (``/proc/<pid>/stat``)."""
        fields = Path(f"/proc/{self.proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()


def stats(lat: list[float]) -> dict[str, float]:
    a = np.asarray(lat) * 1000
    return {"p50_ms": round(float(np.percentile(a, 50)), 2), "p99_ms": round(float(np.percentile(a, 99)), 2),
            "max_ms": round(float(a.max()), 2), "n": int(a.size)}


class RawClient:
    """A keep-alive HTTP/1.1 GET over one socket, parsing only the status and Content-Length: a load
    generator whose own CPU time per request (~0.05 ms) is small beside the server's, unlike an
    httpx client (~2 ms in this process), so the clients measure the server and not themselves."""

    def __init__(self, base: str) -> None:
        host, port = base.removeprefix("http://").split(":")
        self.host, self.port, self.sock = host, int(port), None

    def get(self, path: str) -> int:
        if self.sock is None:
            self.sock = socket.create_connection((self.host, self.port), timeout=60)
            self.buf = b""
        self.sock.sendall(f"GET {path} HTTP/1.1\r\nHost: {self.host}\r\n\r\n".encode())
        while b"\r\n\r\n" not in self.buf:
            self.buf += self._recv()
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        lines = head.split(b"\r\n")
        length = next(int(v) for k, _, v in (h.partition(b":") for h in lines[1:])
                      if k.strip().lower() == b"content-length")
        while len(self.buf) < length:
            self.buf += self._recv()
        self.buf = self.buf[length:]
        if any(h.lower().startswith(b"connection: close") for h in lines[1:]):
            self.close()
        return int(lines[0].split()[1])

    def _recv(self) -> bytes:
        data = self.sock.recv(65536)
        if not data:
            raise ConnectionError("server closed the connection")
        return data

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None


def bench_list(source: Path, tmp: Path, args) -> dict:
    db = f"sqlite:///{tmp / 'list.db'}"
    seed(source, db, args.studies, args.csv_kb)
    srv = Server(source, db, tmp)
    try:
        with httpx.Client(timeout=30) as c:  # warm-up: imports, first queries
            for _ in range(3):
                c.get(f"{srv.base}/api/studies", params={"limit": 1})
        rss0 = srv.rss_mb()

        def client(interval: float) -> tuple[list[float], int]:
            lat, bad = [], 0
            c = RawClient(srv.base) if args.client == "raw" else httpx.Client(base_url=srv.base, timeout=60)
            try:
                time.sleep(interval * random.random())  # polling clients start at random phases
                for _ in range(args.requests):
                    t0 = time.perf_counter()
                    r = c.get("/api/studies?limit=1")
                    lat.append(time.perf_counter() - t0)
                    bad += (r if args.client == "raw" else r.status_code) != 200
                    time.sleep(max(0.0, interval - (time.perf_counter() - t0)))
            finally:
                c.close()
            return lat, bad

        t0, cpu0, own0 = time.perf_counter(), srv.cpu_s(), time.process_time()
        with ThreadPoolExecutor(args.clients) as pool:
            results = list(pool.map(client, [0.0] * args.clients))
        wall, cpu, own = time.perf_counter() - t0, srv.cpu_s() - cpu0, time.process_time() - own0
        with ThreadPoolExecutor(args.clients) as pool:
            polled = list(pool.map(client, [args.interval] * args.clients))
        rss1 = srv.rss_mb()
        with httpx.Client(timeout=60) as c:
            total = c.get(f"{srv.base}/api/studies", params={"limit": 1}).json()["total"]
            t1 = time.perf_counter()
            table = c.get(f"{srv.base}/api/table")
            table_s = time.perf_counter() - t1
        lat = [x for r in results for x in r[0]]
        return {"studies": total, "csv_kb": args.csv_kb, "clients": args.clients, **stats(lat),
                "non_200": sum(r[1] for r in results), "wall_s": round(wall, 2),
                "requests_per_s": round(len(lat) / wall, 1),
                "server_cpu_ms_per_request": round(cpu / len(lat) * 1000, 2),
                "client": args.client, "client_cpu_ms_per_request": round(own / len(lat) * 1000, 2),
                "polling": {"interval_s": args.interval, **stats([x for r in polled for x in r[0]]),
                            "non_200": sum(r[1] for r in polled)},
                "rss_before_mb": round(rss0, 1), "rss_after_mb": round(rss1, 1),
                "rss_growth_mb": round(rss1 - rss0, 1), "table_status": table.status_code,
                "table_ms": round(table_s * 1000, 1)}
    finally:
        srv.stop()


def probe(srv: Server, sid: str, n: int) -> tuple[list[float], dict[str, int]]:
    """``n`` sequential authenticated GETs of the study, 50 ms apart: latencies and status counts."""
    lat, codes = [], {}
    with httpx.Client(timeout=30) as c:
        for _ in range(n):
            t0 = time.perf_counter()
            try:
                code = str(c.get(f"{srv.base}/api/studies/{sid}", headers=AUTH).status_code)
            except httpx.TransportError as exc:
                code = type(exc).__name__
            lat.append(time.perf_counter() - t0)
            codes[code] = codes.get(code, 0) + 1
            time.sleep(0.05)
    return lat, codes


def bench_streams(source: Path, tmp: Path, args) -> dict:
    db = f"sqlite:///{tmp / 'streams.db'}"
    seed(source, db, 1, 1)
    srv = Server(source, db, tmp)
    socks: list[socket.socket] = []
    try:
        sid = httpx.get(f"{srv.base}/api/studies").json()["studies"][0]["id"]
        before, _ = probe(srv, sid, args.probes)
        statuses: dict[str, int] = {}
        for i in range(args.streams):
            source_ip = f"127.0.0.{2 + i // args.per_source}"
            try:
                s = socket.create_connection(("127.0.0.1", srv.port), timeout=10,
                                             source_address=(source_ip, 0))
                s.sendall(f"GET /api/studies/{sid}/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode())
                head = s.recv(4096).split(b"\r\n", 1)[0].decode(errors="replace")
                code = head.split()[1] if len(head.split()) > 1 else "closed"
            except OSError as exc:
                code = type(exc).__name__
                s = None
            statuses[code] = statuses.get(code, 0) + 1
            if s is not None:
                socks.append(s)
        time.sleep(2.0)  # the streams settle into idling (one poll period and more)
        lat, codes = probe(srv, sid, args.probes)
        return {"streams_requested": args.streams, "stream_answers": statuses,
                "probe_without_streams": stats(before), "probe": stats(lat), "probe_status": codes,
                "rss_mb": round(srv.rss_mb(), 1)}
    finally:
        for s in socks:
            s.close()
        srv.stop()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", type=Path, default=ROOT,
                    help="source tree the server runs (default: this one)")
    ap.add_argument("--studies", type=int, default=250)
    ap.add_argument("--csv-kb", type=int, default=250)
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--requests", type=int, default=50)
    ap.add_argument("--interval", type=float, default=1.0,
                    help="second list run: each client polls every INTERVAL s (the dashboard: 3 s)")
    ap.add_argument("--streams", type=int, default=1000)
    ap.add_argument("--per-source", type=int, default=50)
    ap.add_argument("--probes", type=int, default=50)
    ap.add_argument("--only", choices=("list", "streams"), default=None)
    ap.add_argument("--client", choices=("raw", "httpx"), default="raw",
                    help="list clients: keep-alive sockets (default) or httpx clients")
    args = ap.parse_args()
    out = {"source": str(args.source),
           "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                       "load_avg": os.getloadavg()}}
    with tempfile.TemporaryDirectory() as d:
        for part, run in (("list", bench_list), ("streams", bench_streams)):
            if args.only in (None, part):
                try:
                    out[part] = run(args.source.resolve(), Path(d), args)
                except RuntimeError as exc:  # report the part that could not run, go on with the next
                    out[part] = {"error": str(exc)[:500]}
    print(json.dumps(stamp(out), indent=2))


if __name__ == "__main__":
    main()
