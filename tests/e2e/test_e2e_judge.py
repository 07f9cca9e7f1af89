"""End to end in headless Chromium: sign in from the printed link, watch two synced videos, judge by keyboard.

The app runs under waitress on 127.0.0.1 in a thread; Debian's chromium is driven by Playwright
(never `playwright install`). Screenshots at 1280x720 and 1920x1080 go to tmp_path (and to
$EVALAPP_SCREENSHOTS when set, for a person to look at).
"""
from __future__ import annotations

import re

import pytest
from sqlalchemy import func, select

from tests.helpers.browser import chromium_profile, served_arena, shoot, signed_in_page
from evalapp.store.models import Assignment, Judgment

pytestmark = pytest.mark.browser

BOTH_PLAYING = """() => {
  const l = document.getElementById('video-left'), r = document.getElementById('video-right');
  return l.videoWidth > 0 && r.videoWidth > 0 && l.currentTime > 0.4 && r.currentTime > 0.4;
}"""
TIMES = "() => [document.getElementById('video-left').currentTime, document.getElementById('video-right').currentTime]"


@pytest.fixture
def served(app, tmp_path):
    """The populated app served by waitress on a free loopback port."""
    with served_arena(app, tmp_path / "incoming", per=2, seconds=4.0) as served:
        yield served


@pytest.fixture
def browser_context(tmp_path):
    with chromium_profile(tmp_path / "chromium-profile", autoplay=True, viewport={"width": 1280, "height": 720}) as ctx:
        yield ctx


def assert_fits(page, size):
    """Everything needed to judge is on screen, without scrolling and without overlap."""
    w, h = size
    boxes = {sel: page.locator(sel).bounding_box() for sel in
             ("#task-title", "#rubric", "#video-left", "#video-right", "#play", "#seek", "#btn-left", "#btn-right",
              ".speeds")}
    for sel, b in boxes.items():
        assert b is not None, sel
        assert b["x"] >= 0 and b["y"] >= 0 and b["x"] + b["width"] <= w + 1 and b["y"] + b["height"] <= h + 1, (size, sel, b)
    left, right = boxes["#video-left"], boxes["#video-right"]
    assert left["x"] + left["width"] <= right["x"], "videos overlap"
    assert left["width"] >= 0.35 * w and left["height"] >= 0.3 * h, (size, left)  # big enough to judge
    assert boxes["#btn-left"]["y"] >= left["y"] + left["height"], "buttons overlap the videos"
    assert page.evaluate("document.documentElement.scrollHeight") <= h + 1, "the page scrolls"


def test_sign_in_watch_in_sync_judge_by_keyboard(served, browser_context, runner, tmp_path):
    from evalapp.cli import main

    arena, base = served
    result = runner.invoke(main, ["annotator", "add", "alice", "--url", base])
    assert result.exit_code == 0, result.output
    link = re.search(r"(http://\S+/login/\S+)", result.output).group(1)

    page = browser_context.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(link)
    assert page.url == f"{base}/judge"
    assert page.locator("#done").inner_text() == "0"

    # both videos load and play together
    page.wait_for_function(BOTH_PLAYING, timeout=20000)
    t1 = page.evaluate(TIMES)
    page.wait_for_timeout(400)
    t2 = page.evaluate(TIMES)
    assert t2[0] > t1[0] and t2[1] > t1[1], (t1, t2)
    assert abs(t2[0] - t2[1]) < 0.3, f"videos out of sync: {t2}"
    first = page.evaluate("window.judgeState().assignment")
    title = page.locator("#task-title").inner_text()
    assert title and title != "Loading…"
    assert page.locator("#rubric li").count() >= 2
    # a forced-choice study without rubric levels: no Tie button, no level pickers
    assert page.locator("#btn-left").is_visible() and page.locator("#btn-right").is_visible()
    assert not page.locator("#btn-tie").is_visible()
    assert not page.locator("#levels-left").is_visible() and not page.locator("#levels-right").is_visible()
    assert_fits(page, (1280, 720))
    shoot(page, tmp_path, "judge-1280x720")

    # space pauses; the shared seek bar seeks both
    page.keyboard.press("Space")
    page.wait_for_function("() => !window.judgeState().playing")
    page.eval_on_selector("#seek", "el => { el.value = '2.5'; el.dispatchEvent(new Event('input')); }")
    page.wait_for_function(f"() => {{ const [l, r] = ({TIMES})(); return Math.abs(l - 2.5) < 0.1 && Math.abs(r - 2.5) < 0.1; }}")
    # seeking one video seeks the other
    page.evaluate("document.getElementById('video-left').currentTime = 1.0")
    page.wait_for_function(f"() => {{ const [l, r] = ({TIMES})(); return Math.abs(l - 1.0) < 0.1 && Math.abs(r - 1.0) < 0.1; }}")
    # speed 2x drives both
    page.click(".speed[data-rate='2']")
    page.keyboard.press("Space")
    page.wait_for_function("() => window.judgeState().playing")
    page.wait_for_timeout(500)
    rates = page.evaluate("[document.getElementById('video-left').playbackRate, document.getElementById('video-right').playbackRate]")
    assert all(1.6 <= r <= 2.4 for r in rates), rates

    # the keyboard shortcut records a judgment; the counter goes up; the next pair appears
    page.keyboard.press("ArrowLeft")
    page.wait_for_function("() => document.getElementById('done').textContent === '1'")
    with arena.db.session() as s:
        rows = s.execute(select(Judgment.assignment_id, Judgment.outcome, Judgment.left_watched_ms)).all()
    assert len(rows) == 1 and rows[0][0] == first and rows[0][1] == "left"
    assert rows[0][2] and rows[0][2] > 500  # it was watched
    page.wait_for_function(f"() => window.judgeState().assignment && window.judgeState().assignment !== {first}")
    page.wait_for_function(BOTH_PLAYING, timeout=20000)
    assert page.url == f"{base}/judge"  # no full page reload happened in between
    assert page.evaluate("performance.getEntriesByType('navigation').length") == 1

    page.keyboard.press("ArrowRight")
    page.wait_for_function("() => document.getElementById('done').textContent === '2'")
    with arena.db.session() as s:
        assert s.scalar(select(func.count(Judgment.id))) == 2

    page.set_viewport_size({"width": 1920, "height": 1080})
    page.wait_for_function(BOTH_PLAYING, timeout=20000)
    assert_fits(page, (1920, 1080))
    shoot(page, tmp_path, "judge-1920x1080")
    assert not errors, errors


