"""Rollout jobs from the admin page through the worker to judgeable videos; job life cycle; programmatic board."""
from __future__ import annotations

from datetime import datetime, timedelta, timezone
from pathlib import Path

import pytest
from sqlalchemy import select

from tests.helpers.arena import CSRF_META
from tests.helpers.rollout import rollout_rows, run_worker_once

@pytest.fixture
def admin(app):
    from evalapp.store.annotators import create_annotator

    db = app.extensions["evalapp.db"]
    _, token = create_annotator(db, "boss", is_admin=True)
    c = app.test_client()
    assert c.get(f"/login/{token}").status_code == 302
    page = c.get("/admin/jobs")
    assert page.status_code == 200, page.get_data(as_text=True)[:500]
    c.csrf = CSRF_META.search(page.get_data(as_text=True)).group(1)
    return c


def test_job_from_admin_page_completes_and_its_videos_become_judgeable(app, admin):
    db = app.extensions["evalapp.db"]
    form = {"agents": ["noop", "random"], "tasks": "collect_dirt", "episodes": "1", "steps": "30"}
    assert admin.post("/admin/jobs", data=form).status_code == 400  # no CSRF token
    r = admin.post("/admin/jobs", data={**form, "csrf_token": admin.csrf})
    assert r.status_code == 303
    jobs = admin.get("/admin/jobs.json").get_json()["jobs"]
    assert [(j["status"], j["done"], j["total"]) for j in jobs] == [("queued", 0, 2)]
    assert run_worker_once(app) == 1
    job = admin.get("/admin/jobs.json").get_json()["jobs"][0]
    assert (job["status"], job["done"], job["total"], job["error"]) == ("done", 2, 2, "")
    made = {v["id"] for v in rollout_rows(db)}
    assert len(made) == 2
    page = admin.get("/admin/jobs").get_data(as_text=True)
    assert "Programmatic leaderboard" in page and "1 pair (" in page

    from evalapp.store.annotators import create_annotator
    _, token = create_annotator(db, "ann")
    r = app.test_client().get("/api/next", headers={"Authorization": f"Bearer {token}"})
    assert r.status_code == 200, r.get_data(as_text=True)
    from evalapp.store.models import Assignment
    with db.session() as s:
        a = s.get(Assignment, r.get_json()["assignment"])
        assert {a.left_video_id, a.right_video_id} == made
    video = app.test_client().get(r.get_json()["left"]["url"], headers={"Authorization": f"Bearer {token}"})
    assert video.status_code == 200 and video.data[4:8] == b"ftyp"


def test_bad_job_forms_get_400_with_the_reason(app, admin):
    cases = [({"agents": [], "tasks": "all"}, "choose at least one agent"),
             ({"agents": ["nosuch"], "tasks": "all"}, "unknown agent"),
             ({"agents": ["noop"], "tasks": "collect_woood"}, "did you mean"),
             ({"agents": ["noop"], "tasks": "all", "episodes": "0"}, "episodes must be between"),
             ({"agents": ["noop"], "tasks": "all", "steps": "many"}, "steps must be a whole number")]
    for form, message in cases:
        r = admin.post("/admin/jobs", data={**form, "csrf_token": admin.csrf})
        assert r.status_code == 400, form
        assert message in r.get_data(as_text=True), (form, r.get_data(as_text=True)[:300])
    assert admin.get("/admin/jobs.json").get_json()["jobs"] == []
    annot = app.test_client()
    assert annot.get("/admin/jobs").status_code == 401


