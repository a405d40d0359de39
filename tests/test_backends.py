"""Evaluation backends: sequential == process pool == Ray for one seed; failures come back as failed."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from tuner.backends import (
    BackendError,
    ProcessPoolBackend,
    RayBackend,
    SequentialBackend,
    chunk_size,
    chunked,
    make_backend,
)
from tuner.cost import TuningProblem
from tuner.presets import load_tuning_preset
from tuner.space import Param, SearchSpace
from tuner.tuning import tune

ray = pytest.importorskip("ray")

BUDGET, BATCH = 12, 4


@pytest.fixture(scope="module")
def ray_cluster():
    """ONE local Ray cluster for the whole module, shut down at its end."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def problem() -> TuningProblem:
    return load_tuning_preset("clrn", "AT2").problem()


@pytest.fixture(scope="module")
def reference(problem):
    return tune(problem, "mvmo", BUDGET, batch_size=BATCH, backend=SequentialBackend(), seed=11)


def _signature(result):
    return [(t.number, t.evaluation.params, t.evaluation.cost, t.evaluation.MF) for t in result.trials]


def test_chunk_size_is_ceil_n_over_four_workers():
    assert chunk_size(100, 2) == 13 and chunk_size(8, 2) == 1 and chunk_size(0, 3) == 1
    assert chunked(list(range(5)), 2) == [[0, 1], [2, 3], [4]]


def test_bad_backend_settings_name_the_field():
    with pytest.raises(BackendError, match="workers"):
        ProcessPoolBackend(0)
    with pytest.raises(BackendError, match="backend"):
        make_backend("threads")


def test_process_pool_equals_sequential(problem, reference):
    with ProcessPoolBackend(2) as backend:
        result = tune(problem, "mvmo", BUDGET, batch_size=BATCH, backend=backend, seed=11)
    assert _signature(result) == _signature(reference)
    assert result.backend.startswith("process")


def test_ray_equals_sequential(ray_cluster, problem, reference):
    with RayBackend(2) as backend:
        result = tune(problem, "mvmo", BUDGET, batch_size=BATCH, backend=backend, seed=11)
    assert _signature(result) == _signature(reference)
    assert ray.is_initialized()  # a cluster the backend did not start stays up


def test_map_keeps_input_order(ray_cluster, problem):
    params = [{"hp_omega_n": w, "hp_zeta": 0.7, "hp_omega_b": 0.1, "lp_omega_n": 2.0}
              for w in (0.1, 0.5, 1.0, 2.0, 4.0, 8.0, 0.2)]
    seq = SequentialBackend().map(problem, params)
    with RayBackend(2) as rb:
        assert [e.cost for e in rb.map(problem, params)] == [e.cost for e in seq]
    with ProcessPoolBackend(2) as pb:
        assert [e.cost for e in pb.map(problem, params)] == [e.cost for e in seq]
    assert len({e.cost for e in seq}) == len(params)


def test_map_many_keeps_item_order_across_problems(ray_cluster, problem):
    """Several problems (e.g. the rides of a ride set) in one call: each item scored on its own problem."""
    import dataclasses

    problems = (problem, dataclasses.replace(problem, track="corner"))
    params = {"hp_omega_n": 0.5, "hp_zeta": 0.7, "hp_omega_b": 0.1, "lp_omega_n": 2.0}
    items = [(i % 2, {**params, "hp_omega_n": w}) for i, w in enumerate((0.1, 0.5, 1.0, 2.0, 4.0))]
    seq = [e.cost for e in SequentialBackend().map_many(problems, items)]
    assert seq == [SequentialBackend().map(problems[i], [p])[0].cost for i, p in items]
    for backend in (RayBackend(2), ProcessPoolBackend(2)):
        with backend:
            assert [e.cost for e in backend.map_many(problems, items)] == seq


def test_worker_side_evaluation_error_is_a_failed_result(ray_cluster):
    space = SearchSpace((Param("q1", -10.0, 10.0),))
    problem = TuningProblem("zyro", space, criteria="zyro-AT2")
    params = [{"q1": -1.0}, {"q1": 5.0}]
    with RayBackend(2) as rb:
        evs = rb.map(problem, params)
    assert evs[0].status == "failed" and "q1" in evs[0].error
    assert evs[1].status == "ok"


@pytest.mark.parametrize("kind", ["process", "ray"])
def test_worker_crash_outside_evaluate_fails_the_chunk(ray_cluster, problem, kind):
    params = [{"hp_omega_n": 1.0, "hp_zeta": 0.7, "hp_omega_b": 0.1, "lp_omega_n": 2.0}] * 3
    # a bad BLAS-thread setting makes the worker task itself raise before any evaluation
    backend = ProcessPoolBackend(2, blas_threads="bogus") if kind == "process" \
        else RayBackend(2, blas_threads="bogus")
    with backend:
        evs = backend.map(problem, params)
    assert [e.status for e in evs] == ["failed"] * 3
    assert all("worker error" in e.error and "TypeError" in e.error for e in evs)


