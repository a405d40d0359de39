"""Evaluation backends: one interface, sequential / local process pool / Ray (SPEC §7).

``Backend.map(problem, params_list)`` returns one :class:`~tuner.cost.Evaluation` per
parameter set, in input order.  Workers run the pure :func:`evaluate_chunk`; only the
driver keeps results.  Work goes out in chunks of :func:`chunk_size` parameter sets,
ceil(n / (CHUNKS_PER_WORKER·workers)), so per-task overhead stays small while the
load still balances.  A chunk that fails as a whole (a crashed worker, an unpicklable
result) comes back as failed evaluations carrying the reason; ``map`` never raises for
an evaluation problem.

Each evaluation is single-threaded in BLAS (``blas_threads``, default 1, via
threadpoolctl): the MCAs work on tiny matrices, where OpenBLAS threading only costs
(measured here: a 7×7 ``scipy.linalg.expm`` takes 8 ms with the default threads on a
loaded 2-core machine against 15 µs single-threaded).
"""

from __future__ import annotations

import functools
import math
import os
import signal
import threading
from abc import ABC, abstractmethod
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from mcas.errors import McatuneError
from tuner.allocator import keep_freed_memory
from tuner.cost import Evaluation, TuningProblem, evaluate, failed_evaluation, interrupt_behind

CHUNKS_PER_WORKER = 4
"""Chunks handed to each worker per ``map`` call (chunk size = ceil(n / (4·workers)))."""

DEFAULT_BLAS_THREADS = 1
"""BLAS threads per evaluation (None = leave the library default)."""

BACKEND_NAMES = ("sequential", "process", "ray")


class BackendError(McatuneError):
    """Bad backend configuration; the message names the field."""


def chunk_size(n: int, workers: int, chunks_per_worker: int = CHUNKS_PER_WORKER) -> int:
    """ceil(n / (chunks_per_worker·workers)), at least 1."""
    return max(1, math.ceil(n / (chunks_per_worker * max(1, workers))))


def chunked(items: Sequence[Any], size: int) -> list[list[Any]]:
    """Consecutive chunks of ``size`` items (the last one shorter)."""
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


@functools.cache
def _threadpools() -> Any:
    """The process's BLAS/OpenMP thread pools, found once (threadpoolctl scans the loaded shared
    libraries, ~10 ms: per batch that was a third of a fast MCA's evaluation time)."""
    import scipy.linalg  # noqa: F401 - its BLAS is loaded before the scan
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _evaluating(threads: int | None) -> Any:
    """The settings of a process while it evaluates: glibc keeps freed memory (``keep_freed_memory``,
    once per process) and a threadpoolctl context limits BLAS threads (no-op when ``threads`` is None)."""
    from contextlib import nullcontext

    keep_freed_memory()
    if threads is None:
        return nullcontext()
    return _threadpools().limit(limits=threads, user_api="blas")


def evaluate_chunk(problem: TuningProblem, params_chunk: Sequence[Mapping[str, Any]],
                   blas_threads: int | None = DEFAULT_BLAS_THREADS) -> list[Evaluation]:
    """The worker task: evaluate a chunk in order (top-level, so spawn-safe and Ray-serialisable)."""
    with _evaluating(blas_threads):
        return [evaluate(problem, p) for p in params_chunk]


def evaluate_indexed_chunk(problems: Sequence[TuningProblem], items: Sequence[tuple[int, Mapping[str, Any]]],
                           blas_threads: int | None = DEFAULT_BLAS_THREADS) -> list[Evaluation]:
    """The worker task of :meth:`Backend.map_many`: evaluate ``problems[i]`` at ``params`` for each
    ``(i, params)`` of ``items``, in order (e.g. one parameter set on several rides)."""
    with _evaluating(blas_threads):
        return [evaluate(problems[i], p) for i, p in items]


def _failed_chunk(chunk: Sequence[Mapping[str, Any]], exc: BaseException) -> list[Evaluation]:
    """Every evaluation of ``chunk`` failed with ``exc``; an interrupt behind it is raised instead."""
    interrupt = interrupt_behind(exc)
    if interrupt is not None:
        raise interrupt from None
    return [failed_evaluation(p, f"worker error: {type(exc).__name__}: {exc}") for p in chunk]


