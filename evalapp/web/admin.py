"""Admin pages: the overview (agents, tasks with video counts, annotators), the stored videos with their
programmatic outcomes, the leaderboard with its plots and downloads, and the de-blinded judgments export. Everything here requires ``is_admin``.

The numbers come from the same functions the CLI uses (``evalapp.arena.leaderboards`` adapts rows to
arrays, ``evalapp.ratings.leaderboard`` rates them, ``evalapp.plots`` draws them), so the page, the
downloads and ``evalapp leaderboard`` always agree. Domain errors (an unknown study: 404, a bad field: 400)
are answered by the one handler in :mod:`evalapp.web.errors`; a route catches one only to show a form again.
"""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Optional

from flask import Blueprint, Response, abort, current_app, redirect, render_template, request, send_file, url_for
from flask.typing import ResponseReturnValue

from ..arena import exports, leaderboards, studies
from ..arena.cache import Bounded
from ..arena.overview import catalog_overview
from ..arena.quality import GoldPairError, add_gold_pair, annotator_quality, set_quality_fractions
from ..arena.lengths import RULES as LENGTH_RULES
from ..arena.schedulers import scheduler_names
from ..arena.video_list import PAGE_SIZE, video_listing
from ..names import whole_number
from ..store.annotators import (AnnotatorExists, InvalidAnnotator, count_annotators, create_annotator,
                                disable_annotator, enable_annotator, list_annotators, list_gold_pairs, new_token,
                                remove_annotator, set_excluded)
from ..store.judging import judgment_stamp
from .auth import admin_required, current_user
from .db import get_db
from .pages import Page, page_arg

bp = Blueprint("admin", __name__)

LEADERBOARD_FORMATS = {"json": "application/json", "csv": "text/csv", "markdown": "text/markdown",
                       "latex": "application/x-latex"}
LEADERBOARD_EXT = {"json": "json", "csv": "csv", "markdown": "md", "latex": "tex"}
EXPORT_FORMATS = {"csv": "text/csv", "jsonl": "application/x-ndjson"}
PLOTS = {"ratings": "Ratings (Elo)", "winrate": "Win rate, agent against agent", "history": "Elo after each judgment"}


def _study_arg() -> Optional[str]:
    study = request.args.get("study") or None
    if study is not None and len(study) > 120:
        abort(400, description="study must be a study name")
    return study


def _group_arg() -> Optional[str]:
    group = request.args.get("group") or None
    if group is not None and len(group) > 40:
        abort(400, description="group must be a task group")
    return group


_boards: Bounded[tuple, dict[str, Any]] = Bounded(64)


def compute_leaderboard(study: Optional[str] = None, group: Optional[str] = None) -> dict[str, Any]:
    """The leaderboard dict (see ``evalapp.ratings.leaderboard.build_leaderboard``); an unknown study or group
    is a ``LeaderboardError`` (404).

    Remembered until a judgment is added or an annotator is excluded: the page and its three plot
    images would otherwise each refit Bradley-Terry with 1000 bootstrap rounds.
    """
    cfg = current_app.config
    key = (get_db().url, study, group, cfg["ANCHOR"], cfg["ANCHOR_RATING"], cfg["ELO_K"], judgment_stamp(get_db()))
    board = _boards.get(key)
    if board is None:
        board = _boards.put(key, leaderboards.leaderboard(
            get_db(), study=study, group=group, anchor=cfg["ANCHOR"], anchor_value=float(cfg["ANCHOR_RATING"]),
            elo_k=float(cfg["ELO_K"]), style_control=True))
    return board


def _annotator_page() -> tuple[Page, list[dict]]:
    """The page of the annotator list ``?page=`` asks for, and its rows."""
    page = page_arg(count_annotators(get_db()), int(current_app.config.get("ANNOTATORS_PER_PAGE", 100)))
    return page, list_annotators(get_db(), limit=page.per_page, offset=page.offset)


@bp.get("/admin")
@admin_required
def home() -> ResponseReturnValue:
    page, rows = _annotator_page()
    return render_template("admin/home.html", overview=catalog_overview(get_db()), annotators=rows, page=page,
                           new_link=None)


def _filter_arg(name: str) -> Optional[str]:
    value = request.args.get(name) or None
    if value is not None and len(value) > 120:
        abort(400, description=f"{name} must be at most 120 characters")
    return value


@bp.get("/admin/videos")
@admin_required
def videos() -> ResponseReturnValue:
    """Stored videos with world seed, episode and programmatic level and success (``?agent=&task=&page=``); an
    unknown agent or task is a 404 with a "did you mean" (``UnknownFilter``)."""
    page = whole_number(request.args.get("page") or "1", "page", lo=1)
    per_page = int(current_app.config.get("VIDEOS_PER_PAGE", PAGE_SIZE))
    listing = video_listing(get_db(), _filter_arg("agent"), _filter_arg("task"), page, per_page)
    overview = catalog_overview(get_db())
    return render_template("admin/videos.html", listing=listing, agents=overview["agents"], tasks=overview["tasks"])