def test_a_job_of_another_length_is_queued_with_a_warning_and_a_wrong_size_refused(app, admin, tmp_path):
    """Two agents already have 1.5 s (30-frame) videos of collect_dirt: a 600-step job is queued with a warning
    (its videos are padded or trimmed against those, never paired under ``equal``), a size other than the serving
    size refused; the page proposes 30 steps."""
    from evalapp.arena.imports import import_path
    from tests.helpers.arena import make_mp4

    db = app.extensions["evalapp.db"]
    for i, agent in enumerate(("GROOT", "VPT(bc)")):
        make_mp4(tmp_path / "in" / agent / "collect_dirt" / "episode_0.mp4", seed=i)
    assert len(import_path(db, app.config["VIDEO_DIR"], tmp_path / "in").imported) == 2
    page = admin.get("/admin/jobs").get_data(as_text=True)
    assert "<code>collect_dirt</code> at 30 steps (1.5 s)" in page and 'name="steps" min="1" max="6000" value="30"' in page
    assert "H.264 640x360 at 20 fps" in page

    base = {"agents": ["noop"], "tasks": "collect_dirt,collect_wood", "episodes": "1", "csrf_token": admin.csrf}
    said = ("steps 600: a rollout step is one frame, and the videos these would be paired with are collect_dirt: 30 "
            "frames (1.5 s); studies with the length rule pad (the default) serve such a pair at the longer length, "
            "the shorter held on its last frame, trim at the shorter; a study with equal never pairs them (steps 30 "
            "would match)")
    r = admin.post("/admin/jobs", data={**base, "steps": "600"}, headers={"Accept": "application/json"})
    assert r.status_code == 201 and r.get_json()["warning"] == said  # queued, with the same warning as the CLI
    job = r.get_json()["job"]
    page = admin.get(f"/admin/jobs?started={job}").get_data(as_text=True)
    assert f"Queued. {said}" in page
    assert admin.post(f"/admin/jobs/{job}/cancel", data={"csrf_token": admin.csrf}).status_code in (200, 303)
    r = admin.post("/admin/jobs", data={**base, "steps": "30", "size": "320x180"}, headers={"Accept": "application/json"})
    assert r.status_code == 400
    assert r.get_json()["error"] == ("size 320x180: videos are served as H.264 640x360 at 20 fps (the one serving "
                                     "format), so a job renders at 640x360; leave the size out")
    assert len(admin.get("/admin/jobs.json").get_json()["jobs"]) == 1  # nothing queued by the refused form
    # the job's own agents do not count: what they have is not what their new videos will be paired with
    from evalapp.rollout.jobs import judged_lengths
    assert judged_lengths(db, ["collect_dirt", "collect_wood"], ["GROOT"]) == {"collect_dirt": 30}
    assert judged_lengths(db, ["collect_dirt"], ["GROOT", "VPT(bc)"]) == {}
    assert admin.post("/admin/jobs", data={**base, "steps": "30"}).status_code == 303
    assert [j["params"]["steps"] for j in admin.get("/admin/jobs.json").get_json()["jobs"]] == [30, 600]


def test_cancel_and_resume_after_a_dead_worker(app, admin):
    from evalapp.rollout.jobs import claim_next, create_job, get_job
    from evalapp.store.models import Job

    db = app.extensions["evalapp.db"]
    params = {"agents": ["noop"], "tasks": ["collect_dirt"], "episodes": 1, "steps": 20}
    queued = create_job(db, params)
    r = admin.post(f"/admin/jobs/{queued}/cancel", data={"csrf_token": admin.csrf})
    assert r.status_code == 303 and get_job(db, queued)["status"] == "cancelled"
    r = admin.post(f"/admin/jobs/{queued}/cancel", data={"csrf_token": admin.csrf},
                   headers={"Accept": "application/json"})
    assert r.status_code == 409 and "already cancelled" in r.get_json()["error"]
    assert admin.post("/admin/jobs/999/cancel", data={"csrf_token": admin.csrf}).status_code == 404

    # a job a worker claimed and then died on: its heartbeat goes stale and the next worker resumes it
    job = create_job(db, params)
    assert claim_next(db) == job
    assert claim_next(db) is None  # fresh heartbeat: nobody else takes it
    with db.write() as s:
        s.get(Job, job).heartbeat_at = datetime.now(timezone.utc) - timedelta(minutes=5)
    assert run_worker_once(app) == 1
    assert get_job(db, job)["status"] == "done" and len(rollout_rows(db)) == 1

    # cancel while running: the worker stops at its next check and throws the half episode away
    running = create_job(db, {**params, "steps": 400, "episodes": 2})
    assert claim_next(db) == running
    r = admin.post(f"/admin/jobs/{running}/cancel", data={"csrf_token": admin.csrf}, headers={"Accept": "application/json"})
    assert r.get_json()["job"]["cancel_requested"] is True
    from evalapp.config import references_dir
    from evalapp.rollout.jobs import run_job
    assert run_job(db, app.config["VIDEO_DIR"], references_dir(app.config), running) == "cancelled"
    assert len(rollout_rows(db)) == 1
    assert not list((Path(app.config["VIDEO_DIR"]) / ".tmp").glob("rollout-*"))


