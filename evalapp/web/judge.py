"""The judging page, its JSON API and the blinded video URLs.

``GET /api/next``        the next pair (re-serves an unanswered one), or ``{"assignment": null}``
``POST /api/judgments``  one answer; 201 first time, 200 with the same judgment on a repeat
``GET /v/<token>``       the video behind an opaque per-side token; only for its annotator
``POST /api/judgments/<id>/undo``  take back one's vote within 10 s (the pair is open again)

Request bodies are parsed here into plain values (types, shape, unknown keys); what a value may be
for this study and task (ties, rubric levels) is checked by :mod:`evalapp.arena.judgments`. Errors are raised as
``evalapp.errors.EvalappError`` subclasses and answered by the one handler in :mod:`evalapp.web.errors`.
"""
from __future__ import annotations

import json
from typing import Any

from flask import Blueprint, abort, current_app, jsonify, redirect, render_template, request, send_file, url_for
from flask.typing import ResponseReturnValue

from ..arena import crowd, judgments, serving, studies, videos
from ..errors import InvalidInput
from ..names import whole_number
from .auth import current_user, login_required
from .db import get_db

bp = Blueprint("judge", __name__)

BODY_KEYS = {"assignment", "outcome", "levels", "watched_ms", "criteria", "reason"}
SIDE_KEYS = {"left", "right"}


class BadRequest(InvalidInput):
    """A request body or argument of the wrong shape (400)."""


def _error(status: int, message: str):
    return jsonify({"error": status, "message": message}), status


@bp.get("/")
def index() -> ResponseReturnValue:
    user = current_user()
    if user is None:
        return render_template("error.html", code=200, title="SkillForge Arena",
                               message="Open the sign-in link you were given to start judging.")
    return render_template("home.html")


@bp.get("/judge")
@login_required
def page() -> ResponseReturnValue:
    """The judging page; ``?study=NAME`` judges that study (the admin's study page shows this link)."""
    study = request.args.get("study") or None
    if study is not None and len(study) > 120:
        raise BadRequest("study must be a study name (at most 120 characters)")
    g = crowd.gate(get_db(), current_user().id, study)
    if g.completion is not None and crowd.participant_for(get_db(), current_user().id) is not None:
        return redirect(url_for("crowd.complete", name=g.study))
    if g.progress:
        done = g.progress["done"]
    else:
        try:
            done = serving.judging_status(get_db(), current_user().id, g.study)["done"]
        except studies.NoStudy:  # the page says so once it asks for a pair
            done = serving.count_judgments(get_db(), current_user().id)
    return render_template("judge.html", done=done, quota=(g.progress or {}).get("quota"),
                           study=study or (g.study if g.progress else None))


def _served_json(p: serving.ServedPair) -> dict[str, Any]:
    return {
        "assignment": p.assignment_id,
        "task": {"id": p.task["id"], "title": p.task["title"], "description": p.task["description"],
                 "rubric": p.task["rubric"]},
        # (formatted, not url_for: two URL builds were a visible share of /api/next's time)
        "left": {"url": f"{request.script_root}/v/{p.left_token}"},
        "right": {"url": f"{request.script_root}/v/{p.right_token}"},
        "study": {"allow_ties": p.allow_ties, "ask_levels": p.ask_levels},
        "expires_at": p.expires_at.isoformat(),
        "done": p.done,
    }


@bp.get("/api/next")
@login_required
def api_next() -> ResponseReturnValue:
    study = request.args.get("study") or None
    if study is not None and len(study) > 120:
        raise BadRequest("study must be a study name (at most 120 characters)")
    user = current_user()
    db = get_db()
    g = crowd.gate(db, user.id, study)  # a participant's own study; a met quota or daily cap instead of a pair
    if g.completion is not None or g.capped is not None:
        return jsonify({"assignment": None, "done": g.progress["done"], "progress": g.progress,
                        "completion": g.completion, "message": g.capped or "You have finished this study. Thank you!"})
    p = serving.next_assignment(db, user.id, ttl_s=float(current_app.config["ASSIGNMENT_TTL_S"]), study=g.study)
    if p is None:
        status = serving.judging_status(db, user.id, g.study)
        message = f"There are no more pairs for you to judge in {status['study']!r} right now. Thank you!"
        if status["next_study"]:
            message += f" The study {status['next_study']!r} still has pairs for you."
        why = serving.why_nothing(db, g.study) if user.is_admin else ""
        return jsonify({"assignment": None, "done": status["done"], "next_study": status["next_study"],
                        "next_url": url_for("judge.page", study=status["next_study"]) if status["next_study"] else None,
                        "message": f"{message} {why}" if why else message})
    out = _served_json(p)
    if g.progress is not None:
        out["done"], out["progress"] = g.progress["done"], g.progress
    out["vote"] = g.vote
    return jsonify(out)


