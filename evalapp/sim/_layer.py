"""Chooses numba's threading layer when imported: ``evalapp/sim/__init__.py`` imports it before any module with a
parallel kernel, so the choice is made before the ray caster's first parallel loop (see threads.py)."""
from __future__ import annotations

from .threads import choose_threading_layer

# oneTBB where its wheel is installed, else workqueue (see threads.py)
THREADING_LAYER = choose_threading_layer()
