"""Add study.length_rules and assignment.frames: videos of different lengths are paired, padded or trimmed.

``study.length_rules``: {"*": rule, task id: rule} with rule ``pad`` | ``trim`` | ``equal``; NULL is ``pad``
for every task. ``assignment.frames``: the length both videos of the pair are served at when it differs from a
video's own (NULL: each as stored).

Revision ID: 0010
Revises: 0009
Create Date: 2026-12-23 20:30:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0010'
down_revision: Union[str, Sequence[str], None] = '0009'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.add_column(sa.Column('length_rules', sa.JSON(), nullable=True))
    with op.batch_alter_table('assignment', schema=None) as batch_op:
        batch_op.add_column(sa.Column('frames', sa.Integer(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table('assignment', schema=None) as batch_op:
        batch_op.drop_column('frames')
    with op.batch_alter_table('study', schema=None) as batch_op:
        batch_op.drop_column('length_rules')
