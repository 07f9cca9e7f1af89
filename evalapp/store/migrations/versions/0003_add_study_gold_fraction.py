"""Add study.gold_fraction: the share of served pairs drawn from the admin's gold pairs.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-13 06:20:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0003'
down_revision: Union[str, Sequence[str], None] = '0002'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Existing studies serve no gold pairs (0.0) until an admin sets a share."""
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.add_column(sa.Column('gold_fraction', sa.Float(), nullable=False, server_default='0'))


def downgrade() -> None:
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.drop_column('gold_fraction')
