"""Simulations: ``resume_requested``, set when a finished job is extended with new stop rules.

Revision ID: 5c2e7d4a9b10
Revises: 081dc77e1412
Create Date: 2026-12-14 01:00:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "5c2e7d4a9b10"
down_revision: str | None = "081dc77e1412"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("simulations", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("resume_requested", sa.Boolean(), server_default=sa.false(), nullable=False)
        )


def downgrade() -> None:
    with op.batch_alter_table("simulations", schema=None) as batch_op:
        batch_op.drop_column("resume_requested")
