"""Blinding over mixed sources: rollouts rendered at two sizes and two lengths, imports made by two different encoders
(x264 with its own settings at 30 fps, MPEG-4 part 2 at 25 fps, other sizes, tags naming the agent), all served through
the real app. What an annotator receives for one agent cannot be told apart from what they receive for another by
anything but the pictures: the same container and stream facts, no SEI, equal lengths in every pair (a video of
another length padded to its partner's by the study's default ``pad`` rule), and every non-picture byte of the files
of one served length identical (tests/helpers/mp4.py's skeleton)."""
from __future__ import annotations

import re
import time
from email.utils import parsedate_to_datetime
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import select

from evalapp.clock import as_utc
from evalapp.store.models import Agent, Assignment, Video
from evalapp.media.video_format import SERVING
from tests.helpers.arena import signed_in
from tests.helpers.mp4 import VCL, samples, sei_units, skeleton, stream_facts
from tests.helpers.videos import encode

pytestmark = pytest.mark.slow

LENGTHS = {"collect_wood": 40, "collect_dirt": 60}  # frames (2 s and 3 s): the two lengths
RENDER = {"noop": (320, 180), "random": (160, 90)}  # the two rollout render sizes
NAMES = ("noop", "random", "imp-x264", "imp-mpeg4")
LENGTH_FACTS = ("frames", "duration_s", "keyframes")


def _sim_frames(task: str, n: int, size: tuple[int, int], seed: int) -> list[np.ndarray]:
    """What a real Minecraft recording of ``n`` frames would show: the embedded world, turning and walking."""
    from evalapp.sim.actions import noop
    from evalapp.sim.env import make_env

    env = make_env(task, seed=seed, render_size=size, max_steps=n + 1)
    obs, _ = env.reset()
    out = []
    for i in range(n):
        a = noop()
        a["forward"], a["camera"] = int(i % 3 == 0), np.array([0.0, 4.0])
        obs, *_ = env.step(a)
        out.append(obs["pov"])
    return out


def _imports(folder: Path, tools=("imp-x264", "imp-mpeg4")) -> None:
    """Two recording tools: x264 (slow preset, CRF 30, B-frames, short GOP) at 30 fps, 256x144, and MPEG-4 part 2
    at 25 fps, 320x240 (4:3), each writing its agent's name into container and stream tags."""
    for task, frames in LENGTHS.items():
        seconds = frames / SERVING.fps
        if "imp-x264" in tools:
                encode(folder / "imp-x264" / task / "episode_0.mp4", _sim_frames(task, int(30 * seconds), (256, 144), 11),
                   fps=30, options={"preset": "slow", "crf": "30", "x264-params": "bframes=2:keyint=15"},
                   tags={"title": "imp-x264 run", "encoder": "imp-x264 recorder",
                         "creation_time": "2025-01-02T03:04:05Z"},
                   stream_tags={"handler_name": "imp-x264 video"})
        if "imp-mpeg4" in tools:
            encode(folder / "imp-mpeg4" / task / "episode_0.mp4", _sim_frames(task, int(25 * seconds), (320, 240), 12),
                   fps=25, codec="mpeg4", options={"qscale": "4"},
                   tags={"comment": "agent=imp-mpeg4", "creation_time": "2024-06-07T08:09:10Z"},
                   stream_tags={"handler_name": "imp-mpeg4 video", "title": "imp-mpeg4"})


def _rollouts(app) -> None:
    from evalapp.agents.registry import resolve_agents
    from evalapp.config import references_dir
    from evalapp.rollout.execute import run_rollout

    db, video_dir, refs = app.extensions["evalapp.db"], app.config["VIDEO_DIR"], references_dir(app.config)
    for name, size in RENDER.items():
        for task, steps in LENGTHS.items():
            run_rollout(db, video_dir, refs, resolve_agents(db, [name]), [task], 1, steps, seed=0, size=size)
    # a video of another length for one agent: served padded against the others' 40-frame videos (pad, the default)
    run_rollout(db, video_dir, refs, resolve_agents(db, ["random"]), ["collect_wood"], 1, 60, seed=1,
                size=RENDER["random"])


