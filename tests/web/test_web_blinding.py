"""Blinding and access: nothing an annotator can reach names an agent; videos only for their annotator."""
from __future__ import annotations

import io
import re

import av
import pytest
from sqlalchemy import select

from evalapp.store.models import Agent, Assignment, Video
from evalapp.media.video_format import SERVING
from tests.helpers.arena import AGENTS, bearer, make_mp4, signed_in
from tests.helpers.videos import decode


def agent_leaks(text: str, names=AGENTS) -> list[str]:
    low = text.lower()
    return [n for n in names if n.lower() in low]


def test_video_urls_answer_range_only_for_their_annotator(arena):
    _, ta = arena.annotator("a")
    _, tb = arena.annotator("b")
    ca, cb = signed_in(arena.app, ta), signed_in(arena.app, tb)
    pair = ca.get("/api/next").get_json()
    url = pair["left"]["url"]

    full = ca.get(url)
    assert full.status_code == 200 and full.mimetype == "video/mp4"
    size = len(full.data)
    part = ca.get(url, headers={"Range": "bytes=100-299"})
    assert part.status_code == 206
    assert part.headers["Content-Range"] == f"bytes 100-299/{size}"
    assert part.data == full.data[100:300]
    tail = ca.get(url, headers={"Range": f"bytes={size - 10}-"})
    assert tail.status_code == 206 and tail.data == full.data[-10:]
    assert "private" in full.headers["Cache-Control"]
    assert full.headers["Accept-Ranges"] == "bytes"

    # the same URL for someone else, anonymous, or a made-up token: 404, nothing said about why
    assert cb.get(url).status_code == 404
    assert cb.get(url, headers={"Range": "bytes=0-10"}).status_code == 404
    assert arena.app.test_client().get(url).status_code == 404
    assert arena.app.test_client().get(url, headers=bearer(tb)).status_code == 404
    assert ca.get("/v/" + "A" * 32).status_code == 404
    assert ca.get("/v/" + "A" * 500).status_code == 404
    # the other annotator's own pair works for them with Bearer too
    pb = cb.get("/api/next").get_json()
    assert arena.app.test_client().get(pb["right"]["url"], headers=bearer(tb)).status_code == 200


def test_served_video_decodes_and_carries_no_agent_metadata(arena):
    _, token = arena.annotator("a")
    c = signed_in(arena.app, token)
    pair = c.get("/api/next").get_json()
    for side in ("left", "right"):
        data = c.get(pair[side]["url"]).data
        assert not agent_leaks(data.decode("latin-1")), f"agent name in the {side} video's bytes"
        with av.open(io.BytesIO(data)) as f:
            meta = dict(f.metadata)
            s = f.streams.video[0]
            meta.update(s.metadata)
            assert s.codec_context.name == "h264"
            frames = [fr for fr in f.decode(video=0)]
            assert len(frames) >= 10 and (frames[0].width, frames[0].height) == SERVING.size
        assert not agent_leaks(" ".join(f"{k}={v}" for k, v in meta.items())), meta


