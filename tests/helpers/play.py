"""Helpers for the tests of playing the embedded world over /api/play (tests/play/conftest.py has the ``play``
fixture: an instance, its client and two signed-in users)."""
from __future__ import annotations

STEPS = 30  # an episode's step limit in the play tests: short, so that one ends within a test


def start(c, who, task="collect_wood", **kw):
    """POST /api/play/start for ``task`` as ``who`` (Bearer headers)."""
    return c.post("/api/play/start", json={"task": task, **kw}, headers=who)
