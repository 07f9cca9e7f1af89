"""Create play_permission: the annotators an admin allowed to play the embedded world on /play.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-21 09:00:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0006'
down_revision: Union[str, Sequence[str], None] = '0005'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """No annotator is allowed before an admin says so (admins may play without a row)."""
    op.create_table(
        'play_permission',
        sa.Column('annotator_id', sa.Integer(), nullable=False),
        sa.Column('granted_by', sa.String(length=120), nullable=False),
        sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(['annotator_id'], ['annotator.id'], ondelete='CASCADE'),
        sa.PrimaryKeyConstraint('annotator_id'),
    )


def downgrade() -> None:
    op.drop_table('play_permission')
