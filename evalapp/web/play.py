"""The play page: a person plays a task in the embedded world (:mod:`evalapp.play.session`) for admins and the
annotators an admin allowed.

``GET  /play?task=ID[&episode=K][&base=S]``  the page (task, rubric, level, time left, Start, Finish)
``POST /api/play/start``                     ``{"task", "episode", "base", "mode": "video"|"reference"}`` -> tab token
``GET  /api/play/<sid>/frame?tab=&after=N``  the first frame after step N as JPEG (long poll, up to 2 steps); its state
                                             as JSON in the ``X-Play`` header
``POST /api/play/<sid>/input``               ``{"tab", "seq", "action": {MineRL dict}, "pressed": [...]}``
``POST /api/play/<sid>/finish | discard``    ``{"tab"}``; ``resume`` gives a new tab token once the old tab went quiet
``GET  /api/play/mine``                      the player's unfinished episode, if any
``GET  /play/actions/<video_id>.jsonl``      a stored video's actions, one MineRL step a line (admins)

Why long-polled JPEGs and input posts rather than WebSockets: waitress (what ``make run`` serves with) speaks plain
HTTP/1.1 only. See docs/web.md for the measured frame rate and input-to-frame latency.
"""
from __future__ import annotations

import json
import threading
from typing import TYPE_CHECKING

from flask import Blueprint, Response, current_app, jsonify, redirect, render_template, request, url_for
from flask.typing import ResponseReturnValue

from ..errors import Forbidden, InvalidInput, Unavailable
from ..names import whole_number
from .auth import admin_required, current_user, login_required
from .db import get_db

if TYPE_CHECKING:
    from ..play.registry import PlayRegistry
    from ..play.session import PlaySession
    from .auth import User

bp = Blueprint("play", __name__)

EXTENSION = "evalapp.play"
MAX_BODY = 8 * 1024
_make_lock = threading.Lock()


def registry() -> PlayRegistry:
    """The app's :class:`~evalapp.play.registry.PlayRegistry`, made on first use from the PLAY_* settings."""
    from ..agents.references import References
    from ..config import references_dir
    from ..play.registry import PlayRegistry
    from ..play.session import PlaySettings
    from ..media.writer import parse_size

    reg = current_app.extensions.get(EXTENSION)
    if reg is None:
        with _make_lock:
            reg = current_app.extensions.get(EXTENSION)
            if reg is None:
                c = current_app.config
                settings = PlaySettings(size=parse_size(c.get("PLAY_SIZE", "640x360")),
                                        steps=int(c.get("PLAY_STEPS") or 600),
                                        pause_s=float(c.get("PLAY_PAUSE_S", 2.0)),
                                        abandon_s=float(c.get("PLAY_ABANDON_S", 900.0)),
                                        max_sessions=int(c.get("PLAY_MAX_SESSIONS", 4)),
                                        keep_ended=int(c.get("PLAY_KEEP_ENDED", 16)),
                                        keep_ended_s=float(c.get("PLAY_KEEP_ENDED_S", 600.0)))
                reg = PlayRegistry(get_db(), c["VIDEO_DIR"], References(references_dir(c)), settings)
                current_app.extensions[EXTENSION] = reg
    return reg


def episode_steps(task: str, mode: str = "video") -> tuple[int, str]:
    """How many steps an episode of ``task`` records, and why: the length most of the task's videos in the instance
    have (so the HUMAN video is judged beside theirs without padding), else the default (``PLAY_STEPS``, 600). A
    ``PLAY_STEPS`` set in the configuration, or a reference video (GROOT's 128-frame goal is cut from it), takes
    the configured length."""
    from ..store.judging import usual_frames
    from ..media.video_format import SERVING

    steps = registry().settings.steps
    if mode == "video" and not current_app.config.get("PLAY_STEPS"):
        usual = usual_frames(get_db(), task, SERVING.key)
        if usual:
            return usual, f"the length most of the {task} videos here have ({usual} frames)"
        return steps, f"no {task} video is stored yet, so the default length"
    return steps, "the configured length"


