"""Add study.places (at most N participants), study.return_url (where a participant of a full study is sent back
to) and participant.address_key (a keyed hash of the client address that made it, for the per-address limit on
new participants), indexed with its time; assignment.left_fetched_at / right_fetched_at (when each video was
first asked for: a crowd completion needs both loaded); index video by (agent_id, task_id, id), the order of the admin video
list, which sorted every row for each page before.

Revision ID: 0011
Revises: 0010
Create Date: 2026-12-23 21:00:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0011'
down_revision: Union[str, Sequence[str], None] = '0010'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.add_column(sa.Column('places', sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column('return_url', sa.String(length=1000), server_default='', nullable=False))
    with op.batch_alter_table('participant', schema=None) as batch_op:
        batch_op.add_column(sa.Column('address_key', sa.String(length=64), server_default='', nullable=False))
        batch_op.create_index('ix_participant_address_key', ['address_key', 'created_at'], unique=False)
    op.create_index('ix_video_agent_task_id', 'video', ['agent_id', 'task_id', 'id'], unique=False)
    with op.batch_alter_table('assignment', schema=None) as batch_op:
        batch_op.add_column(sa.Column('left_fetched_at', sa.DateTime(timezone=True), nullable=True))
        batch_op.add_column(sa.Column('right_fetched_at', sa.DateTime(timezone=True), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table('assignment', schema=None) as batch_op:
        batch_op.drop_column('right_fetched_at')
        batch_op.drop_column('left_fetched_at')
    op.drop_index('ix_video_agent_task_id', table_name='video')
    with op.batch_alter_table('participant', schema=None) as batch_op:
        batch_op.drop_index('ix_participant_address_key')
        batch_op.drop_column('address_key')
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.drop_column('return_url')
        batch_op.drop_column('places')
