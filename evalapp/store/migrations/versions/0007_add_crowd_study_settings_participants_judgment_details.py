"""Add crowd studies: study link/quota/watch-rule/question settings, the participant table, and per-judgment
criteria answers and a reason.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-22 09:00:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0007'
down_revision: Union[str, Sequence[str], None] = '0006'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Existing studies stay private (no public link), with no quota, cap or watch rule: judged as before."""
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.add_column(sa.Column('public', sa.Boolean(), nullable=False, server_default='0'))
        batch_op.add_column(sa.Column('participant_params', sa.JSON(), nullable=True))
        batch_op.add_column(sa.Column('quota', sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column('daily_cap', sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column('min_watch_s', sa.Float(), nullable=True))
        batch_op.add_column(sa.Column('min_watch_share', sa.Float(), nullable=True))
        batch_op.add_column(sa.Column('completion_code', sa.String(length=200), nullable=False, server_default=''))
        batch_op.add_column(sa.Column('completion_url', sa.String(length=1000), nullable=False, server_default=''))
        batch_op.add_column(sa.Column('instructions', sa.Text(), nullable=False, server_default=''))
        batch_op.add_column(sa.Column('require_desktop', sa.Boolean(), nullable=False, server_default='0'))
        batch_op.add_column(sa.Column('allow_both_bad', sa.Boolean(), nullable=False, server_default='0'))
        batch_op.add_column(sa.Column('criteria', sa.JSON(), nullable=True))
        batch_op.add_column(sa.Column('ask_reason', sa.Boolean(), nullable=False, server_default='0'))
    with op.batch_alter_table('judgment', schema=None) as batch_op:
        batch_op.add_column(sa.Column('criteria', sa.JSON(), nullable=True))
        batch_op.add_column(sa.Column('reason', sa.Text(), nullable=True))
    op.create_table(
        'participant',
        sa.Column('id', sa.Integer(), nullable=False),
        sa.Column('study_id', sa.Integer(), nullable=False),
        sa.Column('annotator_id', sa.Integer(), nullable=False),
        sa.Column('participant_id', sa.String(length=64), nullable=False),
        sa.Column('platform_study_id', sa.String(length=64), nullable=False),
        sa.Column('session_id', sa.String(length=64), nullable=False),
        sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
        sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
        sa.Column('completed_at', sa.DateTime(timezone=True), nullable=True),
        sa.ForeignKeyConstraint(['annotator_id'], ['annotator.id']),
        sa.ForeignKeyConstraint(['study_id'], ['study.id']),
        sa.PrimaryKeyConstraint('id'),
        sa.UniqueConstraint('annotator_id'),
        sa.UniqueConstraint('study_id', 'participant_id', name='uq_participant_study_pid'),
    )
    with op.batch_alter_table('participant', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_participant_study_id'), ['study_id'], unique=False)


def downgrade() -> None:
    with op.batch_alter_table('participant', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_participant_study_id'))
    op.drop_table('participant')
    with op.batch_alter_table('judgment', schema=None) as batch_op:
        batch_op.drop_column('reason')
        batch_op.drop_column('criteria')
    with op.batch_alter_table('study', schema=None) as batch_op:
        for col in ('ask_reason', 'criteria', 'allow_both_bad', 'require_desktop', 'instructions', 'completion_url',
                    'completion_code', 'min_watch_share', 'min_watch_s', 'daily_cap', 'quota', 'participant_params',
                    'public'):
            batch_op.drop_column(col)
