"""The study store: SQLite by default, PostgreSQL by URL (SPEC §7).

* URL from the argument, else ``MCATUNE_DB``, else ``sqlite:///mcatune.db`` in the
  working directory.  SQLite runs in WAL mode with a busy timeout; write transactions
  take the write lock at ``BEGIN IMMEDIATE`` (reads stay deferred), so several
  processes can share one file without "database is locked" failures.
* A SQLite file is created once, mode 0600, and afterwards only ever opened (``mode=rw``):
  a file deleted or replaced while in use is a :class:`StoreUnavailable` on the next
  checkout, never a silently recreated empty database.  PostgreSQL connections are
  pre-pinged and time out after ``PG_CONNECT_TIMEOUT_S``.
* :meth:`Store.check` is the health probe: a real query on every table (and SQLite's
  ``PRAGMA quick_check``), and a write in a transaction it rolls back (a read-only or immutable
  file, a read-only PostgreSQL, fails it).
* A SQLite error that says the file itself is damaged, unreadable or read-only (corrupt, not a
  database, I/O error, read-only: :func:`reopens`) closes the failed statement's cursor and drops
  every pooled connection, so the next request opens the file afresh and nothing opened before
  lingers: a file put back (or made writable again) is used at once.
* The schema is created and upgraded by Alembic (own version table
  ``mcatune_alembic_version``) on first use.
* A batch of trials, the optimiser checkpoint and the study's progress are
  written in ONE transaction, and only while the writer still holds the job's
  lease: a crash at any instant leaves the whole batch or nothing, and a worker
  whose lease was taken over can no longer write (exactly-once).
"""

from __future__ import annotations

import datetime as dt
import os
import sqlite3
import time
import urllib.parse
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager, suppress
from importlib import resources
from pathlib import Path
from typing import Any

from sqlalchemy import (
    Engine,
    column,
    create_engine,
    event,
    exc,
    func,
    insert,
    literal,
    select,
    table,
    update,
)
from sqlalchemy.engine import Connection, make_url

from mcas.errors import FieldError, names
from studies import track_texts
from studies.schema import (
    PENALTY_COLUMNS,
    STUDY_STATUSES,
    artifact,
    checkpoint,
    job,
    metadata,
    study,
    trial,
)

DEFAULT_URL = "sqlite:///mcatune.db"
SQLITE_BUSY_TIMEOUT_S = 60.0
"""How long a SQLite writer waits for the lock (workers: long batches may hold it a while)."""
PG_CONNECT_TIMEOUT_S = 5
"""A PostgreSQL server that does not answer within this is unavailable (not a hang)."""
QUICK_CHECK_MAX_BYTES = 256 << 20
"""``Store.check`` runs SQLite's ``PRAGMA quick_check`` (reads every page) on files up to this size..."""
QUICK_CHECK_EVERY_S = 30.0
"""... at most once per this period after a clean verdict (an open health endpoint must not let a
client make the server read the whole file on every request)."""
RECORD_COLUMNS = tuple(c for c in study.c if c.name not in ("idempotency_key", "idempotency_hash"))
"""The study columns every face reads: all but a retried POST's key and request hash, which only
:meth:`Store.create_study` reads (the API and the CLI show the same record, never the key)."""
SUMMARY_COLUMNS = tuple(c for c in RECORD_COLUMNS if c.name != "config")
"""The study columns of a list row: all but the (up to 256 KiB) configuration."""
KIND_COLUMNS = (study.c.config["scales"].label("config_scales"),
                study.c.config["track_csv"].label("config_track_csv"),
                study.c.config["tracks_csv"].label("config_tracks_csv"))
"""The few configuration fields that tell a list row's kind of study apart (``studies.kind``), read in SQL
so a list never loads the configurations."""
SUMMARY_SELECT = select(*SUMMARY_COLUMNS, *KIND_COLUMNS)
STUDY_COUNT = select(func.count()).select_from(study)
"""Built once: constructing a select of 20 columns costs more than SQLite running it."""
VERSION_TABLE = table("mcatune_alembic_version", column("version_num"))
"""Alembic's version table (the health check's rolled-back write updates its one row)."""
WRITE_OPTION = "mcatune_write"
"""Execution option marking a write transaction (SQLite: BEGIN IMMEDIATE)."""


