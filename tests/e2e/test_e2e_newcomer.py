"""What a newcomer met in the browser, at 1280x720 and 390x844: arrow keys on a focused seek bar move it and never
vote; a vote can be undone for 10 s and the pair judged again (one judgment, the final answer, in the export); on a
phone the two videos are stacked full width with the controls on screen; the floor rung, the icon, one title; the
done page points to the next open study. Screenshots go to $EVALAPP_SCREENSHOTS when set."""
from __future__ import annotations

import csv
import io
from datetime import timedelta

import pytest
from sqlalchemy import func, select

from evalapp.store.models import Judgment
from tests.helpers.browser import PAIR_SERVED, SIZES, chromium, served_arena, shoot, signed_in_page

pytestmark = pytest.mark.browser



@pytest.fixture
def served(app, tmp_path):
    with served_arena(app, tmp_path / "incoming", per=2, seconds=2.0) as served:
        yield served


@pytest.fixture
def browser():
    with chromium(autoplay=True) as b:
        yield b


def open_judge(browser, base, token, kind):
    w, h = SIZES[kind]
    phone = kind == "phone"
    ctx = browser.new_context(viewport={"width": w, "height": h}, has_touch=phone, is_mobile=phone,
                              device_scale_factor=1)
    page = signed_in_page(ctx, base, token)
    page.wait_for_function(PAIR_SERVED, timeout=20000)
    return ctx, page


def judgments(arena):
    with arena.db.session() as s:
        return s.scalar(select(func.count(Judgment.id)))


@pytest.mark.parametrize("kind", ["desktop", "phone"])
def test_arrows_on_the_seek_bar_seek_and_a_vote_can_be_undone(served, browser, tmp_path, kind):
    arena, base = served
    _, token = arena.annotator("alice")
    _, admin = arena.annotator("boss", is_admin=True)
    ctx, page = open_judge(browser, base, token, kind)
    first = page.evaluate("() => window.judgeState().assignment")
    page.click("#seek")  # the seek bar now has focus
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowLeft")
    page.wait_for_timeout(300)
    assert judgments(arena) == 0 and page.evaluate("() => window.judgeState().assignment") == first
    assert page.evaluate("() => document.activeElement.id") == "seek"

    page.click("#btn-right")
    page.wait_for_function(f"() => window.judgeState().assignment !== {first}", timeout=20000)
    assert judgments(arena) == 1 and page.is_visible("#undo")
    shoot(page, tmp_path, f"judge-undo-{kind}")
    page.click("#undo")
    page.wait_for_function(f"() => window.judgeState().assignment === {first}", timeout=20000)
    assert judgments(arena) == 0 and page.inner_text("#done") == "0"
    assert "judge this pair again" in page.inner_text("#status")
    page.wait_for_selector("#btn-left:not([disabled])")
    page.click("#btn-left")  # the final answer
    page.wait_for_function(f"() => window.judgeState().assignment !== {first}", timeout=20000)
    assert judgments(arena) == 1
    c = arena.app.test_client()
    c.get(f"/login/{admin}")
    rows = list(csv.DictReader(io.StringIO(c.get("/admin/export/judgments.csv").get_data(as_text=True))))
    assert [(int(r["assignment_id"]), r["outcome"]) for r in rows] == [(first, "left")]
    page.wait_for_selector("#undo", state="hidden", timeout=15000)  # offered for 10 s
    ctx.close()


def test_undo_api_rules(served):
    arena, _ = served
    _, token = arena.annotator("alice")
    _, other = arena.annotator("bob")
    c = arena.app.test_client()
    auth = {"Authorization": f"Bearer {token}"}
    pair = c.get("/api/next", headers=auth).get_json()
    aid = pair["assignment"]
    assert c.post(f"/api/judgments/{aid}/undo", headers=auth).status_code == 409  # nothing to undo yet
    assert c.post("/api/judgments", json={"assignment": aid, "outcome": "left"}, headers=auth).status_code == 201
    assert c.post(f"/api/judgments/{aid}/undo", headers={"Authorization": f"Bearer {other}"}).status_code == 403
    assert c.post("/api/judgments/999999/undo", headers=auth).status_code == 404
    r = c.post(f"/api/judgments/{aid}/undo", headers=auth)
    assert r.status_code == 200 and r.get_json() == {"assignment": aid, "undone": True, "done": 0}
    assert c.post("/api/judgments", json={"assignment": aid, "outcome": "right"}, headers=auth).status_code == 201
    with arena.db.session() as s:
        assert list(s.scalars(select(Judgment.outcome).where(Judgment.assignment_id == aid))) == ["right"]
    with arena.db.write() as s:  # 20 s later
        j = s.scalar(select(Judgment).where(Judgment.assignment_id == aid))
        j.created_at = j.created_at - timedelta(seconds=20)
    r = c.post(f"/api/judgments/{aid}/undo", headers=auth)
    assert r.status_code == 409 and "a vote can be undone for 10 s" in r.get_json()["message"]


