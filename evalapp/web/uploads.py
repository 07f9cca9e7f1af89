"""The mark of a view that takes an upload (an admin's reference video): ``evalapp.web.init_app`` lets its body be
up to ``MAX_UPLOAD_BYTES`` once the admin is known, where every other body stops at ``MAX_CONTENT_LENGTH``."""
from __future__ import annotations

from typing import Callable


def upload_limit(view: Callable) -> Callable:
    """Mark an admin view that takes an upload: its body may be up to ``MAX_UPLOAD_BYTES``."""
    view.upload_limit = True
    return view
