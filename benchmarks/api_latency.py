"""REST API latency on loopback: p50/p99 of GET /api/studies/{id} and POST /api/simulate.

Starts a real ``mcatune serve`` (uvicorn) on a free 127.0.0.1 port over a fresh SQLite file
holding one finished ZyRo study, then runs a bounded closed-loop load from this process
(httpx.AsyncClient, one connection per client): ``--get-clients`` concurrent clients
(default 50) × ``--get-requests`` each, then ``--sim-clients`` (default 4) × ``--sim-requests``
simulations. Prints one JSON object. Only loopback traffic; every loop is bounded.

    python benchmarks/api_latency.py [--get-clients 50] [--get-requests 40]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TOKEN = "benchmark-token-0123456789"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def seed_study(db: str) -> str:
    """One finished ZyRo study (budget 8), so the GET returns a best trial with its parameters."""
    sys.path.insert(0, str(ROOT))
    from studies.config import Study
    from studies.runner import run_study
    from studies.store import Store

    store = Store(db)
    cfg = Study(mca="ZyRo", preset="AT2", budget=8, seed=1)
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    run_study(store, sid)
    return sid


async def closed_loop(base: str, clients: int, requests: int, call, interval: float = 0.0
                      ) -> tuple[np.ndarray, float, int]:
    """Latencies (s) of clients × requests calls, each client sequential; wall time; non-2xx count.

    ``interval`` > 0: each client starts a request every ``interval`` s (a dashboard polling a
    study), at a random phase; 0: back to back (saturation, latency = clients / throughput).
    """
    lat: list[float] = []
    errors = 0
    rng = np.random.default_rng(0)

    async def client() -> None:
        nonlocal errors
        async with httpx.AsyncClient(base_url=base, timeout=60, limits=httpx.Limits(max_connections=1)) as c:
            await call(c)  # untimed: opens this client's keep-alive connection
            next_at = time.perf_counter() + interval * rng.random()
            for _ in range(requests):
                if interval:
                    await asyncio.sleep(max(0.0, next_at - time.perf_counter()))
                    next_at += interval
                t0 = time.perf_counter()
                r = await call(c)
                lat.append(time.perf_counter() - t0)
                errors += r.status_code >= 300

    t0 = time.perf_counter()
    await asyncio.gather(*(client() for _ in range(clients)))
    return np.array(lat), time.perf_counter() - t0, errors


def summary(lat: np.ndarray, wall: float, errors: int, clients: int) -> dict:
    ms = lat * 1e3
    return {"clients": clients, "requests": int(lat.size), "errors": errors,
            "p50_ms": round(float(np.percentile(ms, 50)), 2),
            "p90_ms": round(float(np.percentile(ms, 90)), 2),
            "p99_ms": round(float(np.percentile(ms, 99)), 2), "max_ms": round(float(ms.max()), 2),
            "throughput_rps": round(lat.size / wall, 1)}


async def run(args: argparse.Namespace, base: str, sid: str) -> dict:
    auth = {"Authorization": f"Bearer {TOKEN}"}
    # warm-up: first simulate builds caches; first GET opens the pool
    async with httpx.AsyncClient(base_url=base, timeout=60) as c:
        await c.get(f"/api/studies/{sid}")
        await c.post("/api/simulate", json={"mca": "ZyRo"}, headers=auth)
    def get_study(c):
        return c.get(f"/api/studies/{sid}")

    def simulate(c):
        return c.post("/api/simulate", json={"mca": "ZyRo", "scale": 0.4}, headers=auth)

    paced = await closed_loop(base, args.get_clients, args.get_requests, get_study, args.interval)
    saturated = await closed_loop(base, args.get_clients, args.get_requests, get_study)
    sim = await closed_loop(base, args.sim_clients, args.sim_requests, simulate)
    return {"get_study_paced": {**summary(*paced, args.get_clients), "interval_s": args.interval},
            "get_study_back_to_back": summary(*saturated, args.get_clients),
            "simulate_zyro_back_to_back": summary(*sim, args.sim_clients)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--get-clients", type=int, default=50)
    p.add_argument("--get-requests", type=int, default=20, help="requests per GET client")
    p.add_argument("--interval", type=float, default=1.0,
                   help="paced GET: seconds between one client's requests (default 1: 50 req/s offered)")
    p.add_argument("--sim-clients", type=int, default=4)
    p.add_argument("--sim-requests", type=int, default=10, help="requests per simulate client")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        db = f"sqlite:///{Path(tmp) / 'bench.db'}"
        sid = seed_study(db)
        port = free_port()
        env = {**os.environ, "MCATUNE_TOKEN": TOKEN, "PYTHONPATH": str(ROOT)}
        server = subprocess.Popen([sys.executable, "-m", "service.cli", "serve", "--port", str(port),
                                   "--db", db], env=env, cwd=tmp, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        base = f"http://127.0.0.1:{port}"
        try:
            for _ in range(600):
                try:
                    if httpx.get(f"{base}/api/health", timeout=1).status_code == 200:
                        break
                except httpx.TransportError:
                    time.sleep(0.1)
            results = asyncio.run(run(args, base, sid))
        finally:
            server.terminate()
            server.wait(10)
    results["machine"] = {"cpus": os.cpu_count(), "python": platform.python_version(),
                          "platform": platform.platform(), "server": "uvicorn, 1 process, SQLite WAL",
                          "load_average_1min": os.getloadavg()[0],
                          "client": "httpx.AsyncClient in one process on the same machine"}
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