def test_a_phone_stacks_the_videos_full_width_with_the_buttons_on_screen(served, browser, tmp_path):
    arena, base = served
    _, token = arena.annotator("alice")
    ctx, page = open_judge(browser, base, token, "phone")
    w, h = SIZES["phone"]
    page.wait_for_function("() => document.getElementById('video-left').videoWidth > 0")
    left, right = page.locator("#video-left").bounding_box(), page.locator("#video-right").bounding_box()
    assert left["y"] + left["height"] <= right["y"], (left, right)  # LEFT above RIGHT
    assert left["width"] >= 0.9 * w and right["width"] >= 0.9 * w
    shown = page.evaluate("""() => { const v = document.getElementById('video-left');
        const r = v.getBoundingClientRect(); const s = Math.min(r.width / v.videoWidth, r.height / v.videoHeight);
        return [v.videoWidth * s, v.videoHeight * s]; }""")
    assert shown[0] >= 0.6 * w, shown  # the picture itself, not a black box around a small one
    for sel in ("#play", "#seek", "#btn-left", "#btn-right", "#task-title"):
        b = page.locator(sel).bounding_box()
        assert b and b["y"] >= 0 and b["y"] + b["height"] <= h + 1 and b["x"] + b["width"] <= w + 1, sel
    assert page.evaluate("document.documentElement.scrollHeight") <= h + 1
    shoot(page, tmp_path, "judge-phone-stacked")
    ctx.close()
    ctx, page = open_judge(browser, base, token, "desktop")  # the desktop keeps them side by side
    left, right = page.locator("#video-left").bounding_box(), page.locator("#video-right").bounding_box()
    assert left["x"] + left["width"] <= right["x"] and abs(left["y"] - right["y"]) < 2
    ctx.close()


@pytest.mark.parametrize("kind", ["desktop", "phone"])
def test_floor_rung_icon_title_and_the_next_open_study(served, browser, tmp_path, kind):
    from evalapp.arena.studies import create_study

    arena, base = served
    create_study(arena.db, "second", tasks=["collect_wood"])
    _, token = arena.annotator("alice")
    ctx, page = open_judge(browser, base, token, kind)
    assert page.locator("#rubric li").first.inner_text() == "none of the below"
    assert ctx.request.get(f"{base}/favicon.ico").status == 200
    outside = browser.new_page()  # signed out, the front page: its title once
    outside.goto(base)
    assert outside.title() == "SkillForge Arena"
    outside.close()
    # judge every pair of the first study: the done page then points to "second"
    judged = 0
    for _ in range(40):
        if page.is_visible("#empty"):
            break
        page.wait_for_selector("#btn-left:not([disabled])", timeout=20000)
        before = page.evaluate("() => window.judgeState().assignment")
        page.click("#btn-left")
        judged += 1
        page.wait_for_function(f"() => !document.getElementById('empty').hidden || "
                               f"window.judgeState().assignment !== {before}", timeout=20000)
    assert page.is_visible("#empty")
    assert page.inner_text("#done") == str(judged)  # this study's judgments
    assert "'second' still has pairs for you" in page.inner_text("#empty-message")
    shoot(page, tmp_path, f"judge-done-next-{kind}")
    page.click("#next-study")
    page.wait_for_url("**/judge?study=second")
    page.wait_for_function(PAIR_SERVED, timeout=20000)
    assert page.inner_text("#done") == "0"  # counted per study: none yet in "second"
    ctx.close()
