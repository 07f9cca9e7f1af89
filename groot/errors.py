"""The one error base of groot: a failure a user can cause (a bad episode folder, an unusable checkpoint) is a
:class:`GrootError` whose message names the file and the problem.

groot imports nothing from evalapp, so it has its own base; the groot command prints the message and exits 1, and
evalapp catches ``GrootError`` where it loads groot's files.
"""
from __future__ import annotations


class GrootError(Exception):
    """A failure with a sentence for the user."""
