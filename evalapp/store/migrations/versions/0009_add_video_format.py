"""Add video.format: the serving format a stored file was written in; only the current format is served.

Rows stored before have no format (NULL): they were remuxed from whatever made them, so they are not served
until re-imported (or re-made by a rollout) into the serving format.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-14 12:00:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0009'
down_revision: Union[str, Sequence[str], None] = '0008'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    with op.batch_alter_table('video', schema=None) as batch_op:
        batch_op.add_column(sa.Column('format', sa.String(length=40), nullable=True))
        batch_op.create_index(batch_op.f('ix_video_format'), ['format'], unique=False)


def downgrade() -> None:
    with op.batch_alter_table('video', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_video_format'))
        batch_op.drop_column('format')
