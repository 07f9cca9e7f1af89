"""What a player's script can throw at a live episode: a fuzz over every field of an input post (types, sizes, huge
and non-finite numbers, extra keys), each answered 200 (well-formed) or 400 naming the problem, never a 5xx; ended
episodes held only by count and age, without their world; frame requests far ahead held one step at most."""
from __future__ import annotations

import json

from tests.helpers.fuzz import JSON_VALUES
from tests.helpers.play import start

HUGE = int("9" * 400)
NUMBERS = (0, 1, -1, 0.5, 1.0, 180, 180.0001, -181, 1e308, -1e308, 10**19, HUGE, -HUGE, 2**53, 2**64)
VALUES = (*JSON_VALUES, *NUMBERS, "1", "0", "", "forward", "x" * 5_000, ["1", "2"], [1], [1, 2, 3], [[1], [2]],
          [None, None], [True, False], [HUGE, 0], [0, HUGE], [1e308, 1e308], {"camera": [0, 0]})
# What json.dumps cannot write but a client can send: non-finite numbers, a number too long for a float.
RAW = (b'"action": {"camera": [NaN, 0]}', b'"action": {"camera": [Infinity, -Infinity]}',
       b'"action": {"camera": [1e999, 0]}', b'"action": {"forward": NaN}', b'"seq": Infinity',
       b'"seq": 1e999', b'"action": {"camera": [' + b"9" * 5000 + b', 0]}', b'"seq": ' + b"9" * 4000)


def bodies(tab: str):
    """(label, raw JSON body) for every field x every value, plus extra keys and raw non-JSON numbers."""
    base = {"tab": tab, "seq": 1, "action": {"forward": 1, "camera": [0, 1]}, "pressed": ["jump"]}
    for field in ("tab", "seq", "action", "pressed"):
        for v in VALUES:
            yield f"{field}={v!r:.40}", json.dumps({**base, field: v})
    for key in ("camera", "forward", "hotbar.1", "ESC", "attack"):
        for v in VALUES:
            yield f"action.{key}={v!r:.40}", json.dumps({**base, "action": {key: v}})
    for v in VALUES:
        yield f"pressed=[{v!r:.40}]", json.dumps({**base, "pressed": [v]})
    yield "extra key", json.dumps({**base, "speed": 2})
    yield "extra action key", json.dumps({**base, "action": {"fly": 1}})
    yield "many action keys", json.dumps({**base, "action": {f"k{i}": 1 for i in range(100)}})
    yield "many presses", json.dumps({**base, "pressed": ["jump"] * 100})
    for raw in RAW:
        yield raw.decode()[:40], '{"tab": "%s", "seq": 2, %s}' % (tab, raw.decode())


def test_every_field_of_a_play_input_is_type_checked_and_bounded(play):
    inst, c, admin, _ = play(steps=10_000, PLAY_PAUSE_S=0.5)  # the world waits while no frame is asked for
    s = start(c, admin).get_json()
    sid, tab = s["session"], s["tab"]
    url = f"/api/play/{sid}/input"
    answers: dict[int, int] = {}
    for label, body in bodies(tab):
        r = c.post(url, data=body, headers={**admin, "Content-Type": "application/json"})
        answers[r.status_code] = answers.get(r.status_code, 0) + 1
        assert r.status_code in (200, 400, 409), (label, r.status_code, r.get_data(as_text=True)[:300])
        if r.status_code != 200:
            assert r.get_json()["message"], label
    assert answers.get(200) and answers.get(400, 0) > 100, answers
    for label, bad in [("camera as strings", {"camera": ["1", "2"]}), ("a 400-digit camera", {"camera": [HUGE, 0]}),
                       ("a button as a string", {"forward": "1"}), ("a button as true", {"forward": True}),
                       ("a camera beyond 180", {"camera": [0, 180.5]})]:
        r = c.post(url, json={"tab": tab, "seq": 9, "action": bad}, headers=admin)
        assert r.status_code == 400 and "action" in r.get_json()["message"], (label, r.get_json())


def test_ended_episodes_are_held_by_count_and_age_and_without_their_world(play):
    import dataclasses

    inst, c, admin, _ = play(steps=10_000, PLAY_KEEP_ENDED=2, PLAY_KEEP_ENDED_S=600)
    reg = lambda: inst.app.extensions["evalapp.play"]  # noqa: E731
    sids = []
    for _ in range(4):
        s = start(c, admin).get_json()
        assert c.post(f"/api/play/{s['session']}/discard", json={"tab": s["tab"]}, headers=admin).status_code == 200
        sids.append(s["session"])
    assert reg().held() == (0, 2)  # the newest two of four
    kept = reg()._sessions[sids[-1]]
    assert kept.env is None and kept.pov is None and kept.actions == [] and kept._encoder is None
    assert c.get(f"/api/play/{sids[-1]}", headers=admin).get_json()["state"] == "discarded"
    r = c.get(f"/api/play/{sids[-1]}/frame?tab={kept.tab}&after=-1", headers=admin)
    assert r.status_code == 200 and r.data[:2] == b"\xff\xd8"  # the last frame, kept as JPEG
    assert c.get(f"/api/play/{sids[0]}", headers=admin).status_code == 410
    reg().settings = dataclasses.replace(reg().settings, keep_ended_s=0.0)  # time passing: the two kept grow old
    s = start(c, admin).get_json()
    c.post(f"/api/play/{s['session']}/discard", json={"tab": s["tab"]}, headers=admin)
    assert reg().held() == (0, 1)  # the two kept are past the age: only the one that just ended stays


def test_a_frame_request_holds_a_thread_at_most_one_step_and_few_wait_at_once(play):
    import threading
    import time

    from evalapp.play.session import FRAME_WAITERS, TooManyFrameRequests

    inst, c, admin, _ = play(steps=10_000)
    s = start(c, admin).get_json()
    session = inst.app.extensions["evalapp.play"]._sessions[s["session"]]
    waits, refused, peak, lock = [], [], [0], threading.Lock()
    real_wait = session._cond.wait_for

    def counting_wait(predicate, timeout=None):
        with lock:
            peak[0] = max(peak[0], session._waiters)
        return real_wait(predicate, timeout)

    session._cond.wait_for = counting_wait

    def ask():
        t0 = time.monotonic()
        try:
            jpeg, meta = session.frame(s["tab"], 999_999_999)  # a step the world will not reach for hours
        except TooManyFrameRequests:
            refused.append(time.monotonic() - t0)
            return
        waits.append(time.monotonic() - t0)
        assert jpeg[:2] == b"\xff\xd8" and meta["step"] < 999_999_999

    threads = [threading.Thread(target=ask) for _ in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(waits) + len(refused) == 16 and waits and peak[0] <= FRAME_WAITERS
    assert max(waits + refused) < 0.5, sorted(waits)  # before: each waited its whole second for that step
    r = c.get(f"/api/play/{s['session']}/frame?tab={s['tab']}&after=-1", headers=admin)
    assert r.status_code == 200  # one at a time, as the page asks, is served
    c.post(f"/api/play/{s['session']}/discard", json={"tab": s["tab"]}, headers=admin)
