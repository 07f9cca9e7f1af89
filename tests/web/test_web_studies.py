"""Studies made and changed by a researcher (admin pages and `evalapp study`), and judged through their link."""
from __future__ import annotations

import json
import re

from sqlalchemy import func, select

from tests.helpers.arena import bearer, signed_in
from evalapp.cli import main
from evalapp.store.models import Agent, Assignment, Study, Task, Video


def _without_csrf(html):
    """The page without its CSRF tokens (they carry a timestamp, so two renders a second apart differ)."""
    return re.sub(r'(name="csrf_token" value=|name="csrf-token" content=)"[^"]*"', r"\1", html)


def _served_agents(arena, token, study):
    """The agents and tasks of every pair ``study`` serves this annotator (each judged) until none is left."""
    c = arena.app.test_client()
    agents, tasks = set(), set()
    for _ in range(100):
        pair = c.get(f"/api/next?study={study}", headers=bearer(token)).get_json()
        if pair.get("assignment") is None:
            break
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
            for vid in (a.left_video_id, a.right_video_id):
                agents.add(s.get(Agent, s.get(Video, vid).agent_id).name)
        tasks.add(pair["task"]["id"])
        r = c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"}, headers=bearer(token))
        assert r.status_code == 201
    return agents, tasks


def test_admin_creates_a_study_judged_through_its_link_and_edits_it(arena):
    _, admin = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, admin)
    assert "New study" in c.get("/admin").get_data(as_text=True)
    form = {"csrf_token": c.csrf, "name": "golems", "agents": ["GROOT", "STEVE-1"], "tasks": "group:build",
            "scheduler": "active", "repeat_fraction": "0", "gold_fraction": "0"}
    r = c.post("/admin/studies", data=form)
    assert r.status_code == 302 and r.headers["Location"].endswith("/admin/studies/golems?created=1")
    page = c.get("/admin/studies/golems?created=1").get_data(as_text=True)
    assert "Study created" in page and "/judge?study=golems" in page
    # the judging page of that link asks /api/next for that study
    assert "/api/next?study=golems" in c.get("/judge?study=golems").get_data(as_text=True)
    _, alice = arena.annotator("alice")
    agents, tasks = _served_agents(arena, alice, "golems")     # 2 x 2 videos: 4 pairs
    assert agents == {"GROOT", "STEVE-1"} and tasks == {"build_snow_golems"}
    # edit: a third agent and both tasks; new pairs follow, the judgments made stay in the study
    form.update(agents=["GROOT", "STEVE-1", "VPT(bc)"], tasks="group:build, collect_wood", scheduler="uniform")
    r = c.post("/admin/studies/golems", data=form)
    assert r.status_code == 302
    agents, tasks = _served_agents(arena, alice, "golems")     # the other 20 of 2 tasks x 12 pairs
    assert "VPT(bc)" in agents and tasks == {"build_snow_golems", "collect_wood"}
    with arena.db.session() as s:
        st = s.scalar(select(Study).where(Study.name == "golems"))
        build = sorted(s.scalars(select(Task.id).where(Task.group == "build")))
        assert st.scheduler == "uniform" and st.tasks == build + ["collect_wood"]   # group:G expanded, in order
        assert s.scalar(select(func.count(Assignment.id)).where(Assignment.study_id == st.id)) == 24
    # closing it: its link serves nothing (a clear 410), the default study still serves
    assert c.post("/admin/studies/golems", data={"csrf_token": c.csrf, "active": "0"}).status_code == 302
    r = arena.app.test_client().get("/api/next?study=golems", headers=bearer(alice))
    assert r.status_code == 410 and "closed" in r.get_json()["message"]
    # "seen" is per study: alice, who judged every pair in golems, gets them again in the default study
    agents, tasks = _served_agents(arena, alice, "default")
    assert agents == {"GROOT", "STEVE-1", "VPT(bc)"} and tasks == {"build_snow_golems", "collect_wood"}
    with arena.db.session() as s:
        default = s.scalar(select(Study.id).where(Study.name == "default"))
        assert s.scalar(select(func.count(Assignment.id)).where(Assignment.study_id == default)) == 24