def _stored_path(video_id: int) -> Path:
    """The stored file of video ``video_id`` (404 when there is none)."""
    from ..arena.videos import stored_video_path

    path = stored_video_path(get_db(), video_id, current_app.config["VIDEO_DIR"])
    if path is None:
        abort(404, description=f"no stored video {video_id}")
    return path


@bp.get("/admin/videos/<int:video_id>.mp4")
@admin_required
def stored_video(video_id: int) -> ResponseReturnValue:
    """A stored video as it is (the admin's player on /admin/videos; names nothing an admin does not see there)."""
    return send_file(_stored_path(video_id), mimetype="video/mp4", conditional=True, max_age=3600)


@bp.get("/admin/videos/<int:video_id>.jpg")
@admin_required
def video_poster(video_id: int) -> ResponseReturnValue:
    from ..media.posters import poster_jpeg

    path = _stored_path(video_id)
    try:
        still = poster_jpeg(path)
    except ValueError:  # a stored file that does not decode: no still to show, the page stays up
        abort(404, description=f"video {video_id} has no frame to show")
    return Response(still, mimetype="image/jpeg", headers={"Cache-Control": "private, max-age=3600"})


@bp.post("/admin/annotators")
@admin_required
def add_annotator() -> ResponseReturnValue:
    name = (request.form.get("name") or "").strip()
    is_admin = request.form.get("is_admin") == "on"
    error, link = None, None
    try:
        a, token = create_annotator(get_db(), name, is_admin=is_admin)
        link = {"name": a.name, "url": url_for("auth.login", token=token, _external=True)}
    except (AnnotatorExists, InvalidAnnotator) as e:  # a taken or bad name: the form again, with the message
        error = str(e)
    status = 201 if link else 400
    page, rows = _annotator_page()
    return render_template("admin/home.html", overview=catalog_overview(get_db()), annotators=rows, page=page,
                           new_link=link, error=error), status


@bp.post("/admin/annotators/<int:annotator_id>/exclude")
@admin_required
def exclude_annotator(annotator_id: int) -> ResponseReturnValue:
    """Exclude (``excluded=1``) or include (``excluded=0``) an annotator's judgments in the leaderboards."""
    value = request.form.get("excluded", "1")
    if value not in ("0", "1"):
        abort(400, description="excluded must be 0 or 1")
    set_excluded(get_db(), annotator_id, value == "1")
    if request.form.get("back") == "annotators":
        return redirect(url_for("admin.annotators"))
    return redirect(url_for("admin.home"))


def _annotators_page(error: Optional[str] = None, status: int = 200, notice: Optional[str] = None,
                     new_link: Optional[dict] = None, study: Optional[str] = None):
    """The annotators page, for ``study`` (a GET's ``?study=``). The POSTs that answer with it show it for all
    studies: a query string their form never sends must not turn a stored change into a 404."""
    db = get_db()
    gold = list_gold_pairs(db)
    quality = _quality(study, len(gold))
    per_page = int(current_app.config.get("ANNOTATORS_PER_PAGE", 100))
    page = page_arg(len(quality["annotators"]), per_page)
    rows = page.of(quality["annotators"])
    fresh = {a["id"]: a for a in list_annotators(db, ids=[r["id"] for r in rows])}  # access changes: not cached
    rows = [{**r, **{k: fresh[r["id"]][k] for k in ("access", "is_admin", "excluded")}} for r in rows]
    gold_page = page_arg(len(gold), per_page, "gold_page")
    return render_template("admin/annotators.html", quality={**quality, "annotators": rows}, page=page,
                           gold=gold_page.of(gold), gold_page=gold_page, studies=catalog_overview(db)["studies"],
                           study=study, error=error, notice=notice, new_link=new_link), status


_qualities: Bounded[tuple, tuple[tuple, float, dict[str, Any]]] = Bounded(16)


def _quality(study: Optional[str], gold_pairs: int) -> dict[str, Any]:
    """``annotator_quality``, remembered while no judgment is stored and no annotator (un)excluded, and for at most
    ``QUALITY_MAX_AGE_S`` (30 s) when they are: with thousands of annotators it takes seconds (the consensus test
    refits per annotator), and a study being judged stores judgments all the time. A new annotator or gold pair
    recomputes it at once; access and exclusion are read fresh for the rows shown."""
    db = get_db()
    key, stamp, now = (db.url, study, count_annotators(db), gold_pairs), judgment_stamp(db), time.monotonic()
    got = _qualities.get(key)
    if got is not None and (got[0] == stamp or now - got[1] < float(current_app.config["QUALITY_MAX_AGE_S"])):
        return got[2]
    return _qualities.put(key, (stamp, now, annotator_quality(db, study)))[2]


