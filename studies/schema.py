"""The study store's tables (SPEC §7) as SQLAlchemy 2 Core metadata.

Own schema, not Optuna's RDBStorage: trials are written per batch with one
``executemany`` in one transaction together with the optimiser checkpoint, so a
crash at any instant leaves either the whole batch or none of it.
"""

from __future__ import annotations

from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    Column,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Table,
    Text,
)

metadata = MetaData()

STUDY_STATUSES = ("queued", "running", "done", "failed", "cancelled")

SEED = BigInteger().with_variant(Integer, "sqlite")
"""Seeds up to 2**32 - 1 (numpy's range): BIGINT; SQLite's INTEGER is 64-bit already."""

def _of_study() -> Column:
    """The key column of a table whose rows belong to one study (deleted with it)."""
    return Column("study_id", String(36), ForeignKey("study.id", ondelete="CASCADE"), primary_key=True)


def _created_at() -> Column:
    return Column("created_at", DateTime(timezone=True), nullable=False)


study = Table(
    "study", metadata,
    Column("id", String(36), primary_key=True),
    Column("name", String(200), nullable=False, default=""),
    Column("status", String(16), nullable=False, index=True),
    Column("mca", String(32), nullable=False, index=True),
    Column("scale", Float, nullable=True),          # None when the preset frees k (AT1-style)
    Column("preset", String(64), nullable=False),
    Column("track", String(200), nullable=False),
    Column("sampler", String(16), nullable=False),
    Column("seed", SEED, nullable=True),
    Column("budget", Integer, nullable=False),
    Column("batch_size", Integer, nullable=False),  # 0 until a worker records the one it uses
    Column("config", JSON, nullable=False),         # the full, validated study configuration
    Column("sweep_id", String(36), nullable=True, index=True),
    Column("n_trials", Integer, nullable=False, default=0),
    Column("best_number", Integer, nullable=True),
    Column("best_cost", Float, nullable=True),
    Column("best_MF", Integer, nullable=True),
    Column("best_k_S", Float, nullable=True),
    Column("best_drivable", Boolean, nullable=True),  # the robot can drive the best trial's ride
    Column("error", Text, nullable=True),
    Column("idempotency_key", String(200), nullable=True, unique=True, index=True),  # the POST's header
    Column("idempotency_hash", String(64), nullable=True),  # sha256 of the request that came with it
    Column("created_at", DateTime(timezone=True), nullable=False, index=True),
    Column("updated_at", DateTime(timezone=True), nullable=False),
)

PENALTY_COLUMNS = ("J_P", "J_fsh", "J_omega", "J_omega_dot", "J_sc", "J_tr", "J_Wo")

trial = Table(
    "trial", metadata,
    _of_study(),
    Column("number", Integer, primary_key=True),
    Column("batch", Integer, nullable=False),
    Column("params", JSON, nullable=False),
    Column("status", String(8), nullable=False),     # ok | failed
    Column("error", Text, nullable=True),
    Column("cost", Float, nullable=True),
    Column("feasible", Boolean, nullable=False),
    Column("MF", Integer, nullable=True),
    *(Column(f"G{i}", Integer, nullable=True) for i in range(1, 5)),
    *(Column(name, Float, nullable=True) for name in PENALTY_COLUMNS),
    Column("k_S", Float, nullable=True),
    Column("k_a", Float, nullable=True),
    Column("e_f_sh", Float, nullable=True),
    Column("runtime_s", Float, nullable=True),
    _created_at(),
    Column("rides", JSON(none_as_null=True), nullable=True),  # a ride set's per-ride results; else NULL
    Column("drivable", Boolean, nullable=True),  # the robot check of the ride(s); NULL before it existed
)

checkpoint = Table(
    "checkpoint", metadata,
    _of_study(),
    Column("batch", Integer, primary_key=True),
    Column("n_trials", Integer, nullable=False),
    Column("sampler_state", JSON, nullable=False),
    _created_at(),
)

job = Table(
    "job", metadata,
    _of_study(),
    Column("state", String(16), nullable=False, index=True),   # queued | leased | finished
    Column("lease_owner", String(200), nullable=True),
    Column("lease_expires_at", DateTime(timezone=True), nullable=True),
    Column("cancel_requested", Boolean, nullable=False, default=False),
    Column("attempts", Integer, nullable=False, default=0),
    Column("updated_at", DateTime(timezone=True), nullable=False),
)

artifact = Table(
    "artifact", metadata,
    _of_study(),
    Column("name", String(64), primary_key=True),
    Column("content", JSON, nullable=False),
    _created_at(),
)

rating = Table(
    "rating", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("study_id", String(36), ForeignKey("study.id", ondelete="CASCADE"), nullable=True, index=True),
    Column("ride", String(200), nullable=False, index=True),   # the rated ride (study id or a label)
    Column("rater", String(200), nullable=False),
    Column("score", Float, nullable=False),                     # school mark 1..5 with ±0.3 (thesis 6.3)
    Column("comment", Text, nullable=False, default=""),
    _created_at(),
)
"""Subjective ratings of rides (thesis ch. 6.3); see ``studies.ratings``."""

track_text = Table(
    "track_text", metadata,
    Column("sha256", String(64), primary_key=True),  # of the CSV text's UTF-8 bytes
    Column("csv", Text, nullable=False),
)
"""A study's uploaded track CSVs, each text stored once however many studies ride it (a sweep's
84 cells share one); the study's config holds ``{"sha256": ...}`` in its place."""

ride = Table(
    "ride", metadata,
    Column("id", String(36), primary_key=True),
    Column("status", String(16), nullable=False, index=True),  # running | done | stopped | failed ...
    Column("mca", String(32), nullable=False),
    Column("source", String(200), nullable=False),              # "study <id>", "preset default", "file ..."
    Column("study_id", String(36), nullable=True, index=True),  # no FK: a ride outlives its study
    Column("input", String(200), nullable=False),               # the track or "udp:<port>"
    Column("cycle_ms", Float, nullable=False),
    Column("summary", JSON, nullable=False),                    # setup, counts, timing, events (no arrays)
    Column("progress", JSON(none_as_null=True), nullable=True),  # the live page's latest state
    Column("data", LargeBinary, nullable=True),                 # per-cycle arrays (``studies.rides``)
    Column("created_at", DateTime(timezone=True), nullable=False, index=True),
    Column("updated_at", DateTime(timezone=True), nullable=False),
)
"""Live rides over RSI (``live.ride``): what each commanded and how its cycles were timed."""
