"""Playing the embedded world over /api/play: what a finished episode stores, and that bad input stores nothing.

The world runs for real (small frames, a short step limit); the server's own stepping thread plays it."""
from __future__ import annotations

import json
import time

import pytest

from tests.helpers.play import STEPS, start
from tests.helpers.rollout import evalapp, rollout_rows, store_files

def wait_state(c, who, sid, states, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        s = c.get(f"/api/play/{sid}", headers=who).get_json()
        if s["state"] in states:
            return s
        time.sleep(0.05)
    raise AssertionError(f"episode still {s['state']} after {timeout} s")


def hold_forward(c, who, sid, tab, seq=1):
    r = c.post(f"/api/play/{sid}/input", json={"tab": tab, "seq": seq, "action": {"forward": 1, "camera": [0, 4]}},
               headers=who)
    assert r.status_code == 200, r.get_json()


@pytest.mark.slow
def test_an_episode_played_to_the_step_limit_is_a_human_rollout_video_of_episode_k(play):
    inst, c, admin, _ = play()
    from evalapp.agents.seeds import world_seed
    from evalapp.agents.filming import ARENA_START
    from evalapp.sim.env import make_env
    from evalapp.arena.trajectories import trajectory_of

    r = start(c, admin, episode=1)
    assert r.status_code == 201, r.get_json()
    s = r.get_json()
    assert s["seed"] == world_seed(0, "collect_wood", 1) and s["steps"] == STEPS
    hold_forward(c, admin, s["session"], s["tab"])
    end = wait_state(c, admin, s["session"], {"finished", "failed", "discarded"})
    assert end["state"] == "finished", end
    res = end["result"]
    assert res["agent"] == "HUMAN" and res["frames"] == STEPS and res["steps"] == STEPS

    listed = json.loads(evalapp(inst.folder, "videos", "list", "--agent", "HUMAN", "--format", "json").output)
    assert [(v["task"], v["episode"], v["seed"], v["frames"], v["origin"]) for v in listed] == \
        [("collect_wood", 1, s["seed"], STEPS, "rollout")]
    assert listed[0]["level"] == res["level"] and listed[0]["level"] is not None

    # the stored actions are what made the video: replayed in the same world, from the start the arena plays the
    # task from, they end where the player stood
    t = trajectory_of(inst.db, res["video_id"])
    assert t.source == "play" and t.steps == STEPS and t.actions[-1].get("forward") == 1
    env = make_env("collect_wood", seed=s["seed"], render_size=(64, 36), max_steps=STEPS, start=ARENA_START)
    env.reset()
    for a in t.actions:
        env.step(a)
    assert [round(float(x), 3) for x in env.player.pos] == res["position"] != res["start_position"]

    # a noop rollout of episode 1 is in the same world: the two videos pair on task and world seed
    assert evalapp(inst.folder, "rollout", "--agents", "noop", "--tasks", "collect_wood", "--episodes", "2",
                   "--steps", "5", "--size", "160x90", "--quiet").exit_code == 0
    seeds = {(v["agent"], v["episode"]): v["seed"] for v in rollout_rows(inst.db)}
    assert seeds[("noop", 1)] == seeds[("HUMAN", 1)]

    jsonl = c.get(f"/play/actions/{res['video_id']}.jsonl", headers=admin)
    assert jsonl.status_code == 200 and [json.loads(x) for x in jsonl.get_data(as_text=True).splitlines()] == \
        list(t.actions)


def test_bad_input_is_a_4xx_with_a_message_and_stores_nothing(play):
    inst, c, admin, alice = play(steps=10_000, PLAY_PAUSE_S=1.0)  # the world waits while the test sends junk
    before = store_files(inst.video_dir)

    r = c.get("/play?task=colect_wood", headers=admin)
    assert r.status_code == 404 and "collect_wood" in r.get_data(as_text=True)  # did you mean
    assert start(c, admin, task="nope").status_code == 404
    assert start(c, admin, mode="movie").status_code == 400
    assert c.post("/api/play/start", data="{", headers={**admin, "Content-Type": "application/json"}).status_code == 400

    # an annotator without permission: 403 on the page and the API, then allowed by an admin
    assert c.get("/play?task=collect_wood", headers=alice).status_code == 403
    r = start(c, alice)
    assert r.status_code == 403 and "allow" in r.get_json()["message"]
    assert evalapp(inst.folder, "play", "allow", "alice").exit_code == 0
    assert c.get("/play?task=collect_wood", headers=alice).status_code == 200
    assert start(c, alice, mode="reference").status_code == 403  # references are for admins

    s = start(c, admin).get_json()
    sid, tab = s["session"], s["tab"]
    url = f"/api/play/{sid}/input"
    for body, word in [({"tab": tab, "seq": 1, "action": {"forwrd": 1}}, "forward"),
                       ({"tab": tab, "seq": 1, "action": {"camera": [0, 1e9]}}, "camera"),
                       ({"tab": tab, "seq": 1, "action": {"jump": 2}}, "jump"),
                       ({"tab": tab, "seq": -1, "action": {}}, "seq"),
                       ({"tab": tab, "seq": 1, "pressed": ["fly"]}, "fly"),
                       ({"tab": tab, "seq": 1, "colour": "red"}, "colour"),
                       ([1, 2], "object")]:
        r = c.post(url, json=body, headers=admin)
        assert r.status_code == 400 and word in r.get_json()["message"], (body, r.get_json())
    assert c.post(url, data=b"x" * 10_000, headers={**admin, "Content-Type": "application/json"}).status_code == 400

    # a second tab: a second episode, or this one's frames or input with another tab token, are refused
    r = start(c, admin)
    assert r.status_code == 409 and "unfinished" in r.get_json()["message"]
    assert c.get(f"/api/play/{sid}/frame?tab=other&after=-1", headers=admin).status_code == 409
    assert c.post(url, json={"tab": "other", "seq": 1, "action": {}}, headers=admin).status_code == 409
    assert c.get(f"/api/play/{sid}/frame?tab={tab}&after=-1", headers=admin).status_code == 200
    assert c.post(f"/api/play/{sid}/resume", json={}, headers=admin).status_code == 409  # the first tab is live
    assert c.get(f"/api/play/{sid}", headers=alice).status_code == 403  # someone else's episode
    assert c.get("/api/play/not-a-session", headers=admin).status_code == 410

    # odd values anywhere: a 4xx with a message, never a 5xx
    for method, path, body in [("GET", "/play?episode=x", None), ("GET", "/play?task=", None),
                               ("GET", "/play?task=collect_wood&base=-1", None),
                               ("GET", f"/api/play/{sid}/frame?tab={tab}&after=abc", None),
                               ("GET", f"/api/play/{sid}/frame?after=3", None),
                               ("POST", "/api/play/start", {"task": ["collect_wood"]}),
                               ("POST", "/api/play/start", {"task": "collect_wood", "episode": True}),
                               ("POST", "/api/play/start", {"task": "collect_wood", "mode": ["video"]}),
                               ("POST", "/api/play/start", {"task": "collect_wood", "speed": 2}),
                               ("POST", f"/api/play/{sid}/finish", {"tab": 7}),
                               ("POST", f"/api/play/{sid}/discard", {}),
                               ("POST", "/play/permissions", None),
                               ("GET", "/play/actions/99999.jsonl", None)]:
        r = c.open(path, method=method, json=body, headers=admin)
        assert 400 <= r.status_code < 500, (method, path, r.status_code)
        said = r.get_json(silent=True)
        assert (said or {}).get("message") or "<h1" in r.get_data(as_text=True), (method, path)

    # discarded: nothing of it stays, and it says so
    r = c.post(f"/api/play/{sid}/discard", json={"tab": tab}, headers=admin)
    assert r.status_code == 200 and r.get_json()["state"] == "discarded"
    assert c.post(f"/api/play/{sid}/finish", json={"tab": tab}, headers=admin).status_code == 410
    assert json.loads(evalapp(inst.folder, "videos", "list", "--format", "json").output) == []
    assert store_files(inst.video_dir) == before
    assert not [p for p in (inst.video_dir / ".tmp").glob("*")]


@pytest.mark.slow
def test_an_abandoned_episode_pauses_can_be_resumed_in_another_tab_and_is_then_discarded(play):
    inst, c, who, _ = play(steps=10_000, PLAY_PAUSE_S=0.3, PLAY_ABANDON_S=2.0)
    s = start(c, who).get_json()
    sid = s["session"]
    r = c.get(f"/api/play/{sid}/frame?tab={s['tab']}&after=-1", headers=who)
    assert r.status_code == 200 and r.mimetype == "image/jpeg" and r.data[:2] == b"\xff\xd8"
    assert wait_state(c, who, sid, {"running"})["state"] == "running"
    time.sleep(0.8)
    paused = c.get(f"/api/play/{sid}", headers=who).get_json()
    assert paused["paused"] and c.get("/api/play/mine", headers=who).get_json()["session"]["session"] == sid
    time.sleep(0.3)
    assert c.get(f"/api/play/{sid}", headers=who).get_json()["step"] == paused["step"]  # the world waited

    new_tab = c.post(f"/api/play/{sid}/resume", json={}, headers=who).get_json()["tab"]
    assert c.get(f"/api/play/{sid}/frame?tab={s['tab']}&after=-1", headers=who).status_code == 409  # the old tab
    assert c.get(f"/api/play/{sid}/frame?tab={new_tab}&after=-1", headers=who).status_code == 200

    end = wait_state(c, who, sid, {"discarded", "finished"}, timeout=30)
    assert end["state"] == "discarded" and "nothing was stored" in end["message"]
    assert json.loads(evalapp(inst.folder, "videos", "list", "--format", "json").output) == []
    assert not list((inst.video_dir / ".tmp").glob("*.mp4"))


def test_a_key_tapped_between_two_steps_is_held_for_one_step():
    from evalapp.play.input import LatestInput, parse_post

    inp = LatestInput()
    inp.post(parse_post({"seq": 2, "action": {"forward": 1, "camera": [1.0, 100.0]}, "pressed": ["forward"]}))
    inp.post(parse_post({"seq": 3, "action": {"camera": [0.5, 100.0]}, "pressed": ["drop"]}))  # released forward
    inp.post(parse_post({"seq": 1, "action": {"jump": 1}, "pressed": []}))  # overtaken: its held state is stale
    a = inp.take()
    assert a["forward"] == 1 and a["drop"] == 1 and a["jump"] == 0 and a["camera"] == [1.5, 180.0]
    b = inp.take()
    assert b["forward"] == 0 and b["drop"] == 0 and b["camera"] == [0.0, 20.0]  # the turn past 180 comes next
    assert inp.applied_seq == 3
