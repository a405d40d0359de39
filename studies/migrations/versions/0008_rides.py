"""Live rides over RSI: ``ride`` (setup, timing, events as JSON; per-cycle axes compressed).

Revision ID: 0008
Revises: 0007
"""

import sqlalchemy as sa
from alembic import op

revision = "0008"
down_revision = "0007"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "ride",
        sa.Column("id", sa.String(36), primary_key=True),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("mca", sa.String(32), nullable=False),
        sa.Column("source", sa.String(200), nullable=False),
        sa.Column("study_id", sa.String(36), nullable=True),
        sa.Column("input", sa.String(200), nullable=False),
        sa.Column("cycle_ms", sa.Float(), nullable=False),
        sa.Column("summary", sa.JSON(), nullable=False),
        sa.Column("progress", sa.JSON(), nullable=True),
        sa.Column("data", sa.LargeBinary(), nullable=True),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
    )
    op.create_index("ix_ride_status", "ride", ["status"])
    op.create_index("ix_ride_study_id", "ride", ["study_id"])
    op.create_index("ix_ride_created_at", "ride", ["created_at"])


def downgrade() -> None:
    op.drop_table("ride")
