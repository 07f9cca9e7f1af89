"""The one error base of evalapp: every failure a user can cause is an :class:`EvalappError` with an HTTP status.

Why one base: the web answers any of them with its status and message (one Flask error handler) and the CLI
prints the message and exits 1 (one click handler), so no command or route needs its own try/except to turn a
domain error into a clear answer. Subclass the kind that fits; give a class its own ``status`` only when none does.
"""
from __future__ import annotations


class EvalappError(Exception):
    """A failure with a sentence for the user; ``status`` is the HTTP status the web answers with."""

    status: int = 400

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.message


class InvalidInput(EvalappError):
    """The request or file is malformed or breaks a rule (400)."""

    status = 400


class Forbidden(EvalappError):
    """The caller may not do this (403)."""

    status = 403


class NotFound(EvalappError):
    """The named thing does not exist (404)."""

    status = 404


class Conflict(EvalappError):
    """The thing exists already or clashes with what is stored (409)."""

    status = 409


class Gone(EvalappError):
    """The thing existed but has expired (410)."""

    status = 410


class Unavailable(EvalappError):
    """The server cannot do it right now (503): a missing schema, a busy resource."""

    status = 503
