"""The web layer: sign-in, the judging page and its JSON API, the admin pages.

``init_app(app)`` is called by :func:`evalapp.create_app`. It sets the session-cookie policy,
installs CSRF protection, registers the blueprints (imported here, inside the function, flaskr
style) and the error handlers that turn every failure into a 4xx/5xx with a message (JSON for
the API and video URLs, a small HTML page otherwise).

CSRF, deliberately: every state-changing request authenticated by the *session cookie* must
carry the CSRF token (``X-CSRFToken`` header from the page's meta tag, or a ``csrf_token`` form
field). A request that carries ``Authorization: Bearer <token>`` is authenticated by that header
*only* (the cookie is ignored, see :mod:`evalapp.web.auth`), and a browser never attaches such
a header to a cross-site request on its own, so there is nothing to forge: those are exempt.

Bodies are bounded before anything reads them: ``MAX_CONTENT_LENGTH`` (1 MiB) for every route, so a large
body, signed in or not, is a 413 instead of being parsed in full before the CSRF check. A view marked with
:func:`~evalapp.web.uploads.upload_limit` takes more (``MAX_UPLOAD_BYTES``, 64 MiB), and only from a signed-in admin.
"""
from __future__ import annotations

from flask import Flask, Response, abort, current_app, request
from flask_wtf.csrf import CSRFProtect
from werkzeug.routing import IntegerConverter

from ..names import MAX_ID

csrf = CSRFProtect()

UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})


class IdConverter(IntegerConverter):
    """``<int:...>`` in every route: ASCII digits only (werkzeug's ``\\d`` also takes "٣"), at most a signed
    64-bit id, so an id beyond what the database can hold is a 404 (no such row), never an OverflowError."""

    regex = r"[0-9]{1,19}"

    def __init__(self, url_map: object, *args: object, **kwargs: object) -> None:
        kwargs.setdefault("max", MAX_ID)
        super().__init__(url_map, *args, **kwargs)


def init_app(app: Flask) -> None:
    from . import admin, auth, crowd, errors, judge

    # Flask's defaults already hold keys for these, so setdefault would not apply: set them unless
    # a deployment chose a stricter value itself.
    app.config["SESSION_COOKIE_HTTPONLY"] = True
    if app.config.get("SESSION_COOKIE_SAMESITE") not in ("Lax", "Strict"):
        app.config["SESSION_COOKIE_SAMESITE"] = "Lax"
    # A judging session can last hours: the token lives as long as the session cookie.
    app.config.setdefault("WTF_CSRF_TIME_LIMIT", None)
    # We call csrf.protect() ourselves, so that Bearer-token requests can be exempt (see above).
    app.config["WTF_CSRF_CHECK_DEFAULT"] = False
    app.config.setdefault("MAX_JUDGMENT_BYTES", 16 * 1024)
    # Every body, signed in or not, is refused with 413 from its Content-Length before anything reads or parses
    # it (the CSRF check below reads the form). 1 MiB is far above any form or JSON body of the app; the views
    # marked @upload_limit (an admin's reference video) get their own limit, raised only once the admin is known.
    app.config["MAX_CONTENT_LENGTH"] = app.config.get("MAX_CONTENT_LENGTH") or 1024 * 1024
    app.config.setdefault("MAX_UPLOAD_BYTES", 64 * 1024 * 1024)
    csrf.init_app(app)

    @app.before_request
    def _upload_limit():  # before the CSRF check, which is what first reads a form
        view = current_app.view_functions.get(request.endpoint or "")
        if getattr(view, "upload_limit", False):
            user = auth.current_user()
            if user is not None and user.is_admin:
                request.max_content_length = int(current_app.config["MAX_UPLOAD_BYTES"])

    @app.before_request
    def _no_nul_bytes():  # no text column of either database holds one: the same 400 on SQLite and PostgreSQL
        if "\x00" in request.path or any("\x00" in k or "\x00" in v for k, v in request.args.items(multi=True)):
            abort(400, description="a NUL byte (%00) in the address is not a value this app can look up")

    @app.before_request
    def _csrf_for_cookie_sessions():
        # An Authorization: Bearer header, even an empty one, is the request's only credential (a wrong one is a
        # 401 from the view), so it is never checked as a cookie session is.
        if request.method in UNSAFE_METHODS and auth.bearer_token() is None:
            csrf.protect()

    @app.after_request
    def _privacy_headers(response: Response) -> Response:
        # Sign-in links carry the token in the URL: never leak it (or anything else) in a Referer.
        response.headers.setdefault("Referrer-Policy", "no-referrer")
        response.headers.setdefault("X-Content-Type-Options", "nosniff")
        response.headers.setdefault("X-Frame-Options", "DENY")
        if request.path.startswith("/api/"):
            response.headers.setdefault("Cache-Control", "no-store")
        return response

    app.url_map.converters["int"] = IdConverter  # before the blueprints' rules are bound
    app.register_blueprint(auth.bp)
    app.register_blueprint(judge.bp)
    app.register_blueprint(admin.bp)
    app.register_blueprint(crowd.bp)
    from . import jobs  # rollout jobs, reference videos, programmatic leaderboard (evalapp.rollout)

    app.register_blueprint(jobs.bp)
    from . import play  # people playing the embedded world: HUMAN videos and GROOT reference videos

    app.register_blueprint(play.bp)
    from . import pagetext

    pagetext.init_app(app)
    errors.init_app(app)
