"""Whether the robot can drive a trial's ride: ``trial.drivable`` and ``study.best_drivable``.

The KRSS check (reach, axis ranges, speeds and accelerations of the KR 500-1) of the trial's ride;
an undrivable ride is infeasible (``feasible`` false) whatever its G1.  NULL for trials stored
before the check existed (and failed ones); the study keeps its best trial's, for the MF table.

Revision ID: 0006
Revises: 0005
"""

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.add_column("trial", sa.Column("drivable", sa.Boolean(), nullable=True))
    op.add_column("study", sa.Column("best_drivable", sa.Boolean(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("trial") as batch:
        batch.drop_column("drivable")
    with op.batch_alter_table("study") as batch:
        batch.drop_column("best_drivable")
