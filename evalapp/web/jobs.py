"""Admin pages for rollouts: start a rollout job, follow its progress, cancel it; the reference videos;
the programmatic leaderboard next to the human one. Everything here requires ``is_admin``.

The page polls ``/admin/jobs.json`` every 2 s for live progress. Jobs are rows in the database, run by
``evalapp worker`` (started beside the server by ``evalapp up``), so they survive a restart.
"""
from __future__ import annotations

from pathlib import Path

from flask import (Blueprint, Response, abort, current_app, jsonify, redirect, render_template, request, send_file,
                   url_for)
from flask.typing import ResponseReturnValue

from ..arena.cache import Bounded
from ..store.db import Database
from .uploads import upload_limit
from .auth import admin_required
from .db import get_db

bp = Blueprint("jobs", __name__)
DEFAULT_STEPS = 600  # 30 s at 20 fps, for tasks no agent has videos of yet


def _refs():
    from ..config import references_dir
    from ..agents.references import References

    return References(references_dir(current_app.config))


def _page(error: str | None = None, form: dict | None = None, status: int = 200, notice: str = ""):
    from ..agents.registry import list_runnable
    from ..rollout.jobs import list_jobs
    from ..sim.tasks import SPECS, TASKS
    from ..media.video_format import SERVING

    db = get_db()
    tasks = [{"id": t, "group": SPECS[t].group, "title": SPECS[t].title} for t in sorted(TASKS)]
    lengths = _lengths(db, sorted(TASKS))
    by_length: dict[int, list[str]] = {}
    for t, n in sorted(lengths.items()):
        by_length.setdefault(n, []).append(t)
    # the form proposes the length most tasks with videos are judged at, so that its default pairs with them
    steps = max(by_length, key=lambda n: (len(by_length[n]), n)) if by_length else DEFAULT_STEPS
    return render_template("jobs/index.html", jobs=list_jobs(db), agents=list_runnable(db), tasks=tasks,
                           groups=sorted({t["group"] for t in tasks}), references=_refs().list(), error=error,
                           form={"steps": steps, **(form or {})}, programmatic=_programmatic(), serving=SERVING,
                           lengths=sorted(by_length.items()), notice=notice), status


_reports: Bounded[tuple, dict] = Bounded(8)
_judged_lengths: Bounded[tuple, dict] = Bounded(8)


def _lengths(db: Database, tasks: list[str]) -> dict:
    """``judged_lengths``, remembered until the videos change (it reads every video's length)."""
    from ..rollout.jobs import judged_lengths
    from ..store.judging import reader, video_stamp

    with reader(db) as conn:
        key = (db.url, tuple(tasks), video_stamp(conn))
    got = _judged_lengths.get(key)
    return got if got is not None else _judged_lengths.put(key, judged_lengths(db, tasks))


def _programmatic():
    """The programmatic leaderboard (levels the scorer gave every rollout video), remembered until the videos
    change: with 100,000 videos its bootstrap took seconds on every visit of the page."""
    from ..arena.programmatic import programmatic_report
    from ..store.judging import reader, video_stamp

    db, anchor = get_db(), current_app.config.get("ANCHOR")
    with reader(db) as conn:
        key = (db.url, anchor, video_stamp(conn))
    got = _reports.get(key)
    if got is not None:
        return got
    try:
        return _reports.put(key, programmatic_report(db, anchor=anchor))
    except ValueError as e:  # the rating code refusing its input: say so instead of failing the page
        return {"error": str(e)}


@bp.get("/admin/jobs")
@admin_required
def index() -> ResponseReturnValue:
    from ..rollout.jobs import job_length_warning

    started = request.args.get("started", "")
    return _page(notice=job_length_warning(get_db(), int(started)) if started.isascii() and started.isdigit() and len(started) < 12 else "")


@bp.post("/admin/jobs")
@admin_required
def start() -> ResponseReturnValue:
    from ..rollout.jobs import JobError, create_job

    form = request.form
    params = {"agents": form.getlist("agents") or form.get("agents_text", ""), "tasks": form.get("tasks") or "all",
              "episodes": form.get("episodes", "2"), "steps": form.get("steps", str(DEFAULT_STEPS)),
              "seed": form.get("seed", "0"), "size": form.get("size") or ""}
    try:
        job_id = create_job(get_db(), params)
    except JobError as e:
        if request.accept_mimetypes.best == "application/json":
            return jsonify({"error": str(e)}), 400
        return _page(error=str(e), form=params, status=400)
    if request.accept_mimetypes.best == "application/json":
        from ..rollout.jobs import job_length_warning

        return jsonify({"job": job_id, "warning": job_length_warning(get_db(), job_id)}), 201
    return redirect(url_for("jobs.index", started=job_id), code=303)


@bp.get("/admin/jobs.json")
@admin_required
def jobs_json() -> ResponseReturnValue:
    from ..rollout.jobs import list_jobs

    return jsonify({"jobs": list_jobs(get_db())})


@bp.post("/admin/jobs/<int:job_id>/cancel")
@admin_required
def cancel(job_id: int) -> ResponseReturnValue:
    from ..rollout.jobs import JobError, request_cancel

    try:
        job = request_cancel(get_db(), job_id)
    except JobError as e:  # no such job (404) or finished already (409): the error's own status
        code = e.status
        if request.accept_mimetypes.best == "application/json":
            return jsonify({"error": str(e)}), code
        abort(code, description=str(e))
    if request.accept_mimetypes.best == "application/json":
        return jsonify({"job": job})
    return redirect(url_for("jobs.index"), code=303)


@bp.get("/admin/references/<key>.mp4")
@admin_required
def reference_video(key: str) -> ResponseReturnValue:
    refs = _refs()
    if key not in {r["key"] for r in refs.list()}:
        abort(404, description=f"no reference video {key!r}")
    return send_file(Path(refs.path(key)), mimetype="video/mp4", conditional=True)


@bp.get("/admin/references/<key>.jpg")
@admin_required
def reference_poster(key: str) -> ResponseReturnValue:
    """The middle frame of a reference video: the poster its player shows before it is played."""
    from ..agents.references import FRAMES
    from ..media.posters import poster_jpeg

    refs = _refs()
    if key not in {r["key"] for r in refs.list()}:
        abort(404, description=f"no reference video {key!r}")
    try:
        still = poster_jpeg(Path(refs.path(key)), at_frame=FRAMES // 2)
    except ValueError:
        abort(404, description=f"the reference video {key!r} has no frame to show")
    return Response(still, mimetype="image/jpeg", headers={"Cache-Control": "private, no-cache"})


@bp.post("/admin/references/<key>")
@upload_limit
@admin_required
def reference_upload(key: str) -> ResponseReturnValue:
    """Replace a task's reference (or "bias") by an uploaded video."""
    import tempfile

    from ..agents.references import ReferenceVideoError

    f = request.files.get("file")
    if f is None or not f.filename:
        abort(400, description="choose a video file to upload")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "upload.mp4"
        f.save(path)
        try:
            _refs().import_video(key, path)
        except ReferenceVideoError as e:
            abort(400, description=str(e).replace(str(path), f.filename))
    return redirect(url_for("jobs.index"), code=303)


@bp.get("/admin/programmatic.json")
@admin_required
def programmatic_json() -> ResponseReturnValue:
    return jsonify(_programmatic())
