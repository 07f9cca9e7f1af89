"""Helpers for the web and browser tests: a real SQLite instance with tasks, agents and real H.264 videos.

Sources are encoded with PyAV (tiny: 64x64, 1.5 s, 10 fps, each a different colour and motion so that every
file has its own content hash); they reach a test's store through the real importer (:meth:`Arena.import_videos`)
or, for the pool of the web tests, as serving-format copies made once per session (:func:`serving_copy`) and
copied into each test's content-addressed video store (:meth:`Arena.add_videos`).
"""
from __future__ import annotations

import hashlib
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import av
import numpy as np

AGENTS = ("GROOT", "VPT(bc)", "STEVE-1")
TASKS = ("collect_wood", "build_snow_golems")


def make_mp4(path: Path, seed: int, seconds: float = 1.5, fps: int = 10, size: int = 64,
             title: str | None = None) -> Path:
    """Encode a small H.264 (yuv420p, faststart) clip: a moving square on a seeded background.

    ``title`` goes into the container metadata (title and comment), as a recording tool might
    write an agent's name there: the import must strip it.
    """
    rng = np.random.default_rng(seed)
    bg = rng.integers(0, 255, 3, dtype=np.uint8)
    fg = 255 - bg
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w", format="mp4", options={"movflags": "+faststart"}) as out:
        if title:
            out.metadata["title"] = title
            out.metadata["comment"] = f"recorded by {title}"
        stream = out.add_stream("libx264", rate=fps, options={"preset": "ultrafast", "tune": "zerolatency"})
        stream.width = stream.height = size
        stream.pix_fmt = "yuv420p"
        for i in range(int(seconds * fps)):
            img = np.empty((size, size, 3), np.uint8)
            img[:] = bg
            x = (i * 4 + seed * 7) % (size - 16)
            img[20:36, x:x + 16] = fg
            for packet in stream.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


def serving_copy(src: Path, dst: Path) -> Path:
    """``src`` re-encoded into the serving format by the app's own normaliser (what the importer stores)."""
    from evalapp.media.normalise import normalise
    from evalapp.media.probe import probe

    normalise(src, dst, probe(src))
    return dst


@dataclass
class Arena:
    """A populated instance: agents with videos for tasks, and helpers to add annotators."""

    app: object
    video_dir: Path
    videos: dict = field(default_factory=dict)  # (agent, task) -> [video ids]

    @property
    def db(self):
        return self.app.extensions["evalapp.db"]

    def add_videos(self, pool, agents=AGENTS, tasks=TASKS, per=2, start=0):
        """Rows for ``pool`` files (serving-format copies, :func:`serving_copy`) copied into the store."""
        from evalapp.store.models import Video
        from evalapp.store.catalog import get_or_create_agent
        from evalapp.media.video_format import SERVING
        from evalapp.media.probe import probe
        i = start
        with self.db.write() as s:
            for agent in agents:
                a = get_or_create_agent(s, agent)
                for task in tasks:
                    for _ in range(per):
                        src = pool[i % len(pool)]
                        i += 1
                        data = src.read_bytes()
                        sha = hashlib.sha256(data).hexdigest()
                        rel = f"{sha[:2]}/{sha}.mp4"
                        dest = self.video_dir / rel
                        dest.parent.mkdir(parents=True, exist_ok=True)
                        shutil.copyfile(src, dest)
                        p = probe(dest, decode_all=False)
                        assert (p.width, p.height) == SERVING.size, f"{src} is not a serving-format copy"
                        v = Video(sha256=sha, source_sha256=sha, agent_id=a.id, task_id=task, path=rel,
                                  original_name=f"{agent}/{task}/episode_{i}.mp4", duration_s=p.duration_s,
                                  frames=p.frames, width=p.width, height=p.height, codec=p.codec,
                                  size_bytes=len(data), origin="demo", format=SERVING.key)
                        s.add(v)
                        s.flush()
                        self.videos.setdefault((agent, task), []).append(v.id)
        return i

    def import_videos(self, folder: Path, agents=AGENTS, tasks=TASKS, per=1, seed=1000, seconds=1.5):
        """Write <agent>/<task>/episode_<n>.mp4 files that name their agent in their metadata and
        import them with the real importer (probe, re-encode into the serving format, content-addressed store)."""
        from evalapp.arena.imports import import_path
        n = seed
        for agent in agents:
            for task in tasks:
                for e in range(per):
                    make_mp4(folder / agent / task / f"episode_{e}.mp4", seed=n, title=agent, seconds=seconds)
                    n += 1
        report = import_path(self.db, self.video_dir, folder)
        assert not report.rejected, report.rejected
        from sqlalchemy import select
        from evalapp.store.models import Agent, Video
        with self.db.session() as s:
            for vid, name, task in s.execute(select(Video.id, Agent.name, Video.task_id).join(Agent)):
                if vid not in sum(self.videos.values(), []):
                    self.videos.setdefault((name, task), []).append(vid)
        return report

    def annotator(self, name, is_admin=False):
        from evalapp.store.annotators import create_annotator
        a, token = create_annotator(self.db, name, is_admin=is_admin)
        return a.id, token

    def set_study(self, **values):
        from sqlalchemy import select
        from evalapp.store.studies import ensure_default_study
        from evalapp.store.models import Study
        ensure_default_study(self.db)
        with self.db.write() as s:
            st = s.scalar(select(Study).where(Study.name == "default"))
            for k, v in values.items():
                setattr(st, k, v)


CSRF_META = re.compile(r'<meta name="csrf-token" content="([^"]+)"')


def signed_in(app, token):
    """A test client signed in through the sign-in link, with the page's CSRF token."""
    c = app.test_client()
    r = c.get(f"/login/{token}")
    assert r.status_code == 302 and r.headers["Location"].endswith("/judge")
    page = c.get("/judge")
    assert page.status_code == 200
    c.csrf = CSRF_META.search(page.get_data(as_text=True)).group(1)
    return c


def bearer(token):
    return {"Authorization": f"Bearer {token}"}


def judge_some(arena, n=12):
    """n judgments by one annotator over the API; the agent whose name sorts first always wins."""
    from evalapp.store.models import Agent, Assignment, Video

    _, token = arena.annotator("judge")
    c = arena.app.test_client()
    for _ in range(n):
        pair = c.get("/api/next", headers=bearer(token)).get_json()
        with arena.db.session() as s:
            a = s.get(Assignment, pair["assignment"])
            left = s.get(Agent, s.get(Video, a.left_video_id).agent_id).name
            right = s.get(Agent, s.get(Video, a.right_video_id).agent_id).name
        outcome = "left" if left < right else "right"
        r = c.post("/api/judgments", json={"assignment": pair["assignment"], "outcome": outcome}, headers=bearer(token))
        assert r.status_code == 201


def signed_in_admin(arena):
    """A test client of a new admin, signed in (:func:`signed_in`)."""
    _, token = arena.annotator("boss", is_admin=True)
    return signed_in(arena.app, token)