class StoreError(RuntimeError):
    """A store-level problem (unknown study, lost lease, ...)."""


class LeaseLost(StoreError):
    """The job's lease is held by another worker now: this writer must stop."""


class IdempotencyConflict(StoreError):
    """An ``idempotency_key`` already stored with a different request (``study_id``: the one it queued)."""

    def __init__(self, key: str, study_id: str) -> None:
        super().__init__(f"idempotency key {key!r} was used for another request (study {study_id})")
        self.study_id = study_id


class StoreUnavailable(StoreError):
    """The database URL cannot be parsed, its driver is missing, the server cannot be reached, or the
    SQLite file is not a database, was deleted or replaced."""


def is_unavailable(err: BaseException) -> bool:
    """Whether a database error means "the database is unusable right now" (locked, down, corrupt,
    deleted) rather than a bad statement or value: the API answers those 503 with Retry-After."""
    if isinstance(err, StoreUnavailable):
        return True
    if isinstance(err, (exc.IntegrityError, exc.DataError, exc.ProgrammingError, exc.NotSupportedError)):
        return False
    return isinstance(err, (exc.OperationalError, exc.InterfaceError, exc.DatabaseError,
                            exc.TimeoutError, exc.DisconnectionError))


SQLITE_REOPEN_CODES = {8: "SQLITE_READONLY", 10: "SQLITE_IOERR", 11: "SQLITE_CORRUPT", 26: "SQLITE_NOTADB"}
"""Primary SQLite result codes after which a connection's view of the file is not to be trusted."""


def reopens(err: BaseException) -> bool:
    """Whether a SQLite driver error means the file, not the statement, is at fault (its primary
    result code is one of :data:`SQLITE_REOPEN_CODES`): the pool is then dropped and re-opened."""
    code = getattr(err, "sqlite_errorcode", None)
    return isinstance(code, int) and (code & 0xFF) in SQLITE_REOPEN_CODES


def _close_cursor(context) -> None:
    """Close the cursor of a failed statement (SQLAlchemy leaves a disconnect's cursor open).  An open
    cursor keeps its statement, and a statement keeps its closed SQLite connection open (a zombie) until
    the garbage collector frees the exception's traceback: the connection's file, and the shared-memory
    index every connection of the process shares — read-only when it was opened while the file was —
    would stay open, and a file made writable again would keep failing writes ("readonly database")."""
    # the execution context's cursor (SQLAlchemy 2.1 leaves ExceptionContext.cursor unset); a commit has none
    cursor = getattr(context, "cursor", None)
    if cursor is not None:
        with suppress(sqlite3.Error):  # a cursor that will not close is left to its connection's close
            cursor.close()


def display_url(url: str) -> str:
    """The URL with its password masked, for messages and logs."""
    try:
        return make_url(url).render_as_string(hide_password=True)
    except exc.ArgumentError:
        return url


def database_url(url: str | None = None) -> str:
    """The URL in force: argument, else ``MCATUNE_DB``, else the SQLite file default."""
    return url or os.environ.get("MCATUNE_DB") or DEFAULT_URL


def now() -> dt.datetime:
    return dt.datetime.now(dt.UTC)


def _as_utc(value: dt.datetime | None) -> dt.datetime | None:
    if value is not None and value.tzinfo is None:  # SQLite returns naive datetimes
        return value.replace(tzinfo=dt.UTC)
    return value


def sqlite_file(url: str) -> Path | None:
    """The absolute path of a SQLite file URL (None for other databases and in-memory SQLite)."""
    u = make_url(url)
    if u.get_backend_name() != "sqlite" or not u.database or u.database == ":memory:" \
            or u.database.startswith("file:") or u.query.get("uri"):
        return None
    return Path(u.database).resolve()


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except FileNotFoundError:
        return None
    return st.st_dev, st.st_ino