def check_workers(workers: Any) -> int:
    """The one rule on a worker count (every backend, the CLI's ``--workers``): a positive integer."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise BackendError(f"must be a positive integer, got {workers!r}", field="workers")
    return workers


class Backend(ABC):
    """Maps a tuning problem over parameter sets; a context manager (``close`` on exit)."""

    name = "abstract"
    workers: int = 1

    @abstractmethod
    def map(self, problem: TuningProblem, params_list: Sequence[Mapping[str, Any]]) -> list[Evaluation]:
        """One evaluation per parameter set, in input order."""

    def map_many(self, problems: Sequence[TuningProblem],
                 items: Sequence[tuple[int, Mapping[str, Any]]]) -> list[Evaluation]:
        """One evaluation of ``problems[i]`` at ``params`` per ``(i, params)`` item, in input order;
        here in the calling process (the pool and Ray backends spread the items over their workers)."""
        items = [(i, dict(p)) for i, p in items]
        try:
            return evaluate_indexed_chunk(tuple(problems), items, getattr(self, "blas_threads",
                                                                          DEFAULT_BLAS_THREADS))
        except Exception as exc:  # noqa: BLE001 - report, never raise
            return _failed_chunk([p for _, p in items], exc)

    def close(self) -> None:  # noqa: B027 - optional hook: backends without workers hold nothing
        """Release workers (idempotent)."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def describe(self) -> str:
        return f"{self.name} ({self.workers} worker{'s' if self.workers != 1 else ''})"


class SequentialBackend(Backend):
    """Evaluates in the calling process, one parameter set after the other."""

    name = "sequential"

    def __init__(self, blas_threads: int | None = DEFAULT_BLAS_THREADS) -> None:
        self.workers = 1
        self.blas_threads = blas_threads

    def map(self, problem: TuningProblem, params_list: Sequence[Mapping[str, Any]]) -> list[Evaluation]:
        try:
            return evaluate_chunk(problem, params_list, self.blas_threads)
        except Exception as exc:  # noqa: BLE001 - e.g. threadpoolctl missing: report, never raise
            return _failed_chunk(params_list, exc)


def _ignore_interrupts() -> None:
    """Pool-worker initializer: ignore Ctrl-C (the terminal sends it to the whole process group;
    the parent stops the run), then let through the SIGINT blocked since the spawn."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextmanager
def _spawn_ignoring_interrupts() -> Iterator[None]:
    """Spawn workers with SIGINT blocked, so a Ctrl-C during their start-up, before the
    initializer runs, stays pending and is then discarded instead of printing a traceback in
    every worker (the signal mask survives exec; multiprocessing's resource tracker starts the
    same way).  In this process the signal is only deferred, never lost."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class ChunkedBackend(Backend):
    """A backend of ``workers`` parallel workers: the points of a batch go out in chunks
    (``chunks_per_worker`` per worker), each chunk evaluated in one call with ``blas_threads``."""

    def __init__(self, workers: int, chunks_per_worker: int, blas_threads: int | None) -> None:
        self.workers = check_workers(workers)
        self.chunks_per_worker = check_workers(chunks_per_worker)
        self.blas_threads = blas_threads

    def _chunked(self, items: list[Any]) -> list[list[Any]]:
        return chunked(items, chunk_size(len(items), self.workers, self.chunks_per_worker))

    def map(self, problem: TuningProblem, params_list: Sequence[Mapping[str, Any]]) -> list[Evaluation]:
        params_list = [dict(p) for p in params_list]
        if not params_list:
            return []
        chunks = self._chunked(params_list)
        return self._evaluate(evaluate_chunk, problem, chunks, chunks)

    def map_many(self, problems: Sequence[TuningProblem],
                 items: Sequence[tuple[int, Mapping[str, Any]]]) -> list[Evaluation]:
        items = [(i, dict(p)) for i, p in items]
        if not items:
            return []
        chunks = self._chunked(items)
        return self._evaluate(evaluate_indexed_chunk, tuple(problems), chunks,
                              [[p for _, p in chunk] for chunk in chunks])

    @abstractmethod
    def _evaluate(self, evaluate: Any, problems: Any, chunks: list[list[Any]],
                  param_chunks: list[list[dict[str, Any]]]) -> list[Evaluation]:
        """``evaluate(problems, chunk, blas_threads)`` of every chunk on the workers, in chunk order;
        a chunk whose call fails becomes failed evaluations of its ``param_chunks`` entry."""


