"""The crowd path: a study's public link, its instructions page, and the completion page.

``GET  /s/<name>?PROLIFIC_PID=..&STUDY_ID=..&SESSION_ID=..``  opens (or resumes) the participant's annotator, signs
this browser in as them (the session cookie of :mod:`evalapp.web.auth`, bound to the annotator's credential
generation) and shows the instructions with **Start**
``POST /s/<name>/start``   records the start and goes to the judging page
``GET  /s/<name>/complete`` the completion code (redirects to the completion URL with ``?go=1``)

The rules (which ids, quota, completion) are :mod:`evalapp.arena.crowd`'s.
"""
from __future__ import annotations

import re
from typing import Mapping

from flask import Blueprint, abort, current_app, g, redirect, render_template, request, session, url_for
from flask.typing import ResponseReturnValue

from ..arena import crowd
from ..store import studies as study_rows
from ..store.judging import judgeable_videos, reader, task_rows
from ..media.video_format import SERVING
from .addresses import address_key, client_address
from .auth import current_user, login_required
from .db import get_db

bp = Blueprint("crowd", __name__)

PHONE_UA = re.compile(r"Mobi|Android|iPhone|iPad|iPod")  # what phones and tablets put in their User-Agent


def _study_tasks(st: crowd.StudyRow) -> list[dict]:
    """The study's tasks that have videos to judge, with their rubrics (what the instructions show)."""
    with reader(get_db()) as conn:
        present = {v.task_id for v in judgeable_videos(conn, st.agents, st.tasks, SERVING.key)}
        return [{"id": t.id, "title": t.title, "description": t.description, "rubric": t.rubric or []}
                for t in task_rows(conn) if t.id in present]


def _phone() -> bool:
    return bool(PHONE_UA.search(request.headers.get("User-Agent", "")))


@bp.get("/s/<name>")
def open_link(name: str) -> ResponseReturnValue:
    """A browser signed in as someone else (an admin, another participant) is asked before it switches: a link in
    an email or on another site must not replace a session (login CSRF). Switching is the CSRF-checked POST."""
    db = get_db()
    user = current_user()
    if user is not None and user.via == "session":
        st, p = crowd.peek_participant(db, name, request.args)
        if p is None or p.annotator_id != user.id:
            _, link = crowd.link_ids(db, name, request.args)
            return render_template("crowd/switch.html", study=st, signed_in=user.name, link=link)
    return _sign_in_and_instruct(name, request.args)


@bp.post("/s/<name>")
def switch(name: str) -> ResponseReturnValue:
    """The participant chose to leave the session this browser had for this study's (CSRF-checked)."""
    _, link = crowd.link_ids(get_db(), name, request.form)
    _open(name, request.form)
    session.clear()
    return redirect(url_for("crowd.open_link", name=name, **link))


def _open(name: str, args: Mapping[str, str]) -> tuple[crowd.StudyRow, crowd.ParticipantRow]:
    """The participant, made (within the study's places and the per-address limit) on the first visit."""
    c = current_app.config
    return crowd.open_participant(get_db(), name, args, address_key(client_address()),
                                  int(c["CROWD_NEW_PER_ADDRESS"]) or None, float(c["CROWD_NEW_WINDOW_S"]))


@bp.errorhandler(crowd.StudyFull)
def _full(e: crowd.StudyFull) -> ResponseReturnValue:
    st = study_rows.find_study(get_db(), request.view_args.get("name", "")) if request.view_args else None
    return render_template("crowd/full.html", message=str(e), return_url=(st.return_url if st else "")), e.status


@bp.errorhandler(crowd.TooManyNew)
def _too_many(e: crowd.TooManyNew) -> ResponseReturnValue:
    return render_template("error.html", code=e.status, title="Too many new participants", message=str(e)), \
        e.status, {"Retry-After": str(e.retry_after_s)}


def _sign_in_and_instruct(name: str, args: Mapping[str, str]) -> ResponseReturnValue:
    db = get_db()
    st, p = _open(name, args)
    if (session.get("annotator_id"), session.get("credential_generation")) != (p.annotator_id, p.generation):
        session.clear()  # an ended session of someone else (a shared computer): this participant's replaces it
    session["annotator_id"] = p.annotator_id
    session["credential_generation"] = p.generation
    session.permanent = True
    g.pop("user", None)  # looked up before the sign-in (open_link's check): the page shows who is signed in now
    _, progress = crowd.completion_for(db, p.annotator_id, st.name)
    if progress["met"]:  # a participant coming back after finishing gets their code again, not "Continue"
        return redirect(url_for("crowd.complete", name=st.name))
    return render_template("crowd/instructions.html", study=st, tasks=_study_tasks(st), progress=progress,
                           resumed=p.started_at is not None, phone=_phone())


def _own_participant(name: str) -> crowd.ParticipantRow:
    p = crowd.participant_for(get_db(), current_user().id)
    if p is None or p.study != name:
        abort(403, description="this page is for the study's participants: open your crowd platform link")
    return p


@bp.post("/s/<name>/start")
@login_required
def start(name: str) -> ResponseReturnValue:
    p = _own_participant(name)
    crowd.start(get_db(), p)
    return redirect(url_for("judge.page", study=name))


@bp.get("/s/<name>/complete")
@login_required
def complete(name: str) -> ResponseReturnValue:
    _own_participant(name)
    st, c = crowd.completion_for(get_db(), current_user().id, name)
    if c["met"] and c["url"] and request.args.get("go") == "1":
        return redirect(c["url"])
    return render_template("crowd/complete.html", study=st, completion=c)
