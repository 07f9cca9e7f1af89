"""Headless Chromium (Debian's, via Playwright) plays a rollout video served to an annotator."""
from __future__ import annotations

import shutil
import threading

import pytest

from tests.helpers.rollout import evalapp

pytestmark = pytest.mark.browser

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--autoplay-policy=no-user-gesture-required"]


def test_chromium_plays_a_rollout_video(app, tmp_path):
    from playwright.sync_api import sync_playwright
    from waitress import create_server

    from evalapp.store.annotators import create_annotator

    chromium = shutil.which("chromium")
    if not chromium:
        pytest.fail("Debian chromium is not installed (`apt-get install -y chromium`); deselect with -m 'not browser'")
    folder = app.config["INSTANCE"]
    r = evalapp(folder, "rollout", "--agents", "noop,random", "--tasks", "collect_wood", "--episodes", "1",
                "--steps", "60", "--size", "320x180", "--quiet")
    assert r.exit_code == 0 and "made 2 videos" in r.output, r.output
    _, token = create_annotator(app.extensions["evalapp.db"], "viewer")
    server = create_server(app, host="127.0.0.1", port=0, threads=4)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    base = f"http://127.0.0.1:{server.effective_port}"
    try:
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(user_data_dir=str(tmp_path / "profile"),
                                                       executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
            try:
                page = ctx.new_page()
                page.goto(f"{base}/login/{token}")
                url = page.evaluate("async () => (await (await fetch('/api/next')).json()).left.url")
                page.evaluate("""(url) => { const v = document.createElement('video'); v.id = 'rv'; v.muted = true;
                                 v.src = url; document.body.appendChild(v); v.play(); }""", url)
                page.wait_for_function("() => document.getElementById('rv').videoWidth > 0", timeout=20000)
                assert page.evaluate("() => document.getElementById('rv').videoWidth") == 640  # rendered at 320x180
                t0 = page.evaluate("() => document.getElementById('rv').currentTime")
                page.wait_for_function(f"() => document.getElementById('rv').currentTime > {t0} + 0.3", timeout=20000)
            finally:
                ctx.close()
    finally:
        server.close()
        thread.join(timeout=5)
