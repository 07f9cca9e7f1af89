"""Every failure answers with a status and a sentence: JSON for the API and video URLs, HTML for pages.

One handler for every :class:`evalapp.errors.EvalappError` (its ``status`` and message), so no route needs a
try/except to turn a domain error into an answer. Why a catch-all for the rest: the house rule is that nothing an annotator sends produces a traceback; an
unexpected exception is logged with its traceback on the server and answered with a plain 500.
"""
from __future__ import annotations

from flask import Flask, jsonify, make_response, render_template, request
from werkzeug.exceptions import HTTPException
from werkzeug.http import HTTP_STATUS_CODES

from ..errors import EvalappError
from ..store.db import ValueNotStorable


def wants_json() -> bool:
    if request.path.startswith(("/api/", "/v/")):
        return True
    best = request.accept_mimetypes.best_match(["text/html", "application/json"])
    return best == "application/json" and request.accept_mimetypes[best] > request.accept_mimetypes["text/html"]


def _respond(code: int, title: str, message: str):
    if wants_json():
        return make_response(jsonify({"error": code, "message": message}), code)
    return make_response(render_template("error.html", code=code, title=title, message=message), code)


def init_app(app: Flask) -> None:
    @app.errorhandler(HTTPException)
    def _http_error(e: HTTPException):
        response = _respond(e.code or 500, e.name, e.description or e.name)
        if e.code == 405 and e.valid_methods:
            response.headers["Allow"] = ", ".join(e.valid_methods)
        return response

    @app.errorhandler(EvalappError)
    def _domain_error(e: EvalappError):
        return _respond(e.status, HTTP_STATUS_CODES.get(e.status, "Error"), str(e))

    @app.errorhandler(ValueNotStorable)
    def _not_storable(e: ValueNotStorable):  # PostgreSQL refuses what SQLite would only not find: same answer, 4xx
        detail = str(getattr(e, "orig", None) or e).splitlines()[0][:200]
        return _respond(400, "Bad Request", f"a value in the request cannot be stored or looked up: {detail}")

    @app.errorhandler(Exception)
    def _unexpected(e: Exception):
        if isinstance(e, HTTPException):  # pragma: no cover - routed above
            return _http_error(e)
        app.logger.exception("unexpected error on %s %s", request.method, request.path)
        return _respond(500, HTTP_STATUS_CODES[500], "something went wrong on the server; it has been logged")