ACCESS_DONE = {"disable": "is disabled: their link, sessions and token no longer work",
               "remove": "is removed for good: their link, sessions and token no longer work",
               "link": "has a new sign-in link: the old one, its sessions and token no longer work",
               "enable": "is enabled again, with a new sign-in link"}


@bp.post("/admin/annotators/<int:annotator_id>/<any(link, disable, enable, remove):action>")
@admin_required
def annotator_access(annotator_id: int, action: str) -> ResponseReturnValue:
    """A new link, disable, enable or remove: each ends every session and token of the annotator at once (judgments
    are kept). Not for one's own account here (it would end the session making the request): the CLI does it."""
    if annotator_id == current_user().id:
        abort(400, description=f"you cannot {action} your own account from this page (it would end this session); "
                               f"use `evalapp annotator {action} NAME`")
    db, token = get_db(), None
    if action == "disable":
        a = disable_annotator(db, annotator_id)
    elif action == "remove":
        a = remove_annotator(db, annotator_id)
    else:
        a, token = (new_token if action == "link" else enable_annotator)(db, annotator_id)
    link = {"name": a.name, "url": url_for("auth.login", token=token, _external=True)} if token else None
    return _annotators_page(notice=f"{a.name} {ACCESS_DONE[action]}; judgments kept.", new_link=link)


@bp.get("/admin/annotators")
@admin_required
def annotators() -> ResponseReturnValue:
    """Annotator quality: agreement on repeats, position bias, time per judgment, gold accuracy."""
    return _annotators_page(study=_study_arg())


@bp.get("/admin/annotators.json")
@admin_required
def annotators_json() -> ResponseReturnValue:
    quality = annotator_quality(get_db(), _study_arg())
    return Response(json.dumps(quality, indent=2, allow_nan=False), mimetype="application/json")


def _int_field(name: str) -> int:
    return whole_number(request.form.get(name) or "", f"{name} (a video id)", lo=1, error=GoldPairError)


@bp.post("/admin/gold")
@admin_required
def add_gold() -> ResponseReturnValue:
    """Mark a pair of videos with its expected answer (``video_a``, ``video_b``, ``expected`` = a|b|tie)."""
    try:
        g = add_gold_pair(get_db(), _int_field("video_a"), _int_field("video_b"), request.form.get("expected", ""))
    except GoldPairError as e:
        return _annotators_page(error=str(e), status=400)
    return _annotators_page(notice=f"gold pair {g['id']} stored (videos {g['video_a']} and {g['video_b']}, "
                                   f"expected {g['expected']})", status=201)


def _study_form() -> dict[str, Any]:
    """The study form's fields (the edit form always sends every field; an unticked box is False)."""
    f = request.form
    agents = f.getlist("agents")
    return {"agents": agents or None, "tasks": (f.get("tasks") or "").strip() or None,
            "scheduler": (f.get("scheduler") or "uniform").strip(), "allow_ties": f.get("allow_ties") == "on",
            "ask_levels": f.get("ask_levels") == "on", "repeat_fraction": (f.get("repeat_fraction") or "0").strip(),
            "gold_fraction": (f.get("gold_fraction") or "0").strip(),
            "length_rules": (f.get("length_rules") or "").strip() or None, **_crowd_form(f)}


def _crowd_form(f: Any) -> dict[str, Any]:
    """The crowd part of the study form (checked by ``evalapp.arena.crowd_settings``)."""
    out: dict[str, Any] = {k: f.get(k) == "on" for k in ("public", "require_desktop", "allow_both_bad", "ask_reason")}
    for k in ("participant_params", "quota", "daily_cap", "min_watch", "completion_code", "completion_url",
              "instructions", "criteria", "places", "return_url"):
        out[k] = (f.get(k) or "").strip()
    out["participant_params"] = out["participant_params"] or None
    out["criteria"] = out["criteria"] or None
    return out


def _study_page(study: Optional[dict], error: Optional[str] = None, status: int = 200, form: Optional[dict] = None,
                notice: Optional[str] = None):
    overview = catalog_overview(get_db())
    groups = sorted({t["group"] for t in overview["tasks"]})
    serving = studies.serving_status(get_db(), study["name"]) if study else None
    return render_template("admin/study.html", study=study, form=form or study, agents=overview["agents"],
                           groups=groups, tasks=overview["tasks"], schedulers=scheduler_names(), error=error,
                           notice=notice, serving=serving, length_rules=LENGTH_RULES), status