def test_bad_study_forms_are_400_with_the_message_and_change_nothing(arena):
    _, admin = arena.annotator("boss", is_admin=True)
    c = signed_in(arena.app, admin)
    base = {"csrf_token": c.csrf, "name": "s1", "scheduler": "uniform", "repeat_fraction": "0", "gold_fraction": "0"}
    cases = [({"agents": ["GROOT", "GROTO"]}, "no agent called &#39;GROTO&#39;"),
             ({"agents": ["GROOT"]}, "at least 2 agents"),
             ({"tasks": "collect_woood"}, "Did you mean &#39;collect_wood&#39;"),
             ({"tasks": "group:biuld"}, "Did you mean &#39;build&#39;"),
             ({"scheduler": "activ"}, "Did you mean &#39;active&#39;"),
             ({"repeat_fraction": "0.8", "gold_fraction": "0.5"}, "at most 1"),
             ({"repeat_fraction": "lots"}, "repeat_fraction must be a number"),
             ({"name": ""}, "needs a name"),
             ({"name": "default"}, "already a study called")]
    for change, needle in cases:
        r = c.post("/admin/studies", data={**base, **change})
        assert r.status_code == 400, change
        assert needle in r.get_data(as_text=True), (change, r.get_data(as_text=True)[-800:])
    assert c.post("/admin/studies", data={"name": "s1"}).status_code == 400  # no CSRF token
    with arena.db.session() as s:
        assert list(s.scalars(select(Study.name))) == ["default"]
    # a bad edit leaves the study as it was
    before = c.get("/admin/studies/default").get_data(as_text=True)
    r = c.post("/admin/studies/default", data={**base, "scheduler": "nope"})
    assert r.status_code == 400 and "is not a scheduler" in r.get_data(as_text=True)
    with arena.db.session() as s:
        assert s.scalar(select(Study.scheduler).where(Study.name == "default")) == "uniform"
    assert _without_csrf(c.get("/admin/studies/default").get_data(as_text=True)) == _without_csrf(before)
    assert c.get("/admin/studies/nope").status_code == 404
    assert c.post("/admin/studies/nope", data={**base}).status_code == 404
    # annotators who are not admins cannot see or change studies
    _, alice = arena.annotator("alice")
    a = signed_in(arena.app, alice)
    assert a.get("/admin/studies/default").status_code == 403
    assert a.post("/admin/studies", data={**base, "csrf_token": a.csrf}).status_code == 403


def test_study_cli_create_list_set_and_errors(arena, runner):
    r = runner.invoke(main, args=["study", "create", "tools", "--agents", "GROOT,VPT(bc)", "--tasks", "collect_wood",
                            "--scheduler", "balanced", "--ties", "--repeat-fraction", "0.1"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(main, args=["study", "list", "--format", "json"])
    rows = {d["name"]: d for d in json.loads(r.output)}
    assert rows["tools"]["agents"] == ["GROOT", "VPT(bc)"] and rows["tools"]["scheduler"] == "balanced"
    assert rows["tools"]["allow_ties"] is True and rows["tools"]["repeat_fraction"] == 0.1
    r = runner.invoke(main, args=["study", "set", "default", "--close"])
    assert r.exit_code == 0 and "no" in r.output
    r = runner.invoke(main, args=["study", "set", "tools", "--agents", "all", "--no-ties"])
    assert r.exit_code == 0
    with arena.db.session() as s:
        st = s.scalar(select(Study).where(Study.name == "tools"))
        assert st.agents is None and st.allow_ties is False and st.scheduler == "balanced"
    # the only open study is the one annotators get without naming it
    _, alice = arena.annotator("alice")
    pair = arena.app.test_client().get("/api/next", headers=bearer(alice)).get_json()
    assert pair["task"]["id"] == "collect_wood" and pair["study"]["allow_ties"] is False
    for args, needle in [(["study", "create", "tools"], "already a study called 'tools'"),
                         (["study", "create", "x", "--scheduler", "activ"], "Did you mean 'active'"),
                         (["study", "create", "x", "--agents", "GROOT,STEVE1"], "Did you mean 'STEVE-1'"),
                         (["study", "set", "tols", "--open"], "Did you mean 'tools'"),
                         (["study", "set", "tools"], "nothing to change")]:
        r = runner.invoke(main, args=args)
        assert r.exit_code != 0 and needle in r.output, (args, r.output)
        assert "Traceback" not in r.output