def test_programmatic_board_and_agreement_by_hand(app):
    """Three agents, levels by hand: A > B on both seeds, C ties B on one, loses on the other."""
    from evalapp.arena.programmatic import programmatic_report
    from evalapp.store.annotators import create_annotator
    from evalapp.store.catalog import get_or_create_agent
    from evalapp.store.studies import ensure_default_study
    from evalapp.store.models import Assignment, Judgment, Study, Video

    db = app.extensions["evalapp.db"]
    levels = {("A", 1): 2, ("A", 2): 2, ("B", 1): 1, ("B", 2): 0, ("C", 1): 1, ("C", 2): -1}
    ids = {}
    with db.write() as s:
        for (agent, seed), level in levels.items():
            a = get_or_create_agent(s, agent, "scripted")
            v = Video(sha256=f"{agent}{seed}".ljust(64, "0"), source_sha256="x", agent_id=a.id, task_id="collect_dirt",
                      path=f"{agent}{seed}.mp4", origin="rollout", seed=seed, episode=seed - 1,
                      level=None if level < 0 else level)
            s.add(v)
            s.flush()
            ids[(agent, seed)] = v.id
    rep = programmatic_report(db, anchor=None, bootstrap=0)
    assert rep["pairing"] == "shared task and world seed"
    assert rep["pairs"] == 4  # seed 1: AB, AC, BC; seed 2: AB (C has no level there)
    rows = {r["name"]: r for r in rep["leaderboard"]["agents"]}
    assert (rows["A"]["wins"], rows["A"]["losses"], rows["A"]["ties"]) == (3, 0, 0)
    assert (rows["B"]["wins"], rows["B"]["losses"], rows["B"]["ties"]) == (0, 2, 1)
    assert (rows["C"]["wins"], rows["C"]["losses"], rows["C"]["ties"]) == (0, 1, 1)
    assert rows["A"]["elo"] > rows["B"]["elo"]

    # human judgments: agrees (A over B), disagrees (picks B over A), tie where levels tie (agrees)
    ensure_default_study(db)
    ann, _ = create_annotator(db, "h")
    now = datetime.now(timezone.utc)
    judged = [(("A", 1), ("B", 1), "left"), (("B", 2), ("A", 2), "left"), (("B", 1), ("C", 1), "tie")]
    with db.write() as s:
        sid = s.scalar(select(Study.id).where(Study.name == "default"))
        for n, (lk, rk, outcome) in enumerate(judged):
            asg = Assignment(study_id=sid, annotator_id=ann.id, task_id="collect_dirt", left_video_id=ids[lk],
                             right_video_id=ids[rk], left_token=f"l{n}", right_token=f"r{n}", expires_at=now)
            s.add(asg)
            s.flush()
            s.add(Judgment(assignment_id=asg.id, study_id=sid, annotator_id=ann.id, outcome=outcome))
    ag = programmatic_report(db, anchor=None, bootstrap=0)["agreement"]
    assert ag["judgments"] == 3
    assert ag["raw"] == pytest.approx(2 / 3, abs=1e-4)
    assert ag["decisive_n"] == 2 and ag["decisive"] == pytest.approx(0.5)
    # kappa by hand: human labels (0=left,1=tie,2=right) [0, 0, 1], programmatic [0, 2, 1]
    po, pe = 2 / 3, (2 / 3) * (1 / 3) + (1 / 3) * (1 / 3) + 0 * (1 / 3)
    assert ag["kappa"] == pytest.approx((po - pe) / (1 - pe), abs=1e-4)
    # Krippendorff's alpha by hand: 6 values (0: 3, 1: 2, 2: 1), one disagreeing item: D_o = 2/6, D_e = 22/30
    assert ag["alpha"] == pytest.approx(1 - (2 / 6) / (22 / 30), abs=1e-4)


SCREEN_TASKS = ("craft_the_crafting_table", "craft_ladders", "enchant_sword", "smelt_food", "cut_stone",
                "explore_the_treasure")


def test_the_jobs_page_offers_the_screen_tasks(admin):
    page = admin.get("/admin/jobs").get_data(as_text=True)
    for t in SCREEN_TASKS:
        assert f'<option value="{t}">' in page, t


@pytest.mark.slow
def test_a_job_on_a_screen_task_runs(app, admin):
    form = {"agents": ["scripted", "random"], "tasks": "cut_stone", "episodes": "1", "steps": "40"}  # jobs render at the serving size
    assert admin.post("/admin/jobs", data={**form, "csrf_token": admin.csrf}).status_code == 303
    assert run_worker_once(app) == 1
    job = admin.get("/admin/jobs.json").get_json()["jobs"][0]
    assert (job["status"], job["done"], job["total"], job["error"]) == ("done", 2, 2, "")
    rows = rollout_rows(app.extensions["evalapp.db"])
    assert sorted((r["agent"], r["task"]) for r in rows) == [("random", "cut_stone"), ("scripted", "cut_stone")]