def _worker_main(conn: Any) -> None:
    """A pool worker: evaluate the chunks that come down ``conn`` until it is closed or sent None.

    A task is ``(evaluate, problems, chunk, blas_threads)``; ``problems`` is None when they are the
    ones of the worker's last task (sent once, not with every chunk).  The reply is
    ``(True, evaluations)`` or ``(False, exception)`` for a task that raised outside ``evaluate``.
    """
    _ignore_interrupts()
    problems = None
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        evaluate, sent, chunk, blas_threads = task
        if sent is not None:
            problems = sent
        try:
            reply = (True, evaluate(problems, chunk, blas_threads))
        except BaseException as exc:  # noqa: BLE001 - reported to the parent, which fails the chunk
            reply = (False, exc)
        try:
            conn.send(reply)
        except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
            conn.send((False, RuntimeError(f"result not sent: {type(exc).__name__}: {exc}")))


class WorkerDied(RuntimeError):
    """A pool worker process ended while it held a chunk."""


@dataclass
class _Worker:
    process: Any
    conn: Any
    token: int | None = None


class ProcessPoolBackend(ChunkedBackend):
    """A local pool of ``workers`` processes, each fed over its own pipe.

    ``start_method`` defaults to "spawn" (safe with threads and Ray in the parent; workers
    import the package once and keep their per-problem cache for the pool's lifetime).
    The pool starts lazily on the first ``map``.  A batch's chunks go straight down the
    workers' pipes and the parent waits on the pipes themselves: no executor threads, so a
    batch of 2-3 ms evaluations is not paced by hand-offs between the parent's threads (with
    ``concurrent.futures.ProcessPoolExecutor`` that was ~8 ms per batch on a loaded 2-core box).
    The problem goes to each worker once, not with every chunk.  A worker that dies fails its
    chunk (the pool is restarted for the next ``map``); an interrupt while waiting stops the
    pool's workers, so no stale result is read later.
    """

    name = "process"

    def __init__(self, workers: int = 2, start_method: str = "spawn",
                 chunks_per_worker: int = CHUNKS_PER_WORKER,
                 blas_threads: int | None = DEFAULT_BLAS_THREADS) -> None:
        super().__init__(workers, chunks_per_worker, blas_threads)
        self.start_method = start_method
        self._pool: list[_Worker] | None = None
        self._problems: Any = None
        self._token = 0

    def _workers(self) -> list[_Worker]:
        if self._pool is None:
            import multiprocessing

            try:
                ctx = multiprocessing.get_context(self.start_method)
            except ValueError as exc:
                raise BackendError(f"{exc}", field="start_method") from None
            pool = []
            with _spawn_ignoring_interrupts():  # see there: a Ctrl-C during the workers' start-up
                for _ in range(self.workers):
                    parent, child = ctx.Pipe(duplex=True)
                    proc = ctx.Process(target=_worker_main, args=(child,), daemon=True)
                    proc.start()
                    child.close()
                    pool.append(_Worker(proc, parent))
            self._pool = pool
        return self._pool

    def _send(self, worker: _Worker, evaluate: Any, problems: Any, chunk: list[Any]) -> bool:
        """Hand ``chunk`` to ``worker``; False if the worker is gone (its pipe is closed)."""
        if problems is not self._problems and problems != self._problems:
            self._problems, self._token = problems, self._token + 1
        sent = None if worker.token == self._token else problems
        try:
            worker.conn.send((evaluate, sent, chunk, self.blas_threads))
        except (OSError, ValueError):
            return False
        worker.token = self._token
        return True

    def _evaluate(self, evaluate: Any, problems: Any, chunks: list[list[Any]],
                  param_chunks: list[list[dict[str, Any]]]) -> list[Evaluation]:
        from multiprocessing.connection import wait

        results: list[list[Evaluation] | None] = [None] * len(chunks)
        pending = list(range(len(chunks)))
        busy: dict[Any, tuple[_Worker, int]] = {}
        broken = False

        def died(i: int) -> None:
            nonlocal broken
            broken = True
            results[i] = _failed_chunk(param_chunks[i], WorkerDied(
                "BrokenProcessPool: a worker process died while evaluating its chunk"))

        def hand_out(worker: _Worker) -> None:
            if pending and not broken:
                i = pending.pop(0)
                if self._send(worker, evaluate, problems, chunks[i]):
                    busy[worker.conn] = (worker, i)
                else:
                    died(i)

        try:
            for worker in self._workers():
                hand_out(worker)
            while busy:
                for conn in wait(list(busy)):
                    worker, i = busy.pop(conn)
                    try:
                        ok, value = conn.recv()
                    except (EOFError, OSError):
                        died(i)
                        continue
                    results[i] = value if ok else _failed_chunk(param_chunks[i], value)
                    hand_out(worker)
            for i in pending:  # only after a worker died: the rest fails like its chunk
                died(i)
        except BaseException:
            self.close()  # results in flight must not be read by a later map
            raise
        if broken:  # a dead worker cannot take more work: start a fresh pool next time
            self.close()
        return [ev for chunk in results for ev in (chunk or [])]

    def close(self) -> None:
        pool, self._pool = self._pool, None
        self._problems = None
        if not pool:
            return
        for worker in pool:
            try:
                worker.conn.send(None)
            except (OSError, ValueError):
                pass
        for worker in pool:
            worker.process.join(timeout=5.0)
            if worker.process.is_alive():
                worker.process.terminate()
                worker.process.join(timeout=5.0)
            worker.conn.close()


