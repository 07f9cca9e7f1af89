"""Values a database cannot hold, sent where the app looks them up: a clean 4xx on SQLite and on PostgreSQL
(whose text holds no NUL byte and whose integer ids stop at 2**31 - 1), never a 500."""
from __future__ import annotations

import pytest

from tests.helpers.arena import bearer, signed_in_admin

NUL = "a%00b"
URLS = [f"/admin/studies/{NUL}", f"/login/{NUL}", f"/v/{NUL}", f"/api/next?study={NUL}",
        f"/leaderboard?study={NUL}", f"/leaderboard.csv?study={NUL}", f"/admin/references/{NUL}.mp4",
        f"/admin/studies/{NUL}/quality",
        f"/admin/annotators/{2**31}/exclude", f"/admin/jobs/{2**40}/cancel", f"/admin/annotators/{2**35}/disable"]


@pytest.mark.parametrize("url", URLS)
def test_nul_bytes_and_huge_ids_are_4xx(arena, url):
    c = signed_in_admin(arena)
    post = url.endswith(("/exclude", "/cancel", "/disable", "/quality"))
    r = c.post(url, data={"csrf_token": c.csrf}) if post else c.get(url)
    assert 400 <= r.status_code < 500, (url, r.status_code, r.get_data(as_text=True)[:300])
    if NUL in url:  # docs/deploy.md: a NUL byte in a URL or query string is a 400, on every backend
        assert r.status_code == 400 and "NUL" in r.get_data(as_text=True), (url, r.status_code)


def test_a_judgment_for_an_id_past_the_integer_range_is_4xx(arena):
    _, token = arena.annotator("ann")
    c = arena.app.test_client()
    for aid in (2**31, 2**40, 2**63):
        r = c.post("/api/judgments", json={"assignment": aid, "outcome": "left"}, headers=bearer(token))
        assert 400 <= r.status_code < 500, (aid, r.status_code, r.get_json())
