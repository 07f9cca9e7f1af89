"""Create video_actions: the actions behind a video, one per step (rollouts' and imported MineStudio recordings').

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-20 09:00:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0004'
down_revision: Union[str, Sequence[str], None] = '0003'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Videos stored before have no actions (no row): the actions of earlier rollouts were never kept."""
    op.create_table(
        'video_actions',
        sa.Column('video_id', sa.Integer(), nullable=False),
        sa.Column('source', sa.String(length=20), nullable=False),
        sa.Column('steps', sa.Integer(), nullable=False),
        sa.Column('reset_frame', sa.Boolean(), nullable=False),
        sa.Column('actions', sa.JSON(), nullable=False),
        sa.Column('actions_sha256', sa.String(length=64), nullable=False),
        sa.Column('rewards', sa.JSON(), nullable=True),
        sa.Column('total_reward', sa.Float(), nullable=True),
        sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(['video_id'], ['video.id'], ondelete='CASCADE'),
        sa.PrimaryKeyConstraint('video_id'),
    )


def downgrade() -> None:
    op.drop_table('video_actions')