def _create_private(path: Path) -> None:
    """Create an empty SQLite file readable by its owner only (0600) unless it exists."""
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except FileExistsError:
        pass
    except OSError as err:
        raise StoreUnavailable(f"cannot open the study database {path}: unable to open database file "
                               f"({err.strerror})") from None


def make_engine(url: str, busy_timeout_s: float = SQLITE_BUSY_TIMEOUT_S) -> Engine:
    """Engine with the SQLite pragmas (WAL, busy timeout, BEGIN IMMEDIATE) or a pooled PG engine."""
    if url.startswith("sqlite"):
        engine = create_engine(url, connect_args={"timeout": busy_timeout_s})
        path = sqlite_file(url)
        if path is not None:
            # open, never create: a deleted file fails to connect instead of coming back empty
            uri = "file:" + urllib.parse.quote(str(path)) + "?mode=rw"

            @event.listens_for(engine, "do_connect")
            def _open_existing(_dialect, _rec, cargs, cparams):  # pragma: no cover - via engine use
                cargs[:] = [uri]
                cparams["uri"] = True

            born = _identity(path)

            @event.listens_for(engine, "checkout")
            def _same_file(_dbapi_conn, _rec, _proxy):  # pragma: no cover - via engine use
                if _identity(path) != born:
                    raise StoreUnavailable(f"the study database {path} was deleted or replaced while in use "
                                           "(restore it, or restart on the file you mean)")

        @event.listens_for(engine, "handle_error")
        def _reopen_on_file_errors(ctx):  # pragma: no cover - via engine use
            if reopens(ctx.original_exception):
                _close_cursor(ctx.execution_context)
                ctx.is_disconnect = True  # this connection and the rest of the pool are discarded
                ctx.invalidate_pool_on_disconnect = True

        @event.listens_for(engine, "connect")
        def _sqlite_pragmas(dbapi_conn, _record):  # pragma: no cover - exercised via engine use
            dbapi_conn.isolation_level = None  # we emit BEGIN ourselves
            cur = dbapi_conn.cursor()
            cur.execute("PRAGMA journal_mode=WAL")
            cur.execute(f"PRAGMA busy_timeout={int(busy_timeout_s * 1000)}")
            cur.execute("PRAGMA synchronous=NORMAL")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.close()

        @event.listens_for(engine, "begin")
        def _sqlite_begin(conn):  # pragma: no cover
            # writers take the lock up front (no deadlock-prone lock upgrade); readers stay
            # deferred, so in WAL mode they never wait for, nor block, a writer
            write = conn.get_execution_options().get(WRITE_OPTION, False)
            conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

        return engine
    connect_args = {"connect_timeout": PG_CONNECT_TIMEOUT_S} if url.startswith("postgres") else {}
    return create_engine(url, pool_pre_ping=True, pool_timeout=10, connect_args=connect_args)


