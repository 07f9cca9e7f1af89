"""Headless Chromium (Debian's, via Playwright) plays a rollout video served to an annotator."""
from __future__ import annotations

import pytest

from tests.helpers.browser import chromium_profile, serving, signed_in_page
from tests.helpers.rollout import evalapp

pytestmark = pytest.mark.browser


def test_chromium_plays_a_rollout_video(app, tmp_path):
    from evalapp.store.annotators import create_annotator

    folder = app.config["INSTANCE"]
    r = evalapp(folder, "rollout", "--agents", "noop,random", "--tasks", "collect_wood", "--episodes", "1",
                "--steps", "60", "--size", "320x180", "--quiet")
    assert r.exit_code == 0 and "made 2 videos" in r.output, r.output
    _, token = create_annotator(app.extensions["evalapp.db"], "viewer")
    with serving(app) as base, chromium_profile(tmp_path / "profile", autoplay=True) as ctx:
        page = signed_in_page(ctx, base, token)
        url = page.evaluate("async () => (await (await fetch('/api/next')).json()).left.url")
        page.evaluate("""(url) => { const v = document.createElement('video'); v.id = 'rv'; v.muted = true;
                         v.src = url; document.body.appendChild(v); v.play(); }""", url)
        page.wait_for_function("() => document.getElementById('rv').videoWidth > 0", timeout=20000)
        assert page.evaluate("() => document.getElementById('rv').videoWidth") == 640  # the serving size
        t0 = page.evaluate("() => document.getElementById('rv').currentTime")
        page.wait_for_function(f"() => document.getElementById('rv').currentTime > {t0} + 0.3", timeout=20000)
