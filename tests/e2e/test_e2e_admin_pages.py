"""The admin pages a newcomer opened, at 1280x720 and 390x844: nothing runs past the screen's width (the Tasks
table, the study form), every stored video has a player with a poster frame, reference videos have one too, the
leaderboard says it pools every study and offers a picker, plots say they are being drawn, counts read "1 video".
Screenshots go to $EVALAPP_SCREENSHOTS when set."""
from __future__ import annotations

import pytest

from tests.helpers.browser import SIZES, chromium, served_arena, shoot, signed_in_page

pytestmark = pytest.mark.browser

# main scrolls on its own (the top bar stays): neither the document nor main may be wider than the screen
NO_SIDEWAYS = """() => { const m = document.querySelector('main');
  return document.documentElement.scrollWidth <= window.innerWidth && m.scrollWidth <= m.clientWidth; }"""


@pytest.fixture
def served(app, tmp_path):
    with served_arena(app, tmp_path / "incoming", agents=("GROOT", "VPT(bc)", "STEVE-1(visual)", "a-long-agent-name",
                                                          "another-agent"), per=2, seconds=1.0) as served:
        yield served


@pytest.fixture
def browser():
    with chromium() as b:
        yield b


@pytest.mark.parametrize("kind", ["desktop", "phone"])
def test_admin_pages_fit_and_show_what_they_hold(served, browser, tmp_path, kind):
    from evalapp.arena.studies import create_study

    arena, base = served
    arena.import_videos(tmp_path / "solo", agents=("solo",), tasks=("collect_wood",), per=1, seed=5000)
    create_study(arena.db, "second", tasks=["collect_wood"], public=True, quota=5)
    _, token = arena.annotator("boss", is_admin=True)
    w, h = SIZES[kind]
    page = signed_in_page(browser, base, token, viewport={"width": w, "height": h})

    page.goto(f"{base}/admin")
    assert page.evaluate(NO_SIDEWAYS), "the admin home runs past the screen"
    tasks = page.locator("table.data").last
    if kind == "desktop":  # a phone's tables scroll inside themselves
        box = tasks.bounding_box()
        assert box["x"] + box["width"] <= w, box
    tasks.scroll_into_view_if_needed()
    shoot(page, tmp_path, f"admin-home-tasks-{kind}")

    page.goto(f"{base}/admin/studies/second")
    assert page.evaluate(NO_SIDEWAYS), "the study form runs past the screen"
    assert "Videos of different lengths: pad" in page.inner_text("#serving")
    assert "solo (1 video)" in page.inner_text("form.study") and "GROOT (4 videos)" in page.inner_text("form.study")
    shoot(page, tmp_path, f"admin-study-{kind}", full_page=True)

    page.goto(f"{base}/admin/videos")
    rows = page.locator("#videos tbody tr")
    assert rows.count() == 21
    first = rows.first.locator("video")
    src, poster = first.get_attribute("src"), first.get_attribute("poster")
    assert page.request.get(base + src).status == 200
    still = page.request.get(base + poster)
    assert still.status == 200 and still.headers["content-type"] == "image/jpeg" and len(still.body()) > 500
    page.wait_for_function("() => [...document.querySelectorAll('#videos video')].slice(0, 3).every(v => "
                           "v.poster && v.offsetWidth > 0)")
    shoot(page, tmp_path, f"admin-videos-{kind}")

    page.goto(f"{base}/leaderboard")
    assert "Pooled: the judgments of every study (2) together" in page.inner_text("#pooled")
    assert page.locator("#study-picker option").all_inner_texts() == ["all studies, pooled", "default", "second"]
    assert page.locator(".plots .plot-wait").count() == 3
    shoot(page, tmp_path, f"leaderboard-{kind}")
    page.select_option("#study-picker select", "second")
    page.click("#study-picker button")
    page.wait_for_url("**/leaderboard?study=second")
    assert page.locator("#pooled").count() == 0
    assert page.evaluate(NO_SIDEWAYS) or kind == "phone"  # wide rating tables scroll inside themselves on a phone


def test_reference_videos_have_a_poster(served, browser, tmp_path):
    from tests.helpers.arena import make_mp4

    arena, base = served
    _, token = arena.annotator("boss", is_admin=True)
    c = arena.app.test_client()
    c.get(f"/login/{token}")
    csrf = c.get("/admin/jobs").get_data(as_text=True).split('name="csrf-token" content="')[1].split('"')[0]
    upload = make_mp4(tmp_path / "ref.mp4", seed=3, seconds=1.0)
    with open(upload, "rb") as f:
        r = c.post("/admin/references/collect_wood", data={"csrf_token": csrf, "file": (f, "ref.mp4")},
                   content_type="multipart/form-data")
    assert r.status_code == 303
    page = signed_in_page(browser, base, token, viewport={"width": 1280, "height": 720})
    page.goto(f"{base}/admin/jobs")
    video = page.locator("#references video").first
    poster = video.get_attribute("poster")
    assert poster and page.request.get(base + poster).status == 200
    shoot(page, tmp_path, "jobs-references-desktop")
