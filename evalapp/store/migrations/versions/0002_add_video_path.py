"""Add video.path: where the stored file lives under VIDEO_DIR, recorded rather than guessed from the hash.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13 05:07:52.198195

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0002'
down_revision: Union[str, Sequence[str], None] = '0001'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Add the column; rows stored before it were all MP4 at ``<sha[:2]>/<sha>.mp4``."""
    with op.batch_alter_table('video', schema=None) as batch_op:
        batch_op.add_column(sa.Column('path', sa.String(length=200), nullable=False, server_default=''))
    op.execute("UPDATE video SET path = substr(sha256, 1, 2) || '/' || sha256 || '.mp4' WHERE path = ''")


def downgrade() -> None:
    with op.batch_alter_table('video', schema=None) as batch_op:
        batch_op.drop_column('path')