@bp.get("/admin/studies/new")
@admin_required
def new_study() -> ResponseReturnValue:
    return _study_page(None, form={"agents": None, "tasks": None, "scheduler": "uniform", "allow_ties": False,
                                   "ask_levels": False, "repeat_fraction": 0.0, "gold_fraction": 0.0,
                                   "participant_params": None, "length": "pad"})


@bp.post("/admin/studies")
@admin_required
def create_study() -> ResponseReturnValue:
    """Create a study from the form; on a bad field the form comes back (400) with the message and the input."""
    fields = _study_form()
    name = (request.form.get("name") or "").strip()
    try:
        d = studies.create_study(get_db(), name, **fields)
    except studies.StudyError as e:
        return _study_page(None, error=str(e), status=400, form={**fields, "name": name})
    return redirect(url_for("admin.edit_study", name=d["name"], created=1))


@bp.get("/admin/studies/<name>")
@admin_required
def edit_study(name: str) -> ResponseReturnValue:
    d = studies.get_study(get_db(), name)
    notice = "Study created: it is open for judging." if request.args.get("created") else None
    return _study_page(d, notice=notice)


@bp.post("/admin/studies/<name>")
@admin_required
def update_study(name: str) -> ResponseReturnValue:
    """Save the edit form, or open / close the study (``active`` = 1 / 0 alone)."""
    if set(request.form) <= {"csrf_token", "active"} and "active" in request.form:
        if request.form["active"] not in ("0", "1"):
            abort(400, description="active must be 0 or 1")
        fields: dict[str, Any] = {"active": request.form["active"] == "1"}
    else:
        fields = _study_form()
    try:
        studies.update_study(get_db(), name, **fields)
    except studies.StudyError as e:
        return _study_page(studies.get_study(get_db(), name), error=str(e), status=400,
                           form={**fields, "name": name})
    if "active" in fields and len(fields) == 1:
        return redirect(url_for("admin.home"))
    return redirect(url_for("admin.edit_study", name=name))


@bp.post("/admin/studies/<name>/quality")
@admin_required
def study_quality(name: str) -> ResponseReturnValue:
    """Set a study's ``repeat_fraction`` and ``gold_fraction`` (shares of served pairs, 0..1)."""
    try:
        values = {k: raw for k in ("repeat_fraction", "gold_fraction") if (raw := (request.form.get(k) or "").strip())}
        set_quality_fractions(get_db(), name, **values)  # each checked by the studies' one fraction rule
    except studies.StudyError as e:
        return _annotators_page(error=str(e), status=400)
    return redirect(url_for("admin.annotators"))


@bp.get("/leaderboard")
@admin_required
def leaderboard() -> ResponseReturnValue:
    study, group = _study_arg(), _group_arg()
    board = compute_leaderboard(study, group)
    return render_template("admin/leaderboard.html", board=board, study=study, group=group, plots=PLOTS,
                           formats=list(LEADERBOARD_FORMATS), exports=list(EXPORT_FORMATS),
                           plots_available=True, study_names=[s["name"] for s in studies.list_studies(get_db())])


@bp.get("/leaderboard.<fmt>")
@admin_required
def leaderboard_download(fmt: str) -> ResponseReturnValue:
    if fmt not in LEADERBOARD_FORMATS:
        abort(404, description=f"unknown format {fmt!r}; choose one of {', '.join(LEADERBOARD_FORMATS)}")
    from ..ratings.leaderboard import format_leaderboard  # the rating code: loaded with the first leaderboard

    text = format_leaderboard(compute_leaderboard(_study_arg(), _group_arg()), fmt)
    return Response(text, mimetype=LEADERBOARD_FORMATS[fmt], headers={
        "Content-Disposition": f'attachment; filename="leaderboard.{LEADERBOARD_EXT[fmt]}"'})


@bp.get("/leaderboard/plots/<name>.png")
@admin_required
def plot(name: str) -> ResponseReturnValue:
    if name not in PLOTS:
        abort(404, description=f"unknown plot {name!r}; choose one of {', '.join(PLOTS)}")
    from .. import plots  # matplotlib: loaded with the first plot, not with the app

    board = compute_leaderboard(_study_arg(), _group_arg())
    png = plots.render(name, board, get_db(), study=_study_arg(), group=_group_arg())
    return Response(png, mimetype="image/png", headers={"Cache-Control": "private, no-cache"})


@bp.get("/admin/export/judgments.<fmt>")
@admin_required
def export_judgments(fmt: str) -> ResponseReturnValue:
    if fmt not in EXPORT_FORMATS:
        abort(404, description=f"unknown format {fmt!r}; choose one of {', '.join(EXPORT_FORMATS)}")
    text = exports.export_judgments(get_db(), fmt=fmt, study=_study_arg())
    return Response(text, mimetype=EXPORT_FORMATS[fmt], headers={
        "Content-Disposition": f'attachment; filename="judgments.{fmt}"'})