def test_levels_and_ties_in_the_browser(served, browser_context, tmp_path):
    arena, base = served
    arena.set_study(allow_ties=True, ask_levels=True)
    _, token = arena.annotator("bob")
    page = signed_in_page(browser_context, base, token)
    page.wait_for_function(BOTH_PLAYING, timeout=20000)
    assert page.locator("#btn-tie").is_visible()
    assert page.locator("#btn-tie").is_disabled()  # levels first
    page.keyboard.press("ArrowDown")  # nothing happens yet
    page.keyboard.press("Digit2")  # left reached level 1
    page.keyboard.press("Shift+Digit1")  # right reached level 0
    assert page.locator("#levels-left button.chosen").inner_text() == "1"
    assert page.locator("#levels-right button.chosen").inner_text() == "0"
    assert_fits(page, (1280, 720))
    shoot(page, tmp_path, "judge-levels-1280x720")
    page.keyboard.press("ArrowDown")
    page.wait_for_function("() => document.getElementById('done').textContent === '1'")
    with arena.db.session() as s:
        j = s.scalar(select(Judgment))
    assert (j.outcome, j.left_level, j.right_level) == ("tie", 1, 0)


def test_admin_creates_a_study_in_the_browser_and_its_link_serves_only_it(served, browser_context, tmp_path):
    from evalapp.store.models import Study

    arena, base = served
    _, admin = arena.annotator("boss", is_admin=True)
    page = browser_context.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"{base}/login/{admin}")
    page.goto(f"{base}/admin")
    page.click("#new-study")
    page.fill("input[name=name]", "golems")
    page.check("input[name=agents][value='GROOT']")
    page.check("input[name=agents][value='STEVE-1']")
    page.fill("input[name=tasks]", "build_snow_golems")
    page.select_option("select[name=scheduler]", "active")
    page.check("input[name=allow_ties]")
    shoot(page, tmp_path, "study-new")
    page.click("#save")
    page.wait_for_selector("#notice")
    assert "Study created" in page.locator("#notice").inner_text()
    link = page.locator("#judge-link").inner_text()
    assert link == f"{base}/judge?study=golems"
    # a typo is refused on the page, with a suggestion, and the study keeps its settings
    page.fill("input[name=tasks]", "build_snow_golem")
    page.click("#save")
    assert "Did you mean 'build_snow_golems'" in page.locator("#error").inner_text()
    with arena.db.session() as s:
        st = s.scalar(select(Study).where(Study.name == "golems"))
        assert (st.agents, st.tasks, st.scheduler, st.allow_ties) == (["GROOT", "STEVE-1"], ["build_snow_golems"],
                                                                       "active", True)

    _, alice = arena.annotator("alice")
    judge = signed_in_page(browser_context, base, alice)
    judge.goto(link)
    judge.wait_for_function(BOTH_PLAYING, timeout=20000)
    assert judge.locator("#task-title").inner_text() == "Build snow golems"
    assert judge.locator("#btn-tie").is_visible()      # this study allows ties; the default one does not
    judge.keyboard.press("ArrowLeft")
    judge.wait_for_function("() => document.getElementById('done').textContent === '1'")
    with arena.db.session() as s:
        j = s.scalar(select(Judgment))
        assert s.get(Study, s.get(Assignment, j.assignment_id).study_id).name == "golems"
    assert not errors, errors