def _serve_everything(app, token: str) -> list[dict]:
    """Every pair the study has, judged through the API; each side fetched whole as an annotator's browser does."""
    c = signed_in(app, token)
    db = app.extensions["evalapp.db"]
    served = []
    for _ in range(100):
        pair = c.get("/api/next").get_json()
        if pair["assignment"] is None:
            break
        with db.session() as s:
            a = s.get(Assignment, pair["assignment"])
            created = a.created_at
            videos = {"left": s.get(Video, a.left_video_id), "right": s.get(Video, a.right_video_id)}
            who = {side: (s.get(Agent, v.agent_id).name, v.id, a.frames or v.frames) for side, v in videos.items()}
        for side in ("left", "right"):
            r = c.get(pair[side]["url"])
            assert r.status_code == 200
            served.append({"assignment": pair["assignment"], "side": side, "task": pair["task"]["id"],
                           "agent": who[side][0], "video": who[side][1], "frames": who[side][2], "data": r.data,
                           "headers": dict(r.headers), "token": pair[side]["url"].rsplit("/", 1)[1],
                           "served_at": created})
        r = c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": "left"},
                   headers={"X-CSRFToken": c.csrf})
        assert r.status_code == 201
    return served


def _features(path: Path, item: dict) -> dict:
    """Everything an annotator receives for one video but its pictures, as named values: container and stream
    facts, every non-picture byte (the skeleton), and the HTTP headers. Headers that must differ per request are
    checked to be made of the side, the opaque token and the serving time only, then replaced by that check."""
    facts = stream_facts(path)
    out = {f"fact:{k}": v for k, v in facts.items()}
    out.update({f"bytes:{where}": b for where, b in skeleton(path)})
    h = dict(item["headers"])
    assert h.pop("Content-Disposition") == f"inline; filename={item['side']}.mp4"
    assert item["token"] in h.pop("ETag")
    assert parsedate_to_datetime(h.pop("Last-Modified")).timestamp() == int(as_utc(item["served_at"]).timestamp())
    assert int(h.pop("Content-Length")) == len(item["data"])  # the size: see the picture-bytes check
    # the moment of the request (Date, and Expires = Date + max-age) and the session cookie a response may refresh
    # say when and for whom a request was answered, not which file: made of the clock and the session only
    date = parsedate_to_datetime(h.pop("Date"))
    assert abs(date.timestamp() - time.time()) < 3600
    assert parsedate_to_datetime(h.pop("Expires")).timestamp() - date.timestamp() == 3600
    cookie = h.pop("Set-Cookie", None)
    assert cookie is None or cookie.startswith("session=")
    out.update({f"header:{k}": v for k, v in h.items()})
    return out


def correlated(files: list[tuple[str, dict]]) -> dict[str, dict[str, set]]:
    """The features whose value is not the same in every file: feature -> agent -> values. Empty means that nothing
    but the pictures could tell the agents apart (a feature that never varies cannot correlate with anything)."""
    keys = set().union(*(f for _, f in files))
    out = {}
    for k in sorted(keys):
        values = {repr(f.get(k, "<absent>")) for _, f in files}
        if len(values) > 1:
            by_agent: dict[str, set] = {}
            for agent, f in files:
                by_agent.setdefault(agent, set()).add(repr(f.get(k, "<absent>"))[:80])
            out[k] = by_agent
    return out