def test_no_agent_name_or_id_in_anything_an_annotator_can_reach(arena):
    """Walk every route an annotator can call (pages, API, videos, errors, static files) and look at
    bodies, headers and URLs for the agents' names; the JSON must not carry agent or video ids."""
    _, token = arena.annotator("a")
    c = signed_in(arena.app, token)
    seen = []

    def fetch(method, url, **kw):
        r = c.open(url, method=method, **kw)
        seen.append((url, r))
        return r

    fetch("GET", "/")
    fetch("GET", "/judge")
    fetch("GET", "/static/judge.js")
    fetch("GET", "/static/app.css")
    for _ in range(6):
        pair = fetch("GET", "/api/next").get_json()
        fetch("GET", "/api/next")
        for side in ("left", "right"):
            fetch("GET", pair[side]["url"])
            fetch("GET", pair[side]["url"], headers={"Range": "bytes=0-1023"})
        fetch("POST", "/api/judgments", json={"assignment": pair["assignment"], "outcome": "right",
                                              "watched_ms": {"left": 10, "right": 20}},
              headers={"X-CSRFToken": c.csrf})
        fetch("POST", "/api/judgments", json={"assignment": pair["assignment"], "outcome": "right"},
              headers={"X-CSRFToken": c.csrf})
    fetch("POST", "/api/judgments", json={"assignment": 10**6, "outcome": "left"}, headers={"X-CSRFToken": c.csrf})
    fetch("POST", "/api/judgments", data=b"{", content_type="application/json", headers={"X-CSRFToken": c.csrf})
    fetch("GET", "/admin")
    fetch("GET", "/leaderboard")
    fetch("GET", "/no/such/page")

    with arena.db.session() as s:
        video_ids = {str(v) for v in s.scalars(select(Video.id))}
        shas = list(s.scalars(select(Video.sha256)))
        originals = [o for o in s.scalars(select(Video.original_name)) if o]

    for url, r in seen:
        assert r.status_code < 500, url
        assert not agent_leaks(url)
        headers = "\n".join(f"{k}: {v}" for k, v in r.headers.items())
        assert not agent_leaks(headers), (url, headers)
        assert not any(sha in headers for sha in shas), (url, headers)  # no file names (content hashes) either
        body = r.get_data().decode("latin-1")
        assert not agent_leaks(body), (url, agent_leaks(body))
        assert not any(sha in body for sha in shas), url
        assert not any(o in body for o in originals), url
        if r.is_json:
            def walk(obj, path="", url=url):
                if isinstance(obj, dict):
                    for k, v in obj.items():
                        assert "agent" not in k.lower() and "video" not in k.lower(), (url, path + k)
                        walk(v, path + k + ".")
                elif isinstance(obj, list):
                    for v in obj:
                        walk(v, path)
            walk(r.get_json())
            for k in ("left", "right"):
                side = (r.get_json() or {}).get(k)
                if isinstance(side, dict) and "url" in side:
                    assert set(side) == {"url"}
                    assert re.fullmatch(r"/v/[A-Za-z0-9_-]{20,64}", side["url"])
                    assert side["url"].rsplit("/", 1)[1] not in video_ids
    # and the pairs really were of different agents (the walk above was not vacuous)
    with arena.db.session() as s:
        a = s.scalar(select(Assignment).limit(1))
        names = {s.get(Agent, s.get(Video, v).agent_id).name for v in (a.left_video_id, a.right_video_id)}
    assert len(names) == 2 and names <= set(AGENTS)


def test_gold_and_repeats_are_invisible_to_the_annotator(arena):
    """Gold pairs and repeats look exactly like any other pair: same JSON shape, nothing says so."""
    from evalapp.store import studies

    _, admin = arena.annotator("boss", is_admin=True)
    ca = signed_in(arena.app, admin)
    g = arena.videos[("GROOT", "collect_wood")]
    v = arena.videos[("VPT(bc)", "collect_wood")]
    ca.post("/admin/gold", data={"video_a": g[0], "video_b": v[0], "expected": "a", "csrf_token": ca.csrf})
    studies.ensure_default_study(arena.db)
    r = ca.post("/admin/studies/default/quality", data={"gold_fraction": "0.3", "repeat_fraction": "0.3",
                                                       "csrf_token": ca.csrf})
    assert r.status_code == 302
    _, token = arena.annotator("a")
    c = signed_in(arena.app, token)
    bodies = [c.get("/judge").get_data(as_text=True)]
    shapes = set()
    for _ in range(30):
        r = c.get("/api/next")
        pair = r.get_json()
        if pair["assignment"] is None:
            break
        bodies.append(r.get_data(as_text=True))
        shapes.add((tuple(sorted(pair)), tuple(sorted(pair["task"]))))
        for side in ("left", "right"):
            vr = c.get(pair[side]["url"], headers={"Range": "bytes=0-99"})
            bodies.append("\n".join(f"{k}: {x}" for k, x in vr.headers.items()))
        r = c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
                   headers={"X-CSRFToken": c.csrf})
        bodies.append(r.get_data(as_text=True))
    with arena.db.session() as s:
        rows = s.scalars(select(Assignment)).all()
    assert any(a.repeat_of_id for a in rows)
    assert any({a.left_video_id, a.right_video_id} == {g[0], v[0]} for a in rows)
    assert len(shapes) == 1  # every pair, gold, repeat or normal, has the same JSON shape
    for b in bodies:
        low = b.lower()
        assert "gold" not in low and "repeat" not in low and not agent_leaks(b)
    for url in ("/admin/annotators", "/admin/annotators.json"):
        assert c.get(url).status_code == 403


