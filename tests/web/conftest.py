"""Fixtures for the web layer: a real SQLite instance with tasks, agents and real H.264 videos
(see tests/helpers/arena.py, shared with tests/e2e)."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers.arena import Arena, make_mp4, serving_copy


@pytest.fixture(scope="session")
def video_pool(tmp_path_factory):
    """64 distinct short videos in the serving format (re-encoded by the app's normaliser), made once per session."""
    folder = tmp_path_factory.mktemp("video_pool")
    return [serving_copy(make_mp4(folder / f"src{i:02d}.mp4", seed=i), folder / f"clip{i:02d}.mp4") for i in range(64)]


@pytest.fixture
def empty_arena(app):
    """Schema and tasks (the app of tests/conftest.py is on an initialised instance), no videos yet."""
    return Arena(app, Path(app.config["VIDEO_DIR"]))


@pytest.fixture
def arena(empty_arena, tmp_path):
    """3 agents x 2 tasks x 2 videos, imported by the real importer from files that carry the
    agent's name in their metadata (12 videos, 24 distinct pairs)."""
    empty_arena.import_videos(tmp_path / "incoming", per=2)
    return empty_arena


