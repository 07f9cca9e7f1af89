"""Headless Chromium (Debian's, via Playwright) plays collect_wood on /play under waitress: a HUMAN video, and a
reference video that GROOT's next rollout is conditioned on."""
from __future__ import annotations

import json
import time
from contextlib import contextmanager

import pytest

from tests.helpers.browser import chromium, serving, signed_in_page
from tests.helpers.rollout import evalapp

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@contextmanager
def playing(app, tmp_path):
    """A signed-in admin's page at /play on the app served by waitress (what `make run` serves with)."""
    from evalapp.store.annotators import create_annotator

    _, token = create_annotator(app.extensions["evalapp.db"], "boss", is_admin=True)
    with serving(app, threads=8) as base:
        try:
            with chromium() as browser:
                page = signed_in_page(browser, base, token, viewport={"width": 1280, "height": 720})
                page.goto(f"{base}/play?task=collect_wood")
                yield page
        finally:
            reg = app.extensions.get("evalapp.play")
            if reg is not None:
                reg.close()


def play_a_while(page, seconds: float) -> float:
    """Start, capture the pointer, hold W and move the mouse right for ``seconds``, release; the seconds it took."""
    page.click("#start")
    page.wait_for_function("() => window.playStats.frames > 2", timeout=30000)
    t0 = time.monotonic()
    page.mouse.click(640, 360)  # into the game: focus and pointer lock
    page.keyboard.down("w")
    x = 640
    while time.monotonic() - t0 < seconds:
        x += 6
        page.mouse.move(x, 360)
        time.sleep(0.05)
    page.keyboard.up("w")
    # Esc releases the pointer in a headed Chromium; headless ignores the key, so release it as Esc would
    page.evaluate("() => document.exitPointerLock()")
    page.click("#finish")
    page.wait_for_function("() => /^Saved/.test(document.getElementById('status').textContent)", timeout=60000)
    return time.monotonic() - t0


def test_chromium_plays_collect_wood_into_a_human_video(make_instance, tmp_path):
    from evalapp.sim.env import make_env
    from evalapp.arena.trajectories import trajectory_of

    inst = make_instance(web=True, PLAY_SIZE="320x180")
    with playing(inst.app, tmp_path) as page:
        page.wait_for_selector("text=Chop the tree and collect logs.")  # the rubric is shown
        t0 = time.monotonic()
        played = play_a_while(page, 3.0)
        elapsed = time.monotonic() - t0 + 1.0
        shown = int(page.text_content("#step"))
        status = page.text_content("#status")
    videos = json.loads(evalapp(inst.folder, "videos", "list", "--agent", "HUMAN", "--format", "json").output)
    assert len(videos) == 1, videos
    v = videos[0]
    assert v["task"] == "collect_wood" and v["episode"] == 0 and v["level"] is not None
    assert f"{v['frames']} frames" in status
    # about the expected frames: at most 20 a second of the time played, at least a second's worth, and the
    # steps the page showed last (a poll or two before Finish)
    assert 20 <= v["frames"] <= 20 * elapsed and shown <= v["frames"] <= shown + 20, (v["frames"], shown, played)
    t = trajectory_of(inst.db, v["id"])
    assert t.steps == v["frames"]
    assert sum(a.get("forward", 0) for a in t.actions) >= 10 and sum(a["camera"][1] for a in t.actions) > 5
    env = make_env("collect_wood", seed=v["seed"], render_size=(64, 36), max_steps=10_000)
    env.reset()
    start = env.player.pos.copy()
    for a in t.actions:
        env.step(a)
    assert float(((env.player.pos - start)[[0, 2]] ** 2).sum()) ** 0.5 > 0.5  # the player walked


def test_a_played_reference_video_is_what_groots_next_rollout_is_conditioned_on(make_instance, tmp_path):
    import numpy as np

    from evalapp.agents.registry import bundled_groot_checkpoint
    from evalapp.agents.policies import _GROOT_CACHE
    from evalapp.agents.references import References
    from evalapp.media.writer import read_frames

    inst = make_instance(web=True, PLAY_SIZE="320x180")
    with playing(inst.app, tmp_path) as page:
        page.select_option("#mode", "reference")
        play_a_while(page, 2.0)
        assert "reference video of collect_wood" in page.text_content("#status")
    assert json.loads(evalapp(inst.folder, "videos", "list", "--format", "json").output) == []  # not a video
    refs = References(inst.folder / "references")
    entry = refs.manifest()["collect_wood"]
    assert entry["origin"] == "played" and entry["by"] == "boss" and entry["width"] == 320
    actions = [json.loads(x) for x in (inst.folder / "references" / "collect_wood.actions.jsonl").read_text().splitlines()]
    assert len(actions) == entry["frames"] and any(a.get("forward") for a in actions)

    r = evalapp(inst.folder, "rollout", "--agents", "GROOT", "--tasks", "collect_wood", "--episodes", "1",
                "--steps", "5", "--size", "160x90", "--quiet")
    assert r.exit_code == 0 and "made 1 videos" in r.output, r.output
    assert refs.manifest()["collect_wood"]["origin"] == "played"  # the rollout did not make its own
    agent = _GROOT_CACHE[(str(bundled_groot_checkpoint().resolve()), "cpu")]  # the model the rollout just ran
    played = read_frames(refs.path("collect_wood"), limit=128)
    bias = read_frames(refs.path("bias"), limit=128)
    goal = agent.goal.detach().cpu().numpy()
    assert np.allclose(goal, agent._encode([played], None).detach().cpu().numpy(), atol=1e-5)
    assert not np.allclose(goal, agent._encode([bias], None).detach().cpu().numpy(), atol=1e-3)
