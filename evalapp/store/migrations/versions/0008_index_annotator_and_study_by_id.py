"""Index an annotator's assignments and a study's judgments by (owner, id): newest-first and min/max walks on
PostgreSQL (SQLite's one-column indexes already held the rowid, so its plans do not change).

Revision ID: 0008
Revises: 0007
Create Date: 2027-01-10 10:30:00

"""
from typing import Sequence, Union

from alembic import op


# revision identifiers, used by Alembic.
revision: str = '0008'
down_revision: Union[str, Sequence[str], None] = '0007'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Same index names, one more column; plain DROP/CREATE INDEX (no table rebuild) on both backends."""
    op.drop_index('ix_assignment_annotator_id', table_name='assignment')
    op.create_index('ix_assignment_annotator_id', 'assignment', ['annotator_id', 'id'], unique=False)
    op.drop_index('ix_judgment_study_id', table_name='judgment')
    op.create_index('ix_judgment_study_id', 'judgment', ['study_id', 'id'], unique=False)


def downgrade() -> None:
    op.drop_index('ix_judgment_study_id', table_name='judgment')
    op.create_index('ix_judgment_study_id', 'judgment', ['study_id'], unique=False)
    op.drop_index('ix_assignment_annotator_id', table_name='assignment')
    op.create_index('ix_assignment_annotator_id', 'assignment', ['annotator_id'], unique=False)
