"""Fixtures for the domain-layer tests: the arena's functions called directly on an initialised instance's real
SQLite (or PostgreSQL) database, without Flask or HTTP. Videos are rows only (no file is read by the rules under
test); annotators are made by the store's own function."""
from __future__ import annotations

import random
import secrets
from dataclasses import dataclass, field

import pytest

AGENTS = ("GROOT", "VPT(bc)", "STEVE-1")
TASKS = ("collect_wood", "build_snow_golems")


@dataclass
class Domain:
    db: object
    videos: dict = field(default_factory=dict)  # (agent, task) -> [video ids]
    agent_of: dict = field(default_factory=dict)  # video id -> agent name

    def add_video(self, agent: str, task: str, *, frames: int = 20, seed=None, level=None) -> int:
        """One judgeable video row (in the serving format) of ``agent`` for ``task``."""
        from evalapp.store.catalog import get_or_create_agent
        from evalapp.store.models import Video
        from evalapp.media.video_format import SERVING

        sha = secrets.token_hex(32)
        with self.db.write() as s:
            v = Video(sha256=sha, source_sha256=sha, agent_id=get_or_create_agent(s, agent).id, task_id=task,
                      path=f"{sha[:2]}/{sha}.mp4", frames=frames, duration_s=frames / 20, width=64, height=48,
                      codec="h264", format=SERVING.key, seed=seed, level=level)
            s.add(v)
            s.flush()
            vid = v.id
        self.videos.setdefault((agent, task), []).append(vid)
        self.agent_of[vid] = agent
        return vid

    def add_pool(self, agents=AGENTS, tasks=TASKS, per: int = 2) -> None:
        for agent in agents:
            for task in tasks:
                for _ in range(per):
                    self.add_video(agent, task)

    def annotator(self, name: str, is_admin: bool = False) -> int:
        from evalapp.store.annotators import create_annotator

        return create_annotator(self.db, name, is_admin=is_admin)[0].id

    def served_videos(self, served) -> tuple[int, int]:
        """(left video id, right video id) behind a :class:`~evalapp.arena.serving.ServedPair`."""
        from evalapp.store import judging

        with judging.reader(self.db) as conn:
            row = judging.token_row(conn, served.left_token)
        return row.left_video_id, row.right_video_id

    def served_agents(self, served) -> tuple[str, str]:
        left, right = self.served_videos(served)
        return self.agent_of[left], self.agent_of[right]

    def judge(self, annotator_id: int, n: int, vote) -> list[tuple[int, int, str]]:
        """Serve and judge ``n`` pairs; ``vote(left agent, right agent)`` gives each outcome. Returns
        (left video, right video, outcome) of each."""
        from evalapp.arena import judgments, serving

        out = []
        for k in range(n):
            p = serving.next_assignment(self.db, annotator_id, rng=random.Random(k))
            outcome = vote(*self.served_agents(p))
            judgments.submit_judgment(self.db, annotator_id, p.assignment_id, outcome)
            out.append((*self.served_videos(p), outcome))
        return out


@pytest.fixture
def domain(make_instance):
    """An initialised instance (tasks, the default study) with no videos yet."""
    return Domain(make_instance().db)


@pytest.fixture
def pool(domain):
    """Three agents with two videos each for two tasks."""
    domain.add_pool()
    return domain