def _init_keeping_sigterm(ray: Any, **kwargs: Any) -> None:
    """``ray.init`` without its SIGTERM handler. ``ray.init`` installs one that calls ``sys.exit``,
    which would replace the caller's handler: a worker stopped by ``kill`` could then no longer
    hand its study back to the queue."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGTERM) if main else None
    try:
        ray.init(**kwargs)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class RayBackend(ChunkedBackend):
    """Evaluations as Ray tasks on a local or remote cluster.

    ``address``: a cluster address for ``ray.init(address=...)``; None uses the
    ``RAY_ADDRESS`` environment variable when set, else starts a local cluster with
    ``num_cpus=workers``.  If Ray is already initialised (e.g. by the caller) it is reused and
    left running on ``close``; a cluster this backend started is shut down on ``close``.
    ``workers`` sets the chunking (and the CPUs of a local cluster).
    """

    name = "ray"

    def __init__(self, workers: int = 2, address: str | None = None,
                 chunks_per_worker: int = CHUNKS_PER_WORKER,
                 blas_threads: int | None = DEFAULT_BLAS_THREADS) -> None:
        super().__init__(workers, chunks_per_worker, blas_threads)
        self.address = address if address is not None else os.environ.get("RAY_ADDRESS") or None
        self._started = False
        self._ray: Any = None
        self._remotes: dict[Any, Any] = {}

    def _connect(self) -> Any:
        if self._ray is None:
            import ray

            if not ray.is_initialized():
                where = {"address": self.address} if self.address else {"num_cpus": self.workers}
                _init_keeping_sigterm(ray, **where, include_dashboard=False, log_to_driver=False)
                self._started = True
            self._ray = ray
        return self._ray

    def _evaluate(self, evaluate: Any, problems: Any, chunks: list[list[Any]],
                  param_chunks: list[list[dict[str, Any]]]) -> list[Evaluation]:
        ray = self._connect()
        if evaluate not in self._remotes:
            self._remotes[evaluate] = ray.remote(num_cpus=1, max_retries=0)(evaluate)
        remote = self._remotes[evaluate]
        problems_ref = ray.put(problems)
        refs = [remote.remote(problems_ref, c, self.blas_threads) for c in chunks]
        out: list[Evaluation] = []
        for params, ref in zip(param_chunks, refs, strict=True):
            try:
                out.extend(ray.get(ref))
            except Exception as exc:  # noqa: BLE001 - a failed task fails its chunk, not the study
                out.extend(_failed_chunk(params, exc))
        return out

    def close(self) -> None:
        if self._ray is not None and self._started:
            self._ray.shutdown()
        self._ray = None
        self._remotes = {}
        self._started = False

    def describe(self) -> str:
        where = self.address or "local cluster"
        return f"ray ({self.workers} workers, {where})"


def make_backend(name: str = "sequential", workers: int = 1, address: str | None = None) -> Backend:
    """A backend by name: "sequential", "process" or "ray"."""
    if name == "sequential":
        return SequentialBackend()
    if name == "process":
        return ProcessPoolBackend(workers)
    if name == "ray":
        return RayBackend(workers, address=address)
    raise BackendError(f"unknown backend {name!r}; valid: {', '.join(BACKEND_NAMES)}", field="backend")