@pytest.mark.parametrize("rule", ["equal", "pad", "trim"])
def test_pairs_are_served_at_one_length_in_the_serving_format(empty_arena, tmp_path, rule):
    """Three agents with 1.5 s videos of a task, one of them also a 2 s one, and a file stored before the serving
    format (remuxed as it came, ``format`` NULL): under ``equal`` only the 1.5 s serving-format videos are paired;
    under ``pad`` / ``trim`` the 2 s one is paired too, both served at 2 s / 1.5 s; the legacy file never."""
    import shutil

    from evalapp.store.catalog import get_or_create_agent
    from evalapp.arena.imports import import_path

    arena = empty_arena
    arena.import_videos(tmp_path / "in", tasks=("collect_wood",), per=1)
    extra = make_mp4(tmp_path / "long" / "GROOT" / "collect_wood" / "episode_9.mp4", seed=77, seconds=2.0)
    assert len(import_path(arena.db, arena.video_dir, tmp_path / "long").imported) == 1
    legacy = make_mp4(tmp_path / "legacy.mp4", seed=78)
    shutil.copyfile(legacy, arena.video_dir / "legacy.mp4")
    with arena.db.write() as s:
        a = get_or_create_agent(s, "STEVE-1")
        s.add(Video(sha256="0" * 64, source_sha256="0" * 64, agent_id=a.id, task_id="collect_wood", path="legacy.mp4",
                    frames=30, duration_s=1.5, width=64, height=64, codec="h264", format=None))
    with arena.db.session() as s:
        long_id = s.scalar(select(Video.id).where(Video.frames == 40))
        legacy_id = s.scalar(select(Video.id).where(Video.format.is_(None)))
    assert long_id and legacy_id and extra.exists()

    arena.set_study(length_rules={"*": rule})
    _, token = arena.annotator("a")
    c = signed_in(arena.app, token)
    served = []
    for _ in range(10):
        pair = c.get("/api/next").get_json()
        if pair["assignment"] is None:
            break
        with arena.db.session() as s:
            asg = s.get(Assignment, pair["assignment"])
            served.append((s.get(Video, asg.left_video_id), s.get(Video, asg.right_video_id)))
            at = asg.frames
        for side in ("left", "right"):
            r = c.get(pair[side]["url"])
            assert r.status_code == 200
            (tmp_path / "got.mp4").write_bytes(r.data)
            _, frames, _, _ = decode(tmp_path / "got.mp4")
            assert frames == (at or served[-1][0].frames)
        c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
               headers={"X-CSRFToken": c.csrf})
    for left, right in served:
        assert left.format == right.format == SERVING.key and legacy_id not in (left.id, right.id)
    if rule == "equal":
        assert len(served) == 3  # GROOT-VPT, GROOT-STEVE, VPT-STEVE at 1.5 s; nothing else
        for left, right in served:
            assert left.frames == right.frames == 30 and long_id not in (left.id, right.id)
    else:  # and the 2 s GROOT video against VPT's and STEVE's
        assert len(served) == 5 and sum(long_id in (left.id, right.id) for left, right in served) == 2


def test_the_judged_length_is_the_one_most_agents_have():
    from evalapp.arena.candidates import judged_length

    assert judged_length({40: {1: 1, 2: 1, 3: 1}, 60: {1: 5}}) == 40  # more agents beat more videos
    assert judged_length({40: {1: 1, 2: 1}, 60: {1: 1, 3: 2}}) == 60  # equal agents: more videos
    assert judged_length({40: {1: 1, 2: 1}, 60: {3: 1, 4: 1}}) == 60  # all equal: the longer