def test_sigterm_stops_a_ray_worker_and_hands_its_study_back(ray_cluster, tmp_path):
    """ray.init installs a SIGTERM handler that calls sys.exit; the backend keeps the CLI's, so a
    worker on the Ray backend stopped by kill still hands its study back to the queue (exit 130)."""
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    from studies.config import Study
    from studies.store import Store

    db = f"sqlite:///{tmp_path / 'ray.db'}"
    store = Store(db)
    cfg = Study.submit({"mca": "zyro", "preset": "AT2", "budget": 400, "seed": 3,
                                    "batch_size": 2})
    sid = store.create_study(cfg.store_fields(), cfg.as_dict())
    address = ray.get_runtime_context().gcs_address  # the module's cluster: no second one
    proc = subprocess.Popen([sys.executable, "-m", "service.cli", "worker", "--once", "--backend", "ray",
                             "--workers", "2", "--ray-address", address, "--name", "rw", "--db", db],
                            env={**os.environ, "PYTHONUNBUFFERED": "1"}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while store.n_trials(sid) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert store.n_trials(sid) >= 2, proc.communicate(timeout=60)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert json.loads(out.splitlines()[-1])["status"] == "released"
    assert "back in the queue" in err and "Traceback" not in err
    s = store.get_study(sid)
    assert s["status"] == "queued" and s["job"]["state"] == "queued" and s["n_trials"] < 400


def test_an_interrupt_inside_compiled_code_stops_the_run_instead_of_failing_the_trial(problem, monkeypatch):
    """Ctrl-C/SIGTERM landing as a numba dispatcher returns comes out as ``SystemError`` caused by the
    KeyboardInterrupt; stored as a failed trial it made a resumed study differ from an uninterrupted one."""
    import tuner.cost as cost

    def interrupted(*args, **kw):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as stop:
            raise SystemError("CPUDispatcher returned a result with an exception set") from stop

    params = problem.space.from_unit([0.5] * problem.space.dim)
    assert cost.evaluate(problem, params).status == "ok"
    monkeypatch.setattr(cost, "simulate_ride", interrupted)
    with pytest.raises(KeyboardInterrupt):
        cost.evaluate(problem, params)
    with pytest.raises(KeyboardInterrupt):
        SequentialBackend().map(problem, [params])
    monkeypatch.setattr(cost, "simulate_ride", lambda *a, **k: (_ for _ in ()).throw(SystemError("real")))
    assert cost.evaluate(problem, params).error == "SystemError: real"  # a real failure stays a failed trial


def test_blas_threads_are_limited_inside_a_chunk_and_restored_after():
    from threadpoolctl import threadpool_info

    from tuner.backends import _evaluating

    before = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    for _ in range(2):  # the second context reuses the one scan of the loaded libraries
        with _evaluating(1):
            assert {p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"} == {1}
        assert [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"] == before


ALLOCATOR_PROBE = """
import sys, numpy as np
if sys.argv[1] == "keep":
    from tuner.allocator import keep_freed_memory
    assert keep_freed_memory()
def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20
a = np.ones(20 * 2**20 // 8)            # 20 MB, every page touched
held = rss_mb()
del a
print(held - rss_mb())                  # MB given back to the system when it was freed
"""


@pytest.mark.skipif(not Path("/proc/self/statm").exists() or platform.libc_ver()[0] != "glibc",
                    reason="glibc on Linux only")
def test_an_evaluating_process_keeps_freed_memory_for_the_next_evaluation():
    """glibc's default hands a freed 20 MB block straight back (an mmap); with the fixed thresholds
    of ``keep_freed_memory`` it stays in the heap for the next evaluation's arrays."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    given_back = {how: float(subprocess.run([sys.executable, "-c", ALLOCATOR_PROBE, how], env=env, check=True,
                                            capture_output=True, text=True).stdout)
                  for how in ("default", "keep")}
    assert given_back["default"] > 15 and given_back["keep"] < 1, given_back


def test_a_dead_pool_worker_fails_its_chunk_and_the_next_map_starts_a_fresh_pool(problem):
    params = [{"hp_omega_n": w, "hp_zeta": 0.7, "hp_omega_b": 0.1, "lp_omega_n": 2.0}
              for w in (0.5, 1.0, 2.0)]
    seq = [e.cost for e in SequentialBackend().map(problem, params)]
    with ProcessPoolBackend(2) as pb:
        assert [e.cost for e in pb.map(problem, params)] == seq
        victim = pb._pool[0].process
        victim.kill()
        victim.join()
        evs = pb.map(problem, params)
        assert any(e.status == "failed" for e in evs)
        assert all("worker error" in e.error and "BrokenProcessPool" in e.error
                   for e in evs if e.status == "failed")
        assert pb._pool is None  # closed: the next map starts fresh workers
        assert [e.cost for e in pb.map(problem, params)] == seq
