"""Add annotator.credential_generation, annotator.disabled and annotator.removed_at: sessions that end when access ends.

A session cookie records the generation it was made under; rotating a link, disabling or removing an annotator
moves the generation on, so every older cookie is refused. ``removed_at`` marks a removed annotator whose row
(and so their judgments) is kept.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-14 09:00:00

"""
from typing import Sequence, Union

from alembic import op
import sqlalchemy as sa


# revision identifiers, used by Alembic.
revision: str = '0005'
down_revision: Union[str, Sequence[str], None] = '0004'
branch_labels: Union[str, Sequence[str], None] = None
depends_on: Union[str, Sequence[str], None] = None


def upgrade() -> None:
    """Existing annotators start at generation 0, enabled and present. Cookies made before this revision carry
    no generation and are refused: everyone signs in once more with their link."""
    with op.batch_alter_table('annotator', schema=None) as batch_op:
        batch_op.add_column(sa.Column('credential_generation', sa.Integer(), nullable=False, server_default='0'))
        batch_op.add_column(sa.Column('disabled', sa.Boolean(), nullable=False, server_default='0'))
        batch_op.add_column(sa.Column('removed_at', sa.DateTime(timezone=True), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table('annotator', schema=None) as batch_op:
        batch_op.drop_column('removed_at')
        batch_op.drop_column('disabled')
        batch_op.drop_column('credential_generation')
