"""Who is asking: sign-in links, the session cookie, Bearer tokens, and the login/admin guards.

A sign-in link ``/login/<token>`` puts the annotator's id and credential generation in Flask's signed
session cookie (HttpOnly, SameSite=Lax) and redirects to /judge; the cookie is accepted only while that
generation is the annotator's current one (see :mod:`evalapp.store.annotators`). Scripts send
``Authorization: Bearer <token>`` instead. When that header is present it is the *only* credential looked
at (an invalid one is a 401, never a silent fall-back to the cookie) which is what makes exempting it from
CSRF sound.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Optional

from flask import Blueprint, abort, current_app, g, redirect, render_template, request, session, url_for
from flask.typing import ResponseReturnValue

from ..store.annotators import session_user, token_user
from .db import get_db

bp = Blueprint("auth", __name__)


@dataclass(frozen=True)
class User:
    id: int
    name: str
    is_admin: bool
    via: str  # "session" | "bearer"


def bearer_token() -> Optional[str]:
    """The token of an ``Authorization: Bearer`` header, or None when there is no such header."""
    header = request.headers.get("Authorization", "")
    scheme, _, value = header.partition(" ")
    if scheme.lower() != "bearer":
        return None
    return value.strip() or ""


SESSION_KEYS = ("annotator_id", "credential_generation")


def current_user() -> Optional[User]:
    """The signed-in annotator (cached on ``g`` for the request), or None.

    Looked up in the database on every request, never remembered across requests: access that ends (a new link,
    disable, remove; possibly from another process, the CLI) must end for the very next request. It is one
    prebuilt primary-key (cookie) or unique-index (token) probe."""
    if "user" in g:
        return g.user
    user = None
    db = get_db()
    token = bearer_token()
    if token is not None:
        c = token_user(db, token) if token else None
        user = User(c.id, c.name, c.is_admin, "bearer") if c is not None else None
    else:
        aid, gen = (session.get(k) for k in SESSION_KEYS)
        if type(aid) is int and type(gen) is int:  # bool is an int too: only what login() stored
            c = session_user(db, aid, gen)
            user = User(c.id, c.name, c.is_admin, "session") if c is not None else None
        if user is None and any(k in session for k in SESSION_KEYS):
            session.clear()  # a cookie of an ended generation (or from before generations): forget it
    g.user = user
    return user


def login_required(view: Callable) -> Callable:
    @functools.wraps(view)
    def wrapped(*args, **kwargs):
        if current_user() is None:
            if bearer_token() is not None:
                abort(401, description="the Bearer token is not valid")
            abort(401, description="not signed in: open the sign-in link you were given")
        return view(*args, **kwargs)
    return wrapped


def admin_required(view: Callable) -> Callable:
    @functools.wraps(view)
    @login_required
    def wrapped(*args, **kwargs):
        if not current_user().is_admin:
            abort(403, description="this page is for admins")
        return view(*args, **kwargs)
    return wrapped


@bp.get("/login/<token>")
def login(token: str) -> ResponseReturnValue:
    a = token_user(get_db(), token)
    if a is None:
        current_app.logger.info("sign-in with an unknown token")
        return render_template("error.html", code=404, title="Sign-in link not valid",
                               message="This sign-in link is not valid. Ask the study's organiser for a new one."), 404
    session.clear()
    session["annotator_id"] = a.id
    session["credential_generation"] = a.generation  # the cookie is valid for this generation only
    session.permanent = True
    return redirect(url_for("judge.page"))


@bp.post("/logout")
def logout() -> ResponseReturnValue:
    """End this browser's session. A request with a Bearer header is authenticated by that header alone (the
    cookie is ignored, as on every route, which is also why it needs no CSRF token), so it cannot end a cookie
    session: an invalid token is a 401, a valid one a 400, and the cookie is left as it was."""
    if bearer_token() is not None:
        if current_user() is None:
            abort(401, description="the Bearer token is not valid")
        abort(400, description="a Bearer token is not a session: there is nothing to sign out (a new link "
                               "from `evalapp annotator link NAME` ends the token)")
    session.clear()
    return render_template("error.html", code=200, title="Signed out",
                           message="You are signed out. Use your sign-in link to come back.")


@bp.app_context_processor
def _inject_user():
    return {"user": current_user()}
