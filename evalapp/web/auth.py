"""Who is asking: sign-in links, the session cookie, Bearer tokens, and the login/admin guards.

A sign-in link ``/login/<token>`` puts the annotator's id in Flask's signed session cookie
(HttpOnly, SameSite=Lax) and redirects to /judge. Scripts send ``Authorization: Bearer <token>``
instead. When that header is present it is the *only* credential looked at (an invalid one is a
401, never a silent fall-back to the cookie) which is what makes exempting it from CSRF sound.
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Callable, Optional

from flask import Blueprint, abort, current_app, g, redirect, render_template, request, session, url_for
from flask.typing import ResponseReturnValue

from ..arena.cache import Bounded
from ..store.annotators import find_by_token, get_annotator, hash_token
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


# Who a token / session id belongs to, remembered for a few seconds: /api/next and the video
# Range requests come in bursts, and the lookup would otherwise be a database round trip each.
# Only hits are remembered, so a new annotator works at once; a removed one within CACHE_TTL_S. Keyed by the
# database URL and ``id(db)``: a freed Database's id can come back for another database file (tests make many),
# and two in-memory databases share a URL.
CACHE_TTL_S = 10.0
_known: Bounded[tuple, tuple[float, User]] = Bounded(10_000)


def _lookup(key: tuple, load: Callable[[], Optional[User]]) -> Optional[User]:
    now = time.monotonic()
    hit = _known.get(key)
    if hit is not None and hit[0] > now:
        return hit[1]
    user = load()
    if user is not None:
        _known.put(key, (now + CACHE_TTL_S, user))
    return user


def current_user() -> Optional[User]:
    """The signed-in annotator (cached on ``g`` for the request), or None."""
    if "user" in g:
        return g.user
    user = None
    db = get_db()
    token = bearer_token()
    if token is not None:
        def by_token() -> Optional[User]:
            a = find_by_token(db, token)
            return User(a.id, a.name, bool(a.is_admin), "bearer") if a is not None else None
        user = _lookup((db.url, id(db), "token", hash_token(token)), by_token) if token else None
    else:
        aid = session.get("annotator_id")
        if isinstance(aid, int):
            def by_id() -> Optional[User]:
                a = get_annotator(db, aid)
                return User(a.id, a.name, bool(a.is_admin), "session") if a is not None else None
            user = _lookup((db.url, id(db), "id", aid), by_id)
            if user is None:  # the annotator was removed: forget the stale cookie
                session.pop("annotator_id", None)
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
    a = find_by_token(get_db(), token)
    if a is None:
        current_app.logger.info("sign-in with an unknown token")
        return render_template("error.html", code=404, title="Sign-in link not valid",
                               message="This sign-in link is not valid. Ask the study's organiser for a new one."), 404
    session.clear()
    session["annotator_id"] = a.id
    session.permanent = True
    return redirect(url_for("judge.page"))


@bp.post("/logout")
def logout() -> ResponseReturnValue:
    session.clear()
    return render_template("error.html", code=200, title="Signed out",
                           message="You are signed out. Use your sign-in link to come back.")


@bp.app_context_processor
def _inject_user():
    return {"user": current_user()}