def _player() -> User:
    from ..store.play_permissions import may_play

    user = current_user()
    if not may_play(get_db(), user.id):
        raise Forbidden("you may not play here: an admin can allow you on /play (or `evalapp play allow "
                        f"{user.name}`)")
    return user


# What a forwarded /api/play/ request and its answer carry (the rest is the hop's own).
FORWARD_HEADERS = ("Authorization", "Cookie", "X-CSRFToken", "Content-Type", "Accept", "User-Agent")
ANSWER_HEADERS = ("Content-Type", "X-Play", "Cache-Control", "Set-Cookie", "Retry-After")


@bp.before_app_request
def _forward_play() -> ResponseReturnValue | None:
    """Under ``serve --processes N`` every episode lives in the first child (``PLAY_FORWARD_PORT`` is its loopback
    port in the others): an /api/play/ request that reached another child is sent there as it came, with its
    cookie or token (that child checks it, and the CSRF token, as for any request) and answered with what it says.
    A frame request waits there at most one world step, so the forwarding thread is held no longer."""
    port = current_app.config.get("PLAY_FORWARD_PORT")
    if not port or not request.path.startswith("/api/play/"):
        return None
    import http.client

    body = request.get_data() if request.method == "POST" else None  # bounded by MAX_CONTENT_LENGTH
    headers = {k: v for k in FORWARD_HEADERS if (v := request.headers.get(k)) is not None}
    conn = http.client.HTTPConnection("127.0.0.1", int(port), timeout=120)  # a start makes a world: seconds
    try:
        conn.request(request.method, request.full_path if request.query_string else request.path, body, headers)
        answer = conn.getresponse()
        data = answer.read()
    except OSError as e:
        raise Unavailable(f"the process that runs /play episodes does not answer ({e}): try again shortly") from None
    finally:
        conn.close()
    out = Response(data, status=answer.status)
    for k in ANSWER_HEADERS:
        for v in answer.headers.get_all(k) or []:
            if k == "Content-Type":
                out.headers[k] = v
            else:
                out.headers.add(k, v)
    return out


def _body() -> dict:
    if (request.content_length or 0) > MAX_BODY:
        raise InvalidInput(f"the body is larger than {MAX_BODY} bytes")
    raw = request.stream.read(MAX_BODY + 1)
    if len(raw) > MAX_BODY:
        raise InvalidInput(f"the body is larger than {MAX_BODY} bytes")
    try:
        body = json.loads(raw or b"{}")
    except (ValueError, RecursionError) as e:
        raise InvalidInput(f"the body is not valid JSON ({type(e).__name__}: {str(e)[:120]})") from None
    if not isinstance(body, dict):
        raise InvalidInput(f"the body must be a JSON object, not a {type(body).__name__}")
    return body


def _tab(body: dict) -> str:
    tab = body.get("tab")
    if not isinstance(tab, str) or not tab or len(tab) > 64:
        raise InvalidInput("tab must be the tab token /api/play/start or resume gave this page")
    return tab


def _session(sid: str) -> PlaySession:
    return registry().get(sid, _player().id)


def _known_tasks() -> set[str]:
    from ..sim.tasks import TASKS

    return set(TASKS)


@bp.get("/play")
@login_required
def page() -> ResponseReturnValue:
    from ..play.session import check_task
    from ..sim.tasks import SPECS, TASKS

    user = _player()
    task = request.args.get("task")
    episode = whole_number(request.args.get("episode", "0"), "episode", hi=10_000)
    base = whole_number(request.args.get("base", "0"), "base seed", hi=2**31 - 1)
    if task is not None:
        check_task(task)
    tasks = [{"id": t, "title": SPECS[t].title, "group": SPECS[t].group} for t in sorted(TASKS)]
    spec = SPECS[task] if task else None
    people = None
    if user.is_admin:
        from ..store.play_permissions import players

        people = players(get_db())
    steps, steps_why = episode_steps(task) if task else (registry().settings.steps, "")
    return render_template("play.html", task=task, spec=spec, episode=episode, base=base, tasks=tasks,
                           settings=registry().settings, people=people, steps=steps, steps_why=steps_why)