class Store:
    """All reads and writes of studies, trials, checkpoints, jobs and artifacts."""

    def __init__(self, url: str | None = None, *, upgrade: bool = True, create: bool = True,
                 busy_timeout_s: float = SQLITE_BUSY_TIMEOUT_S):
        """``create=False``: a SQLite file that does not exist is an error (a worker must not start an
        empty database of its own); ``busy_timeout_s``: how long a SQLite write waits for the lock."""
        self.url = database_url(url)
        self._quick_checked = -float("inf")
        try:
            path = sqlite_file(self.url)
            if path is not None:
                if not create and not path.exists():
                    raise StoreUnavailable(f"cannot open the study database {path}: no such file (create "
                                           "it with 'mcatune serve', 'tune' or 'sweep' on this --db first)")
                _create_private(path)
            self.engine = make_engine(self.url, busy_timeout_s)
            if upgrade:
                self.upgrade()
        except StoreUnavailable:
            raise
        except (exc.ArgumentError, exc.NoSuchModuleError, exc.OperationalError, exc.InterfaceError,
                exc.DatabaseError, ImportError) as err:
            reason = str(getattr(err, "orig", None) or err).strip().splitlines()[0]
            raise StoreUnavailable(f"cannot open the study database {display_url(self.url)}: "
                                   f"{reason}") from None

    # -- schema ---------------------------------------------------------------------------
    def upgrade(self) -> None:
        """Create or upgrade the schema to the newest Alembic revision."""
        from alembic import command
        from alembic.config import Config

        cfg = Config()
        cfg.set_main_option("script_location", str(resources.files("studies").joinpath("migrations")))
        with self.transaction() as conn:
            cfg.attributes["connection"] = conn
            command.upgrade(cfg, "head")

    @contextmanager
    def transaction(self) -> Iterator[Connection]:
        """A write transaction (committed on success, rolled back on error)."""
        with self.engine.connect() as conn:
            conn.execution_options(**{WRITE_OPTION: True})
            with conn.begin():
                yield conn

    def close(self) -> None:
        self.engine.dispose()

    def check(self) -> None:
        """Raise unless the database answers a real query on every table of the schema at the
        migrated revision (SQLite: and ``PRAGMA quick_check`` finds no damage, for files up to
        ``QUICK_CHECK_MAX_BYTES``, every ``QUICK_CHECK_EVERY_S`` at most) and takes a write (an
        update of the version row, rolled back).  ``StoreUnavailable`` or the driver's error
        otherwise."""
        self._check_reads()
        try:
            with self.engine.connect() as conn:
                conn.execution_options(**{WRITE_OPTION: True})  # SQLite: BEGIN IMMEDIATE, the write lock
                with conn.begin() as tx:
                    conn.execute(update(VERSION_TABLE).values(version_num=VERSION_TABLE.c.version_num))
                    tx.rollback()
        except exc.DBAPIError as err:
            reason = (str(err.orig or err).strip().splitlines() or [type(err).__name__])[0]
            raise StoreUnavailable(f"reads work but writes fail: {reason}") from err

    def _check_reads(self) -> None:
        with self.engine.connect() as conn:
            if not conn.execute(select(VERSION_TABLE.c.version_num)).first():
                raise StoreUnavailable("the schema has no migration version")
            for each in metadata.sorted_tables:
                conn.execute(select(literal(1)).select_from(each).limit(1)).all()
            path = sqlite_file(self.url)
            due = time.monotonic() - self._quick_checked >= QUICK_CHECK_EVERY_S
            if path is not None and due and path.stat().st_size <= QUICK_CHECK_MAX_BYTES:
                verdict = conn.exec_driver_sql("PRAGMA quick_check(1)").scalar()
                if verdict != "ok":
                    self.engine.dispose()  # a damaged file put back is read afresh on the next check
                    raise StoreUnavailable(f"SQLite integrity check: {verdict}")
                self._quick_checked = time.monotonic()

    # -- studies --------------------------------------------------------------------------
    def create_study(self, fields: Mapping[str, Any], config: Mapping[str, Any],
                     idempotency_key: str | None = None, request_hash: str | None = None) -> str:
        """Insert a queued study and its job in one transaction; returns the new id.  With an
        ``idempotency_key`` already stored (a retried request), returns that study's id instead, or
        raises :class:`IdempotencyConflict` when it was stored with another ``request_hash``."""
        if idempotency_key is not None:
            known = self._study_with_key(idempotency_key, request_hash)
            if known is not None:
                return known
        sid = str(uuid.uuid4())
        t = now()
        row = {"id": sid, "name": fields.get("name", ""), "status": "queued", "mca": fields["mca"],
               "scale": fields.get("scale"), "preset": fields["preset"], "track": fields["track"],
               "sampler": fields["sampler"], "seed": fields.get("seed"), "budget": int(fields["budget"]),
               "batch_size": int(fields.get("batch_size") or 0),
               "sweep_id": fields.get("sweep_id"), "n_trials": 0, "created_at": t, "updated_at": t,
               "idempotency_key": idempotency_key,
               "idempotency_hash": request_hash if idempotency_key is not None else None}
        try:
            with self.transaction() as conn:
                conn.execute(insert(study), {**row, "config": track_texts.stash(conn, config)})
                conn.execute(insert(job), {"study_id": sid, "state": "queued", "cancel_requested": False,
                                           "attempts": 0, "updated_at": t})
        except exc.IntegrityError:
            known = (self._study_with_key(idempotency_key, request_hash) if idempotency_key is not None
                     else None)
            if known is None:
                raise
            return known  # a concurrent retry with the same key won the insert
        return sid

    def _study_with_key(self, key: str, request_hash: str | None) -> str | None:
        """The study stored with ``key`` (None: none); a different stored hash is a conflict (a study
        stored without one, before the hash was kept, matches any)."""
        with self.engine.connect() as conn:
            row = conn.execute(select(study.c.id, study.c.idempotency_hash)
                               .where(study.c.idempotency_key == key)).first()
        if row is None:
            return None
        if None not in (row.idempotency_hash, request_hash) and row.idempotency_hash != request_hash:
            raise IdempotencyConflict(key, row.id)
        return row.id

    def get_study(self, study_id: str) -> dict[str, Any]:
        with self.engine.connect() as conn:
            row = conn.execute(select(*RECORD_COLUMNS).where(study.c.id == study_id)).mappings().first()
            if row is None:
                raise StoreError(f"unknown study {study_id!r}")
            out = dict(row)
            track_texts.restore(conn, [out["config"]])
            jrow = conn.execute(select(job).where(job.c.study_id == study_id)).mappings().first()
        out["job"] = dict(jrow) if jrow else None
        return out

    def find_study(self, prefix: str) -> str:
        """Resolve a full id or a unique id prefix (as printed by ``studies list``); ``%`` and ``_``
        in the prefix are literal characters, not LIKE wildcards."""
        pattern = prefix.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_") + "%"
        with self.engine.connect() as conn:
            ids = conn.execute(select(study.c.id).where(study.c.id.like(pattern, escape="\\"))
                               ).scalars().all()
        if len(ids) == 1:
            return ids[0]
        if not ids:
            raise StoreError(f"unknown study {prefix!r}")
        raise StoreError(f"study id prefix {prefix!r} is ambiguous ({len(ids)} matches)")

    @staticmethod
    def _filtered(q, sweep_id: str | None, status: str | None):
        if sweep_id is not None:
            q = q.where(study.c.sweep_id == sweep_id)
        if status is not None:
            q = q.where(study.c.status == status)
        return q

    def list_studies(self, *, sweep_id: str | None = None, status: str | None = None, offset: int = 0,
                     limit: int | None = None, config: bool = True) -> list[dict]:
        """Studies in creation order, paged in SQL (``offset``, ``limit``); ``config=False`` leaves out
        the stored configuration (and its track CSV), which a list or a table never needs."""
        q = self._page(select(*RECORD_COLUMNS) if config else SUMMARY_SELECT, sweep_id, status, offset, limit)
        with self.engine.connect() as conn:
            rows = [dict(r) for r in conn.execute(q).mappings()]
            if config:
                track_texts.restore(conn, [r["config"] for r in rows])
        return rows

    def study_page(self, *, sweep_id: str | None = None, status: str | None = None, offset: int = 0,
                   limit: int = 100) -> tuple[list[dict], int]:
        """One page of the list without configurations, and how many studies the filter matches, on
        one connection (what ``GET /api/studies`` answers, polled by the dashboard)."""
        q = self._page(SUMMARY_SELECT, sweep_id, status, offset, limit)
        with self.engine.connect() as conn:
            rows = [dict(r) for r in conn.execute(q).mappings()]
            total = conn.execute(self._filtered(STUDY_COUNT, sweep_id, status)).scalar_one()
        return rows, total

    def _page(self, q, sweep_id: str | None, status: str | None, offset: int, limit: int | None):
        if offset < 0 or (limit is not None and limit < 0):
            raise FieldError("offset", f"must be >= 0, got {offset}/{limit}")
        q = self._filtered(q, sweep_id, status).order_by(study.c.created_at, study.c.id)
        return q.offset(offset).limit(limit) if offset or limit is not None else q

    def study_rows(self, ids: Sequence[str]) -> dict[str, dict]:
        """{id: list row} of the given studies (unknown ids are absent): one query per 500 ids."""
        ids, out = list(ids), {}
        with self.engine.connect() as conn:
            for i in range(0, len(ids), 500):
                q = SUMMARY_SELECT.where(study.c.id.in_(ids[i:i + 500]))
                out.update({r["id"]: dict(r) for r in conn.execute(q).mappings()})
        return out

    def set_status(self, study_id: str, status: str, error: str | None = None,
                   conn: Connection | None = None) -> None:
        if status not in STUDY_STATUSES:
            raise FieldError("status", f"must be one of {names(STUDY_STATUSES)}, got {status!r}")
        stmt = update(study).where(study.c.id == study_id).values(status=status, error=error,
                                                                   updated_at=now())
        if conn is not None:
            conn.execute(stmt)
        else:
            with self.transaction() as c:
                c.execute(stmt)

    # -- trials and checkpoints --------------------------------------------------------------
    def write_batch(self, study_id: str, batch: int, trials: Sequence[Mapping[str, Any]],
                    sampler_state: Mapping[str, Any], owner: str,
                    best: Mapping[str, Any] | None = None, lease_ttl_s: float | None = None) -> None:
        """Trials + checkpoint + progress in one transaction, only under a held lease (renewed).

        ``batch`` is the last batch the checkpoint covers; a trial row may name its own ``batch``
        (the runner writes several finished batches at once)."""
        t = now()
        with self.transaction() as conn:
            self._check_lease(conn, study_id, owner, t)
            if trials:
                rows = []
                for tr in trials:
                    row = {"study_id": study_id, "batch": tr.get("batch", batch), "created_at": t}
                    row.update({k: tr.get(k) for k in ("number", "params", "status", "error", "cost",
                                                       "MF", "G1", "G2", "G3", "G4", "k_S", "k_a",
                                                       "e_f_sh", "runtime_s", "rides", "drivable",
                                                       *PENALTY_COLUMNS)})
                    row["feasible"] = bool(tr.get("feasible", False))
                    rows.append(row)
                conn.execute(insert(trial), rows)
            n = conn.execute(select(func.count()).select_from(trial)
                             .where(trial.c.study_id == study_id)).scalar_one()
            conn.execute(insert(checkpoint), {"study_id": study_id, "batch": batch, "n_trials": n,
                                              "sampler_state": dict(sampler_state), "created_at": t})
            values: dict[str, Any] = {"n_trials": n, "updated_at": t}
            if best:
                values.update({"best_number": best.get("number"), "best_cost": best.get("cost"),
                               "best_MF": best.get("MF"), "best_k_S": best.get("k_S"),
                               "best_drivable": best.get("drivable")})
            conn.execute(update(study).where(study.c.id == study_id).values(**values))
            if lease_ttl_s is not None:
                conn.execute(update(job).where(job.c.study_id == study_id).values(
                    lease_expires_at=t + dt.timedelta(seconds=lease_ttl_s), updated_at=t))

    def record_batch_size(self, study_id: str, owner: str, batch_size: int) -> None:
        """Store the batch size a worker chose for a study queued without one (column and config),
        under the held lease, so every later resume replays the same batches."""
        t = now()
        with self.transaction() as conn:
            self._check_lease(conn, study_id, owner, t)
            config = conn.execute(select(study.c.config).where(study.c.id == study_id)).scalar_one()
            conn.execute(update(study).where(study.c.id == study_id).values(
                batch_size=batch_size, config={**config, "batch_size": batch_size}, updated_at=t))

    def latest_checkpoint(self, study_id: str) -> dict[str, Any] | None:
        with self.engine.connect() as conn:
            row = conn.execute(select(checkpoint).where(checkpoint.c.study_id == study_id)
                               .order_by(checkpoint.c.batch.desc()).limit(1)).mappings().first()
        return dict(row) if row else None

    def trials(self, study_id: str) -> list[dict[str, Any]]:
        with self.engine.connect() as conn:
            rows = conn.execute(select(trial).where(trial.c.study_id == study_id)
                                .order_by(trial.c.number)).mappings()
            return [dict(r) for r in rows]

    def trials_page(self, study_id: str, offset: int = 0, limit: int = 100) -> list[dict[str, Any]]:
        """Trials ``offset .. offset + limit - 1`` in trial-number order (the REST API's paging)."""
        if offset < 0 or limit < 0:
            raise FieldError("offset", f"must be >= 0, got {offset}/{limit}")
        with self.engine.connect() as conn:
            rows = conn.execute(select(trial).where(trial.c.study_id == study_id)
                                .order_by(trial.c.number).offset(offset).limit(limit)).mappings()
            return [dict(r) for r in rows]

    def trial(self, study_id: str, number: int) -> dict[str, Any] | None:
        """One trial by number (None if absent)."""
        with self.engine.connect() as conn:
            row = conn.execute(select(trial).where(trial.c.study_id == study_id,
                                                   trial.c.number == number)).mappings().first()
        return dict(row) if row else None

    def n_trials(self, study_id: str) -> int:
        with self.engine.connect() as conn:
            return conn.execute(select(func.count()).select_from(trial)
                                .where(trial.c.study_id == study_id)).scalar_one()

    # -- jobs and leases --------------------------------------------------------------------
    def _check_lease(self, conn: Connection, study_id: str, owner: str, t: dt.datetime) -> None:
        row = conn.execute(select(job.c.lease_owner, job.c.lease_expires_at, job.c.state)
                           .where(job.c.study_id == study_id)).first()
        if row is None:
            raise StoreError(f"unknown study {study_id!r}")
        if row.lease_owner != owner or row.state != "leased":
            raise LeaseLost(f"study {study_id}: lease held by {row.lease_owner!r}, not {owner!r}")

    def lease_job(self, owner: str, ttl_s: float, study_id: str | None = None) -> str | None:
        """Take one queued job (or one whose lease expired) atomically; returns its study id."""
        t = now()
        with self.transaction() as conn:
            q = select(job.c.study_id, job.c.state, job.c.lease_expires_at).where(
                job.c.state.in_(("queued", "leased")), job.c.cancel_requested.is_(False))
            if study_id is not None:
                q = q.where(job.c.study_id == study_id)
            if conn.dialect.name == "postgresql":
                q = q.with_for_update(skip_locked=True)
            self._cancel_orphans(conn, t, study_id)
            chosen = None
            for row in conn.execute(q.order_by(job.c.updated_at)):
                expires = _as_utc(row.lease_expires_at)
                if row.state == "queued" or (expires is not None and expires < t):
                    chosen = row.study_id
                    break
            if chosen is None:
                return None
            conn.execute(update(job).where(job.c.study_id == chosen).values(
                state="leased", lease_owner=owner, lease_expires_at=t + dt.timedelta(seconds=ttl_s),
                attempts=job.c.attempts + 1, updated_at=t))
            conn.execute(update(study).where(study.c.id == chosen, study.c.status == "queued")
                         .values(status="running", updated_at=t))
            conn.execute(update(study).where(study.c.id == chosen, study.c.status == "running")
                         .values(updated_at=t))
        return chosen

    def _cancel_orphans(self, conn: Connection, t: dt.datetime, study_id: str | None) -> None:
        """Studies flagged for cancel whose worker died (lease expired) are marked cancelled."""
        q = select(job.c.study_id, job.c.lease_expires_at).where(
            job.c.state == "leased", job.c.cancel_requested.is_(True))
        if study_id is not None:
            q = q.where(job.c.study_id == study_id)
        for row in conn.execute(q):
            expires = _as_utc(row.lease_expires_at)
            if expires is not None and expires < t:
                conn.execute(update(job).where(job.c.study_id == row.study_id).values(
                    state="finished", lease_owner=None, lease_expires_at=None, updated_at=t))
                self.set_status(row.study_id, "cancelled", None, conn=conn)

    def renew_lease(self, study_id: str, owner: str, ttl_s: float) -> None:
        t = now()
        with self.transaction() as conn:
            self._check_lease(conn, study_id, owner, t)
            conn.execute(update(job).where(job.c.study_id == study_id).values(
                lease_expires_at=t + dt.timedelta(seconds=ttl_s), updated_at=t))

    def finish_job(self, study_id: str, owner: str | None, status: str, error: str | None = None) -> None:
        """Mark the study done/failed/cancelled and release its job."""
        t = now()
        with self.transaction() as conn:
            if owner is not None:
                self._check_lease(conn, study_id, owner, t)
            conn.execute(update(job).where(job.c.study_id == study_id).values(
                state="finished", lease_owner=None, lease_expires_at=None, updated_at=t))
            self.set_status(study_id, status, error, conn=conn)

    def request_cancel(self, study_id: str) -> str:
        """Flag a study for cancellation; a queued one is cancelled at once. Returns its status."""
        t = now()
        with self.transaction() as conn:
            row = conn.execute(select(study.c.status).where(study.c.id == study_id)).first()
            if row is None:
                raise StoreError(f"unknown study {study_id!r}")
            if row.status in ("done", "failed", "cancelled"):
                return row.status
            conn.execute(update(job).where(job.c.study_id == study_id)
                         .values(cancel_requested=True, updated_at=t))
            if row.status == "queued":
                conn.execute(update(job).where(job.c.study_id == study_id).values(state="finished"))
                self.set_status(study_id, "cancelled", None, conn=conn)
                return "cancelled"
            return row.status

    def cancel_requested(self, study_id: str) -> bool:
        with self.engine.connect() as conn:
            return bool(conn.execute(select(job.c.cancel_requested)
                                     .where(job.c.study_id == study_id)).scalar_one())

    def release_job(self, study_id: str, owner: str) -> bool:
        """Give a leased job back to the queue at once (a worker that is stopped, not crashed).

        Only while ``owner`` still holds the lease; returns whether it did.  Another worker
        then takes the study without waiting for the lease to expire and resumes it from
        its last checkpoint.
        """
        t = now()
        with self.transaction() as conn:
            released = conn.execute(update(job).where(
                job.c.study_id == study_id, job.c.lease_owner == owner, job.c.state == "leased").values(
                state="queued", lease_owner=None, lease_expires_at=None, updated_at=t)).rowcount
            if released:
                conn.execute(update(study).where(study.c.id == study_id, study.c.status == "running")
                             .values(status="queued", updated_at=t))
        return bool(released)

    def resume_stopped(self, study_id: str) -> str:
        """Queue a cancelled or failed study again (it resumes from its checkpoint); returns the
        status it had.  Any other status is left alone: queued/running ones are in hand, a done
        one has nothing left to do."""
        t = now()
        with self.transaction() as conn:
            row = conn.execute(select(study.c.status).where(study.c.id == study_id)).first()
            if row is None:
                raise StoreError(f"unknown study {study_id!r}")
            if row.status in ("cancelled", "failed"):
                conn.execute(update(job).where(job.c.study_id == study_id).values(
                    state="queued", lease_owner=None, lease_expires_at=None, cancel_requested=False,
                    updated_at=t))
                conn.execute(update(study).where(study.c.id == study_id).values(
                    status="queued", error=None, updated_at=t))
            return row.status

    def requeue(self, study_id: str) -> None:
        """Put a stopped (crashed, failed or interrupted) study back in the queue."""
        t = now()
        with self.transaction() as conn:
            conn.execute(update(job).where(job.c.study_id == study_id).values(
                state="queued", lease_owner=None, lease_expires_at=None, cancel_requested=False,
                updated_at=t))
            conn.execute(update(study).where(study.c.id == study_id).values(status="queued",
                                                                             error=None, updated_at=t))

    # -- artifacts ---------------------------------------------------------------------------
    def put_artifact(self, study_id: str, name: str, content: Mapping[str, Any]) -> None:
        t = now()
        with self.transaction() as conn:
            conn.execute(artifact.delete().where(artifact.c.study_id == study_id, artifact.c.name == name))
            conn.execute(insert(artifact), {"study_id": study_id, "name": name, "content": dict(content),
                                            "created_at": t})

    def get_artifact(self, study_id: str, name: str) -> dict[str, Any] | None:
        with self.engine.connect() as conn:
            row = conn.execute(select(artifact.c.content).where(
                artifact.c.study_id == study_id, artifact.c.name == name)).first()
        return dict(row.content) if row else None
