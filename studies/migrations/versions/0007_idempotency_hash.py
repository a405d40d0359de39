"""``study.idempotency_hash``: the SHA-256 of the canonical request a study's ``Idempotency-Key``
came with, so the key reused with a different request is refused instead of answering the first
study.  Studies written before this revision have none (any retry with their key matches).

Revision ID: 0007
Revises: 0006
"""

import sqlalchemy as sa
from alembic import op

revision = "0007"
down_revision = "0006"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("study") as batch:
        batch.add_column(sa.Column("idempotency_hash", sa.String(64), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("study") as batch:
        batch.drop_column("idempotency_hash")