@bp.post("/play/permissions")
@admin_required
def permissions() -> ResponseReturnValue:
    from ..store.play_permissions import set_play_permission

    allow = request.form.get("allow")
    if allow not in ("0", "1"):
        raise InvalidInput("allow must be 1 (allow) or 0 (stop allowing)")
    set_play_permission(get_db(), request.form.get("name", ""), allow == "1", granted_by=current_user().name)
    return redirect(url_for("play.page", **{k: v for k, v in request.args.items() if k in ("task", "episode")}))


@bp.get("/api/play/mine")
@login_required
def mine() -> ResponseReturnValue:
    s = registry().unfinished(_player().id)
    return jsonify({"session": None if s is None else s.status()})


@bp.post("/api/play/start")
@login_required
def start() -> ResponseReturnValue:
    user = _player()
    body = _body()
    unknown = set(body) - {"task", "episode", "base", "mode"}
    if unknown:
        raise InvalidInput(f"unknown keys: {', '.join(sorted(map(str, unknown)))} (allowed: task, episode, base, mode)")
    task = body.get("task")
    if not isinstance(task, str):
        raise InvalidInput("task must be a task id, e.g. collect_wood")
    episode = whole_number(body.get("episode", 0), "episode", hi=10_000)
    base = whole_number(body.get("base", 0), "base seed", hi=2**31 - 1)
    mode = body.get("mode", "video")
    if mode == "reference" and not user.is_admin:
        raise Forbidden("only admins may replace a task's reference video (what GROOT is asked to do)")
    mode = mode if isinstance(mode, str) else repr(mode)
    steps = episode_steps(task, mode)[0] if isinstance(task, str) and task in _known_tasks() else None
    s = registry().start(user.id, user.name, task, episode, base, mode, steps)
    return jsonify({"tab": s.tab, **s.status()}), 201


@bp.get("/api/play/<sid>")
@login_required
def state(sid: str) -> ResponseReturnValue:
    return jsonify(_session(sid).status())


@bp.get("/api/play/<sid>/frame")
@login_required
def frame(sid: str) -> ResponseReturnValue:
    s = _session(sid)
    after = request.args.get("after", "-1")
    after_step = -1 if after == "-1" else whole_number(after, "after", hi=10**9)
    jpeg, meta = s.frame(request.args.get("tab", ""), after_step)
    r = Response(jpeg, mimetype="image/jpeg")
    r.headers["X-Play"] = json.dumps(meta, separators=(",", ":"))
    r.headers["Cache-Control"] = "no-store"
    return r


@bp.post("/api/play/<sid>/input")
@login_required
def post_input(sid: str) -> ResponseReturnValue:
    from ..play.input import parse_post

    s = _session(sid)
    body = _body()
    post = parse_post(body)  # malformed: 400, nothing applied
    s.post_input(_tab(body), post)
    return jsonify({"step": s.step, "seq": post.seq})


@bp.post("/api/play/<sid>/finish")
@login_required
def finish(sid: str) -> ResponseReturnValue:
    s = _session(sid)
    return jsonify(s.finish(_tab(_body())))


@bp.post("/api/play/<sid>/discard")
@login_required
def discard(sid: str) -> ResponseReturnValue:
    s = _session(sid)
    s.touch(_tab(_body()))
    s.discard()
    return jsonify(s.status())


@bp.post("/api/play/<sid>/resume")
@login_required
def resume(sid: str) -> ResponseReturnValue:
    s = _session(sid)
    tab = s.resume()
    return jsonify({"tab": tab, **s.status()})


@bp.get("/play/actions/<int:video_id>.jsonl")
@admin_required
def actions(video_id: int) -> ResponseReturnValue:
    from ..errors import NotFound
    from ..arena.trajectories import trajectory_of

    t = trajectory_of(get_db(), video_id)
    if t is None:
        raise NotFound(f"video {video_id} has no stored actions")
    text = "".join(json.dumps(a, sort_keys=True) + "\n" for a in t.actions)
    return Response(text, mimetype="application/x-ndjson",
                    headers={"Content-Disposition": f"attachment; filename=video-{video_id}-actions.jsonl"})
