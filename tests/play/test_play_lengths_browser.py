"""A HUMAN episode finished early on /play is judged against the agents' longer videos: the page says how long the
episode records before Start (the length most of the task's videos have), Finish stores a shorter video, and the
judging page then serves it padded to the agents' length in headless Chromium."""
from __future__ import annotations

import pytest
from sqlalchemy import select

from evalapp.store.models import Agent, Assignment, Video
from tests.helpers.arena import Arena
from tests.helpers.browser import chromium, serving, shoot, signed_in_page

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_a_human_episode_finished_early_is_served_against_agent_videos(make_instance, tmp_path):
    from evalapp.store.annotators import create_annotator

    inst = make_instance(web=True, PLAY_SIZE="320x180")
    app = inst.app
    arena = Arena(app, inst.folder / "videos")
    arena.video_dir = type(arena.video_dir)(app.config["VIDEO_DIR"])
    arena.import_videos(tmp_path / "in", agents=("GROOT", "VPT(bc)"), tasks=("collect_wood",), per=2, seconds=8.0)
    _, token = create_annotator(inst.db, "boss", is_admin=True)
    try:
        with serving(app, threads=8) as base, chromium(autoplay=True) as browser:
            page = signed_in_page(browser, base, token, viewport={"width": 1280, "height": 720})
            page.goto(f"{base}/play?task=collect_wood")
            said = page.text_content("#episode-length")
            assert "160 steps" in said and "the length most of the collect_wood videos here have (160 frames)" in said
            assert page.text_content("#steps") == "160"
            shoot(page, tmp_path, "play-length-desktop")
            page.click("#start")
            try:
                page.wait_for_function("() => window.playStats.frames > 2", timeout=60000)
            finally:
                shoot(page, tmp_path, "play-started-desktop")
            page.click("#finish")  # well before 160 steps (8 s)
            page.wait_for_function("() => /^Saved/.test(document.getElementById('status').textContent)",
                                   timeout=60000)
            with inst.db.session() as s:
                human = s.execute(select(Video.id, Video.frames).join(Agent).where(Agent.name == "HUMAN")).one()
            assert 1 <= human.frames < 160

            page.goto(f"{base}/judge")
            seen_human = 0
            shown = None
            for i in range(8):  # 4 HUMAN pairs among the 8 of this study (2 + 2 agent videos, 1 human)
                page.wait_for_function(f"() => typeof window.judgeState === 'function' && "
                                       f"(!document.getElementById('empty').hidden || "
                                       f"![null, {shown or 'null'}].includes(window.judgeState().assignment))",
                                       timeout=30000)
                if page.is_visible("#empty"):
                    break
                shown = page.evaluate("() => window.judgeState().assignment")  # its videos' src are set with it
                page.wait_for_function("() => ['left', 'right'].every(s => "
                                       "document.getElementById('video-' + s).readyState >= 1)", timeout=30000)
                durations = page.evaluate("() => ['left', 'right'].map(s => "
                                          "document.getElementById('video-' + s).duration)")
                with inst.db.session() as s:
                    a = s.get(Assignment, shown)
                    ids, frames = {a.left_video_id, a.right_video_id}, a.frames
                if human.id in ids:
                    seen_human += 1
                    assert frames == 160 and durations == [8.0, 8.0], (frames, durations)
                    if seen_human == 1:
                        shoot(page, tmp_path, "judge-padded-human-desktop")
                page.wait_for_function("() => !document.getElementById('btn-left').disabled", timeout=30000)
                page.click("#btn-left")
                page.wait_for_function(f"() => document.getElementById('done').textContent === '{i + 1}'",
                                       timeout=30000)
            assert seen_human >= 1
    finally:
        reg = app.extensions.get("evalapp.play")
        if reg is not None:
            reg.close()
