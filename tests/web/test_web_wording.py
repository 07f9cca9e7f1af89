"""The wording a newcomer read: counts with the right plural, one title, a crowd participant's own id in the header,
the floor rung of a rubric as the floor, and an icon at /favicon.ico."""
from __future__ import annotations

import re

from evalapp.arena.studies import create_study
from tests.helpers.arena import judge_some, signed_in


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


def test_one_of_everything_reads_in_the_singular(empty_arena, tmp_path):
    empty_arena.import_videos(tmp_path / "in", agents=("GROOT", "noop"), tasks=("collect_wood",), per=1)
    judge_some(empty_arena, 1)
    _, token = empty_arena.annotator("boss", is_admin=True)
    c = signed_in(empty_arena.app, token)
    home = _text(c.get("/admin").get_data(as_text=True))
    assert "2 videos" in home and "1 judgment " in home and "(1 pair served)" in home and "2 annotators" in home
    assert not re.search(r"\b1 (pairs|annotators|videos|judgments)\b", home)
    study = _text(c.get("/admin/studies/default").get_data(as_text=True))
    assert "noop (1 video)" in study and "(1 videos)" not in study


def test_titles_icon_and_the_floor_rung(empty_arena, tmp_path):
    c = empty_arena.app.test_client()
    page = c.get("/").get_data(as_text=True)
    assert "<title>SkillForge Arena</title>" in page and "SkillForge Arena · SkillForge Arena" not in page
    icon = c.get("/favicon.ico")
    assert icon.status_code == 200 and icon.mimetype == "image/svg+xml" and b"<svg" in icon.data
    _, token = empty_arena.annotator("boss", is_admin=True)
    admin = signed_in(empty_arena.app, token)
    play = admin.get("/play?task=collect_wood").get_data(as_text=True)
    assert '<li data-level="0" class="floor" title="Run away.">none of the below</li>' in play
    assert '<span id="level-name">none of the below</span>' in play


def test_a_participant_sees_their_own_id_and_gets_their_code_back(empty_arena, tmp_path):
    empty_arena.import_videos(tmp_path / "in", agents=("GROOT", "noop"), tasks=("collect_wood",), per=1)
    create_study(empty_arena.db, "crowd", public=True, quota=1, completion_code="DONE42")
    c = empty_arena.app.test_client()
    link = "/s/crowd?PROLIFIC_PID=P0001&STUDY_ID=S1&SESSION_ID=X1"
    page = c.get(link).get_data(as_text=True)
    assert '<span class="who">P0001</span>' in page and "@s" not in _text(page)
    csrf = re.search(r'name="csrf-token" content="([^"]+)"', page).group(1)
    assert c.post("/s/crowd/start", data={"csrf_token": csrf}).status_code == 302
    pair = c.get("/api/next?study=crowd").get_json()
    r = c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
               headers={"X-CSRFToken": csrf})
    assert r.status_code == 201
    back = c.get(link)  # coming back after the quota: the code, not "Continue"
    assert back.status_code == 302 and back.headers["Location"].endswith("/s/crowd/complete")
    done = c.get("/s/crowd/complete").get_data(as_text=True)
    assert 'data-copy id="completion-code">DONE42</code>' in done
