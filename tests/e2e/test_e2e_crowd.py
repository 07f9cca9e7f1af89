"""The whole crowd path in headless Chromium, at 1280x720 and at 390x844 with touch: a study link with
Prolific-style ids -> instructions -> Start -> judge the quota under an 80% watch rule -> completion code and the
redirect to the completion URL; the same ids again resume the same annotator; a second participant sees none of the
first one's pairs or progress; a desktop-only study tells a phone participant before they start."""
from __future__ import annotations

import pytest
from sqlalchemy import func, select

from evalapp.arena.studies import create_study
from evalapp.store.models import Assignment, Judgment, Participant
from tests.helpers.browser import PAIR_SERVED, SIZES, chromium, served_arena, shoot

pytestmark = pytest.mark.browser

NO_SIDEWAYS = "() => document.documentElement.scrollWidth <= window.innerWidth"



@pytest.fixture
def served(app, tmp_path):
    with served_arena(app, tmp_path / "incoming", per=2, seconds=1.5) as served:
        yield served


@pytest.fixture
def browser():
    with chromium(autoplay=True) as b:
        yield b


def new_page(browser, kind):
    w, h = SIZES[kind]
    phone = kind == "phone"
    ctx = browser.new_context(viewport={"width": w, "height": h}, has_touch=phone, is_mobile=phone,
                              device_scale_factor=1)
    return ctx, ctx.new_page()


def press(page, kind, selector):
    (page.tap if kind == "phone" else page.click)(selector)


def link(base, pid, session=None):
    return f"{base}/s/crowd?PROLIFIC_PID={pid}&STUDY_ID=PSTUDY&SESSION_ID={session or 'S-' + pid}"


def judge_quota(page, kind, tmp_path, quota):
    for k in range(quota):
        page.wait_for_function(f"() => document.getElementById('done').textContent === '{k}'")
        page.wait_for_function(PAIR_SERVED)
        assert page.locator("#btn-left").is_disabled()  # the watch rule holds the vote back at first
        page.wait_for_selector("#btn-left:not([disabled])", timeout=20_000)
        if k == 0:
            assert page.evaluate(NO_SIDEWAYS), "the judging page scrolls sideways"
            for sel in ("#video-left", "#video-right", "#btn-left", "#btn-right"):
                box = page.locator(sel).bounding_box()
                assert box and box["x"] >= 0 and box["x"] + box["width"] <= SIZES[kind][0] + 1, sel
            shoot(page, tmp_path, f"crowd-judge-{kind}", full_page=True)
        press(page, kind, "#btn-left")


@pytest.mark.parametrize("kind", ["desktop", "phone"])
def test_crowd_path(served, browser, tmp_path, kind):
    arena, base = served
    done_url = f"{base}/static/app.css?cc=CROWD42"
    create_study(arena.db, "crowd", public=True, quota=2, min_watch="80%", completion_code="CROWD42",
                 completion_url=done_url, instructions="Watch both videos to the end, then choose.")
    ctx, page = new_page(browser, kind)
    page.goto(link(base, "5f1a2b3c4d5e6f7a8b9c0d1e"))
    assert "Watch both videos to the end" in page.inner_text("#study-text")
    assert page.locator(".task-rubric").count() == 2 and page.evaluate(NO_SIDEWAYS)
    shoot(page, tmp_path, f"crowd-instructions-{kind}", full_page=True)
    press(page, kind, "#start")
    page.wait_for_url("**/judge?study=crowd")
    assert page.inner_text("#quota") == "2"
    judge_quota(page, kind, tmp_path, 2)
    page.wait_for_selector("#completion-code:text('CROWD42')")
    shoot(page, tmp_path, f"crowd-complete-{kind}", full_page=True)
    page.wait_for_url(done_url, timeout=15_000)  # then the platform's completion URL
    ctx.close()
    with arena.db.session() as s:
        assert s.scalar(select(func.count(Judgment.id))) == 2
        first = s.scalar(select(Participant.annotator_id))

    ctx, page = new_page(browser, kind)  # the same ids in a fresh browser: the same annotator, resumed
    page.goto(link(base, "5f1a2b3c4d5e6f7a8b9c0d1e"))  # finished: straight to the code, not "Continue"
    page.wait_for_url("**/s/crowd/complete**")
    assert "CROWD42" in page.inner_text("#complete") and page.locator("#complete button.copy").count() == 1
    ctx.close()

    ctx, page = new_page(browser, kind)  # a second participant: nothing of the first one's
    page.goto(link(base, "second_participant"))
    assert page.locator("#progress-done").count() == 0
    press(page, kind, "#start")
    page.wait_for_url("**/judge?study=crowd")
    page.wait_for_function(PAIR_SERVED)
    assert page.inner_text("#done") == "0"
    mine = page.evaluate("() => window.judgeState().assignment")
    ctx.close()
    with arena.db.session() as s:
        owner = s.scalar(select(Assignment.annotator_id).where(Assignment.id == mine))
        assert owner != first and s.scalar(select(func.count(Participant.id))) == 2
        firsts = set(s.scalars(select(Assignment.id).where(Assignment.annotator_id == first)))
        assert mine not in firsts


@pytest.mark.parametrize("kind", ["desktop", "phone"])
def test_desktop_only_study_tells_a_phone_before_starting(served, browser, tmp_path, kind):
    arena, base = served
    create_study(arena.db, "crowd", public=True, quota=2, require_desktop=True)
    ctx, page = new_page(browser, kind)
    page.goto(link(base, "p1"))
    if kind == "phone":
        assert page.locator("#desktop-needed").is_visible() and not page.locator("#start").is_visible()
    else:
        assert not page.locator("#desktop-needed").is_visible() and page.locator("#start").is_visible()
    shoot(page, tmp_path, f"crowd-desktop-only-{kind}", full_page=True)
    ctx.close()


@pytest.mark.parametrize("kind", ["desktop", "phone"])
def test_criteria_reason_and_both_bad_in_the_browser(served, browser, tmp_path, kind):
    arena, base = served
    create_study(arena.db, "crowd", public=True, quota=1, allow_both_bad=True, ask_reason=True,
                 criteria="task progress, human-likeness", completion_code="DONE1")
    ctx, page = new_page(browser, kind)
    page.goto(link(base, "p1"))
    press(page, kind, "#start")
    page.wait_for_function(PAIR_SERVED)
    assert page.locator("#btn-both_bad").is_visible() and page.locator("#btn-both_bad").is_disabled()
    press(page, kind, ".criterion[aria-label='task progress'] button[data-answer='left']")
    press(page, kind, ".criterion[aria-label='human-likeness'] button[data-answer='same']")
    assert page.locator("#btn-both_bad").is_disabled()  # the reason is still missing
    page.fill("#reason", "neither finished the task")
    assert page.evaluate(NO_SIDEWAYS)
    shoot(page, tmp_path, f"crowd-questions-{kind}", full_page=True)
    press(page, kind, "#btn-both_bad")
    page.wait_for_selector("#completion-code:text('DONE1')")
    ctx.close()
    with arena.db.session() as s:
        j = s.scalar(select(Judgment))
        assert j.outcome == "both_bad" and j.reason == "neither finished the task"
        assert j.criteria == {"task progress": "left", "human-likeness": "same"}
