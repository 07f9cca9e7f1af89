"""Create the tables of the first schema: tasks, agents, videos, studies, annotators, assignments,
judgments, gold pairs, jobs.

Revision ID: 0001
Revises: 
Create Date: 2026-12-13 05:07:43.574183

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0001'
down_revision: Union[str, Sequence[str], None] = None
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Upgrade schema: the tables in the order their foreign keys need."""
    _create_agents_annotators_jobs()
    _create_studies_tasks_videos()
    _create_assignments_gold_judgments()


def _create_agents_annotators_jobs() -> None:
    op.create_table('agent',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=120), nullable=False),
    sa.Column('kind', sa.String(length=20), nullable=False),
    sa.Column('settings', sa.JSON(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('name')
    )
    op.create_table('annotator',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=120), nullable=False),
    sa.Column('token_hash', sa.String(length=64), nullable=False),
    sa.Column('is_admin', sa.Boolean(), nullable=False),
    sa.Column('excluded', sa.Boolean(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('name'),
    sa.UniqueConstraint('token_hash')
    )
    op.create_table('job',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('kind', sa.String(length=20), nullable=False),
    sa.Column('params', sa.JSON(), nullable=False),
    sa.Column('status', sa.String(length=20), nullable=False),
    sa.Column('done', sa.Integer(), nullable=False),
    sa.Column('total', sa.Integer(), nullable=False),
    sa.Column('error', sa.Text(), nullable=False),
    sa.Column('cancel_requested', sa.Boolean(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('started_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('finished_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('heartbeat_at', sa.DateTime(timezone=True), nullable=True),
    sa.PrimaryKeyConstraint('id')
    )
    with op.batch_alter_table('job', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_job_status'), ['status'], unique=False)


def _create_studies_tasks_videos() -> None:
    op.create_table('study',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('name', sa.String(length=120), nullable=False),
    sa.Column('agents', sa.JSON(), nullable=True),
    sa.Column('tasks', sa.JSON(), nullable=True),
    sa.Column('allow_ties', sa.Boolean(), nullable=False),
    sa.Column('ask_levels', sa.Boolean(), nullable=False),
    sa.Column('scheduler', sa.String(length=20), nullable=False),
    sa.Column('repeat_fraction', sa.Float(), nullable=False),
    sa.Column('active', sa.Boolean(), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('name')
    )
    op.create_table('task',
    sa.Column('id', sa.String(length=80), nullable=False),
    sa.Column('group', sa.String(length=20), nullable=False),
    sa.Column('title', sa.String(length=200), nullable=False),
    sa.Column('description', sa.Text(), nullable=False),
    sa.Column('precondition', sa.Text(), nullable=False),
    sa.Column('skill_assessed', sa.Text(), nullable=False),
    sa.Column('rubric', sa.JSON(), nullable=False),
    sa.Column('source', sa.String(length=200), nullable=False),
    sa.Column('updated_at', sa.DateTime(timezone=True), nullable=False),
    sa.PrimaryKeyConstraint('id')
    )
    with op.batch_alter_table('task', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_task_group'), ['group'], unique=False)

    op.create_table('video',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('sha256', sa.String(length=64), nullable=False),
    sa.Column('source_sha256', sa.String(length=64), nullable=False),
    sa.Column('agent_id', sa.Integer(), nullable=False),
    sa.Column('task_id', sa.String(length=80), nullable=False),
    sa.Column('original_name', sa.String(length=500), nullable=False),
    sa.Column('duration_s', sa.Float(), nullable=False),
    sa.Column('frames', sa.Integer(), nullable=False),
    sa.Column('width', sa.Integer(), nullable=False),
    sa.Column('height', sa.Integer(), nullable=False),
    sa.Column('codec', sa.String(length=40), nullable=False),
    sa.Column('size_bytes', sa.Integer(), nullable=False),
    sa.Column('origin', sa.String(length=20), nullable=False),
    sa.Column('seed', sa.Integer(), nullable=True),
    sa.Column('episode', sa.Integer(), nullable=True),
    sa.Column('level', sa.Integer(), nullable=True),
    sa.Column('success', sa.Boolean(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['agent_id'], ['agent.id'], ),
    sa.ForeignKeyConstraint(['task_id'], ['task.id'], ),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('agent_id', 'task_id', 'sha256', name='uq_video_agent_task_sha')
    )
    with op.batch_alter_table('video', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_video_agent_id'), ['agent_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_video_seed'), ['seed'], unique=False)
        batch_op.create_index(batch_op.f('ix_video_sha256'), ['sha256'], unique=False)
        batch_op.create_index(batch_op.f('ix_video_source_sha256'), ['source_sha256'], unique=False)
        batch_op.create_index(batch_op.f('ix_video_task_id'), ['task_id'], unique=False)


def _create_assignments_gold_judgments() -> None:
    op.create_table('assignment',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('study_id', sa.Integer(), nullable=False),
    sa.Column('annotator_id', sa.Integer(), nullable=False),
    sa.Column('task_id', sa.String(length=80), nullable=False),
    sa.Column('left_video_id', sa.Integer(), nullable=False),
    sa.Column('right_video_id', sa.Integer(), nullable=False),
    sa.Column('left_token', sa.String(length=64), nullable=False),
    sa.Column('right_token', sa.String(length=64), nullable=False),
    sa.Column('repeat_of_id', sa.Integer(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('expires_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['annotator_id'], ['annotator.id'], ),
    sa.ForeignKeyConstraint(['left_video_id'], ['video.id'], ),
    sa.ForeignKeyConstraint(['repeat_of_id'], ['assignment.id'], ),
    sa.ForeignKeyConstraint(['right_video_id'], ['video.id'], ),
    sa.ForeignKeyConstraint(['study_id'], ['study.id'], ),
    sa.ForeignKeyConstraint(['task_id'], ['task.id'], ),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('left_token'),
    sa.UniqueConstraint('right_token')
    )
    with op.batch_alter_table('assignment', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_assignment_annotator_id'), ['annotator_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_assignment_left_video_id'), ['left_video_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_assignment_repeat_of_id'), ['repeat_of_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_assignment_right_video_id'), ['right_video_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_assignment_study_id'), ['study_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_assignment_task_id'), ['task_id'], unique=False)

    op.create_table('gold_pair',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('video_a_id', sa.Integer(), nullable=False),
    sa.Column('video_b_id', sa.Integer(), nullable=False),
    sa.Column('expected', sa.String(length=8), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['video_a_id'], ['video.id'], ),
    sa.ForeignKeyConstraint(['video_b_id'], ['video.id'], ),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('video_a_id', 'video_b_id', name='uq_gold_pair')
    )
    with op.batch_alter_table('gold_pair', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_gold_pair_video_a_id'), ['video_a_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_gold_pair_video_b_id'), ['video_b_id'], unique=False)

    op.create_table('judgment',
    sa.Column('id', sa.Integer(), nullable=False),
    sa.Column('assignment_id', sa.Integer(), nullable=False),
    sa.Column('study_id', sa.Integer(), nullable=False),
    sa.Column('annotator_id', sa.Integer(), nullable=False),
    sa.Column('outcome', sa.String(length=8), nullable=False),
    sa.Column('left_level', sa.Integer(), nullable=True),
    sa.Column('right_level', sa.Integer(), nullable=True),
    sa.Column('left_watched_ms', sa.Integer(), nullable=True),
    sa.Column('right_watched_ms', sa.Integer(), nullable=True),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.ForeignKeyConstraint(['annotator_id'], ['annotator.id'], ),
    sa.ForeignKeyConstraint(['assignment_id'], ['assignment.id'], ),
    sa.ForeignKeyConstraint(['study_id'], ['study.id'], ),
    sa.PrimaryKeyConstraint('id'),
    sa.UniqueConstraint('assignment_id')
    )
    with op.batch_alter_table('judgment', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_judgment_annotator_id'), ['annotator_id'], unique=False)
        batch_op.create_index(batch_op.f('ix_judgment_created_at'), ['created_at'], unique=False)
        batch_op.create_index(batch_op.f('ix_judgment_study_id'), ['study_id'], unique=False)



def downgrade() -> None:
    """Downgrade schema."""
    with op.batch_alter_table('judgment', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_judgment_study_id'))
        batch_op.drop_index(batch_op.f('ix_judgment_created_at'))
        batch_op.drop_index(batch_op.f('ix_judgment_annotator_id'))

    op.drop_table('judgment')
    with op.batch_alter_table('gold_pair', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_gold_pair_video_b_id'))
        batch_op.drop_index(batch_op.f('ix_gold_pair_video_a_id'))

    op.drop_table('gold_pair')
    with op.batch_alter_table('assignment', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_assignment_task_id'))
        batch_op.drop_index(batch_op.f('ix_assignment_study_id'))
        batch_op.drop_index(batch_op.f('ix_assignment_right_video_id'))
        batch_op.drop_index(batch_op.f('ix_assignment_repeat_of_id'))
        batch_op.drop_index(batch_op.f('ix_assignment_left_video_id'))
        batch_op.drop_index(batch_op.f('ix_assignment_annotator_id'))

    op.drop_table('assignment')
    with op.batch_alter_table('video', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_video_task_id'))
        batch_op.drop_index(batch_op.f('ix_video_source_sha256'))
        batch_op.drop_index(batch_op.f('ix_video_sha256'))
        batch_op.drop_index(batch_op.f('ix_video_seed'))
        batch_op.drop_index(batch_op.f('ix_video_agent_id'))

    op.drop_table('video')
    with op.batch_alter_table('task', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_task_group'))

    op.drop_table('task')
    op.drop_table('study')
    with op.batch_alter_table('job', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_job_status'))

    op.drop_table('job')
    op.drop_table('annotator')
    op.drop_table('agent')