def _parse_sides(body: dict, key: str) -> dict[str, Any]:
    value = body.get(key)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise BadRequest(f"{key} must be an object like {{\"left\": ..., \"right\": ...}}")
    unknown = set(value) - SIDE_KEYS
    if unknown:
        raise BadRequest(f"{key} may only have the keys left and right, not {', '.join(sorted(map(str, unknown)))}")
    return value


def parse_judgment_body(raw: bytes) -> dict[str, Any]:
    """Parse a POST /api/judgments body into the arguments of :func:`judgments.submit_judgment`."""
    if not raw.strip():
        raise BadRequest("send a JSON object: {\"assignment\": ID, \"outcome\": \"left\"|\"right\"|\"tie\"}")
    try:
        body = json.loads(raw)
    except (ValueError, RecursionError) as e:
        raise BadRequest(f"the body is not valid JSON ({type(e).__name__}: {str(e)[:120]})") from None
    if not isinstance(body, dict):
        raise BadRequest(f"the body must be a JSON object, not a {type(body).__name__}")
    unknown = set(body) - BODY_KEYS
    if unknown:
        raise BadRequest(f"unknown keys: {', '.join(sorted(unknown))} (allowed: {', '.join(sorted(BODY_KEYS))})")
    aid = body.get("assignment")
    if isinstance(aid, bool) or not isinstance(aid, int):
        raise BadRequest("assignment must be the integer id returned by /api/next")
    whole_number(aid, "assignment (the id returned by /api/next)", lo=1, error=BadRequest)
    outcome = body.get("outcome")
    if not isinstance(outcome, str) or outcome not in judgments.OUTCOMES:
        raise BadRequest(f"outcome must be one of {', '.join(judgments.OUTCOMES)}")
    return {"assignment_id": aid, "outcome": outcome, "levels": _parse_sides(body, "levels"),
            "watched_ms": _parse_sides(body, "watched_ms"), "criteria": body.get("criteria"),
            "reason": body.get("reason")}


@bp.post("/api/judgments")
@login_required
def api_judgments() -> ResponseReturnValue:
    limit = int(current_app.config["MAX_JUDGMENT_BYTES"])
    if (request.content_length or 0) > limit:
        return _error(413, "the body is too large for a judgment")
    raw = request.stream.read(limit + 1)  # bounded even for a chunked body without Content-Length
    if len(raw) > limit:
        return _error(413, "the body is too large for a judgment")
    args = parse_judgment_body(raw)
    view, created = judgments.submit_judgment(get_db(), current_user().id, **args)
    done = view.pop("done")
    return jsonify({"judgment": view, "created": created, "done": done}), (201 if created else 200)


@bp.post("/api/judgments/<int:assignment_id>/undo")
@login_required
def api_undo(assignment_id: int) -> ResponseReturnValue:
    """Take back one's vote within 10 s of casting it (the page's Undo): the pair is open again, and the next vote
    on it is the one stored (409 once too late or when there is no vote)."""
    out = judgments.undo_judgment(get_db(), current_user().id, assignment_id,
                                  ttl_s=float(current_app.config["ASSIGNMENT_TTL_S"]))
    return jsonify(out)


_MIMETYPES = {".mp4": "video/mp4", ".webm": "video/webm", ".mov": "video/mp4", ".m4v": "video/mp4"}


@bp.get("/v/<token>")
def video(token: str) -> ResponseReturnValue:
    """Serve a blinded video: 404 for anyone but the annotator it was served to.

    Only what cannot identify the agent goes out: no file name (the download name is the side),
    an ETag made of the opaque token and Last-Modified = when the pair was served (a file's own
    mtime would group videos by import batch, i.e. by agent).
    """
    user = current_user()
    vf = videos.video_for_token(get_db(), token, user.id if user else None, current_app.config["VIDEO_DIR"])
    if vf is None:
        abort(404, description="no such video")
    if not vf.path.is_file():
        current_app.logger.error("video file missing from the store: %s", vf.path)
        abort(404, description="no such video")
    mimetype = _MIMETYPES.get(vf.path.suffix.lower(), "application/octet-stream")
    ext = ".webm" if mimetype == "video/webm" else ".mp4"
    resp = send_file(vf.path, mimetype=mimetype, conditional=True, etag=token, last_modified=vf.served_at,
                     download_name=f"{vf.side}{ext}", max_age=3600)
    resp.headers["Cache-Control"] = "private, max-age=3600"
    resp.headers["Accept-Ranges"] = "bytes"
    return resp