def test_served_files_for_different_agents_differ_in_nothing_but_their_pictures(app, tmp_path):
    from evalapp.store.annotators import create_annotator
    from evalapp.arena.imports import import_path

    db = app.extensions["evalapp.db"]
    _rollouts(app)
    _imports(tmp_path / "incoming")
    report = import_path(db, app.config["VIDEO_DIR"], tmp_path / "incoming")
    assert not report.rejected and {a for _, _, a in report.imported} == {"transcoded"}
    with db.session() as s:
        stored = {(n, t, v.frames) for v, n, t in s.execute(select(Video, Agent.name, Video.task_id).join(Agent))}
    assert stored == {(n, t, f) for n in NAMES for t, f in LENGTHS.items()} | {("random", "collect_wood", 60)}

    _, token = create_annotator(db, "ann")
    served = _serve_everything(app, token)
    files = tmp_path / "served"
    files.mkdir()
    for i, item in enumerate(served):
        item["path"] = files / f"{i}.mp4"
        item["path"].write_bytes(item["data"])

    # every agent pair of each task was served once at the task's length, and the 60-frame extra against the three
    # other agents' 40-frame videos, both sides at 60 frames (the 40-frame side padded)
    pairs = {(served[i]["task"], frozenset((served[i]["agent"], served[i + 1]["agent"])), served[i]["frames"])
             for i in range(0, len(served), 2)}
    expected = {(t, frozenset((a, b)), f) for t, f in LENGTHS.items() for i, a in enumerate(NAMES) for b in NAMES[i + 1:]}
    expected |= {("collect_wood", frozenset(("random", b)), 60) for b in NAMES if b != "random"}
    assert len(served) == 2 * (6 + 6 + 3) and pairs == expected
    assert all(served[i]["frames"] == served[i + 1]["frames"] for i in range(0, len(served), 2))
    groups = {(t, f) for t, _, f in expected}  # (task, served length)

    feats = [(item, _features(item["path"], item)) for item in served]
    for task, frames in sorted(groups):
        group = [(item["agent"], f) for item, f in feats if (item["task"], item["frames"]) == (task, frames)]
        assert correlated(group) == {}, f"{task}: these differ between served files: {correlated(group)}"
        facts = group[0][1]
        assert (facts["fact:width"], facts["fact:height"], facts["fact:fps"], facts["fact:pix_fmt"],
                facts["fact:codec"], facts["fact:profile"]) == (*SERVING.size, SERVING.fps, "yuv420p", "h264", "High")
        assert facts["fact:frames"] == frames and facts["fact:duration_s"] == frames / SERVING.fps
    # across the two lengths only the length itself differs
    across = correlated([(item["agent"], f) for item, f in feats])
    assert {k.split(":")[0] for k in across} <= {"fact", "bytes"}
    assert {k for k in across if k.startswith("fact:")} <= {f"fact:{k}" for k in LENGTH_FACTS}
    for item, f in feats:
        assert sei_units(item["path"]) == []  # no SEI at all: no x264 string, no other tool's user data
        readable = b"".join(v if isinstance(v, bytes) else repr(v).encode() for v in f.values())
        assert not re.search(rb"x264|Lavf|imp-|noop|random|mpeg4|2024|2025", readable), item["agent"]
        # the size class: a file is its (identical) non-picture bytes plus its pictures' bytes, nothing else
        pictures = sum(len(u) + 4 for units in samples(item["path"]) for t, u in units if t in VCL)
        item["other_bytes"] = len(item["data"]) - pictures
    for task, frames in groups:
        assert len({item["other_bytes"] for item in served if (item["task"], item["frames"]) == (task, frames)}) == 1


def test_the_correlation_check_finds_what_sources_would_have_given_away(app, tmp_path):
    """The check above is not vacuous: on the files as their tools made them (an x264 recording, and the app's
    own rollout of the same length), it names the SPS/PPS, the SEI, the size, the frame rate and the tags."""
    from evalapp.agents.registry import resolve_agents
    from evalapp.config import references_dir
    from evalapp.rollout.execute import run_rollout

    db, video_dir = app.extensions["evalapp.db"], Path(app.config["VIDEO_DIR"])
    _imports(tmp_path / "incoming", tools=("imp-x264",))
    run_rollout(db, video_dir, references_dir(app.config), resolve_agents(db, ["noop"]), ["collect_wood"], 1, 40)
    with db.session() as s:
        rollout = video_dir / s.scalar(select(Video.path))
    source = tmp_path / "incoming" / "imp-x264" / "collect_wood" / "episode_0.mp4"
    files = [("imp-x264", {f"fact:{k}": v for k, v in stream_facts(source).items()}
              | {f"bytes:{w}": b for w, b in skeleton(source)}),
             ("noop", {f"fact:{k}": v for k, v in stream_facts(rollout).items()}
              | {f"bytes:{w}": b for w, b in skeleton(rollout)})]
    found = correlated(files)
    for leak in ("fact:extradata", "fact:width", "fact:fps", "fact:container_tags", "fact:stream_tags",
                 "bytes:/moov/trak/mdia/minf/stbl/stsd/avc1/avcC", "bytes:sample0"):
        assert leak in found, sorted(found)
    assert any(b"x264 - core" in u for u in sei_units(source)) and sei_units(rollout) == []
