"""In headless Chromium: an admin disables and removes annotators with the buttons on /admin/annotators, and the
annotators' open browser sessions get 401 on their next request. Screenshots of the page at 1280x720 and 390x844
go to tmp_path (and to $EVALAPP_SCREENSHOTS when set)."""
from __future__ import annotations

import pytest

from tests.helpers.browser import SIZES, chromium, served_arena, shoot, signed_in_page

pytestmark = pytest.mark.browser

NEXT_STATUS = "() => fetch('/api/next').then(r => r.status)"


@pytest.fixture
def served(app, tmp_path):
    with served_arena(app, tmp_path / "incoming", per=1) as served:
        yield served


@pytest.fixture
def browser():
    with chromium() as b:
        yield b


def _signed_in(browser, base: str, token: str, size: tuple[int, int]):
    page = signed_in_page(browser, base, token, viewport={"width": size[0], "height": size[1]})  # at /judge
    assert page.evaluate(NEXT_STATUS) == 200
    return page


def _row(page, name: str):
    return page.locator(f'#access tr[data-annotator="{name}"]')


def test_disable_and_remove_from_the_page_end_open_browser_sessions(served, browser, tmp_path):
    arena, base = served
    _, boss = arena.annotator("boss", is_admin=True)
    tokens = {name: arena.annotator(name)[1] for name in ("alice", "bob", "carol")}
    admin = _signed_in(browser, base, boss, SIZES["desktop"])
    people = {name: _signed_in(browser, base, tokens[name], SIZES["desktop"]) for name in ("alice", "bob")}

    for label, (w, h) in SIZES.items():
        admin.set_viewport_size({"width": w, "height": h})
        admin.goto(f"{base}/admin/annotators")
        actions = _row(admin, "alice").locator("td.actions")
        for button in ("new link", "disable", "remove"):
            box = actions.get_by_role("button", name=button).bounding_box()
            assert box is not None and 0 <= box["x"] and box["x"] + box["width"] <= w, (label, button, box)
        assert "you" in _row(admin, "boss").locator("td.actions").inner_text()
        # the viewport: the page scrolls inside <main>, so a "full page" shot is the viewport too
        shoot(admin, tmp_path, f"annotators-{label}-{w}x{h}")
        admin.locator("#access").scroll_into_view_if_needed()
        shoot(admin, tmp_path, f"annotators-access-{label}-{w}x{h}")
    admin.set_viewport_size({"width": 1280, "height": 720})
    admin.goto(f"{base}/admin/annotators")

    _row(admin, "alice").get_by_role("button", name="disable").click()
    admin.wait_for_selector("#notice")
    assert "alice is disabled" in admin.locator("#notice").inner_text()
    assert _row(admin, "alice").locator("td.access").get_attribute("data-access") == "disabled"
    assert people["alice"].evaluate(NEXT_STATUS) == 401  # her open page's next request
    assert people["alice"].reload().status == 401
    assert people["bob"].evaluate(NEXT_STATUS) == 200  # nobody else's

    admin.once("dialog", lambda d: d.accept())  # remove asks first
    _row(admin, "bob").get_by_role("button", name="remove").click()
    admin.wait_for_selector("#notice")
    assert "bob is removed" in admin.locator("#notice").inner_text()
    assert people["bob"].evaluate(NEXT_STATUS) == 401

    _row(admin, "alice").get_by_role("button", name="enable").click()
    admin.wait_for_selector("#new-link")
    link = admin.locator("#new-link").inner_text().strip()
    assert people["alice"].goto(link).status == 200 and people["alice"].evaluate(NEXT_STATUS) == 200
    assert admin.evaluate(NEXT_STATUS) == 200  # the admin's own session went on throughout
    admin.locator("#access").scroll_into_view_if_needed()
    shoot(admin, tmp_path, "annotators-after-1280x720")
