"""`import`: folders <agent>/<task>/<file>, idempotent, a corrupt file rejected by name, the rest imported."""
from __future__ import annotations

import pytest
from sqlalchemy import select
from tests.helpers.videos import corrupt, decode, h264_with_metadata, opencv_mp4v

from evalapp.formats.import_layout import ImportFileError, parse_episode
from evalapp.arena.imports import import_path
from evalapp.store.models import Agent, Video


def _layout(root):
    h264_with_metadata(root / "GROOT" / "collect_wood" / "episode_3.mp4", "GROOT", seed=1)
    h264_with_metadata(root / "GROOT" / "collect_wood" / "episode_12.mp4", "GROOT", seed=2)
    opencv_mp4v(root / "VPT(bc)" / "collect_wood" / "run.mp4", seed=3)
    corrupt(root / "VPT(bc)" / "collect_wood" / "broken.mp4")
    (root / "notes.txt").write_text("not a video")
    return root


def _state(db, video_dir):
    with db.session() as s:
        rows = [(v.id, v.sha256, v.path, v.agent_id, v.task_id, v.episode)
                for v in s.scalars(select(Video).order_by(Video.id))]
        agents = [(a.name, a.kind) for a in s.scalars(select(Agent).order_by(Agent.name))]
    files = sorted(str(p.relative_to(video_dir)) for p in video_dir.rglob("*") if p.is_file())
    return rows, agents, files


def test_import_is_idempotent_and_rejects_corrupt_by_name(db, video_dir, tmp_path):
    src = _layout(tmp_path / "src")
    r1 = import_path(db, video_dir, src)
    assert len(r1.imported) == 3 and r1.skipped == [] and not r1.failed
    assert [label for label, _ in r1.rejected] == ["VPT(bc)/collect_wood/broken.mp4"]
    assert "not a decodable video" in r1.rejected[0][1]
    assert "broken.mp4" in r1.summary() and "imported 3, skipped 0 already present, rejected 1" in r1.summary()
    actions = {label: action for label, _, action in r1.imported}
    assert actions["VPT(bc)/collect_wood/run.mp4"] == "transcoded"
    assert actions["GROOT/collect_wood/episode_3.mp4"] == "transcoded"  # 96x64 into 640x360
    before = _state(db, video_dir)
    rows, agents, files = before
    assert agents == [("GROOT", "imported"), ("VPT(bc)", "imported")]  # agents created as kind "imported"
    assert sorted(r[5] for r in rows if r[5] is not None) == [3, 12]  # MineStudio episode numbers
    assert len(files) == 3 and all(f.endswith(".mp4") and f[:2] == f[3:5] for f in files)
    for _, _, path, *_ in rows:  # every stored file decodes as something Chromium plays
        assert decode(video_dir / path)[0] == "h264"

    r2 = import_path(db, video_dir, src)
    assert r2.imported == [] and len(r2.skipped) == 3 and len(r2.rejected) == 1
    assert _state(db, video_dir) == before  # same rows, same files on disk


def test_same_video_other_metadata_is_not_stored_twice(db, video_dir, tmp_path):
    a = h264_with_metadata(tmp_path / "a" / "x.mp4", "GROOT", seed=5)
    b = h264_with_metadata(tmp_path / "b" / "x.mp4", "SOMEONE-ELSE", seed=5)  # same pictures, other tags
    assert a.read_bytes() != b.read_bytes()
    assert len(import_path(db, video_dir, a, agent="GROOT", task_id="collect_dirt").imported) == 1
    r = import_path(db, video_dir, b, agent="GROOT", task_id="collect_dirt")
    assert r.imported == [] and len(r.skipped) == 1


def test_unknown_task_did_you_mean(db, video_dir, tmp_path):
    f = h264_with_metadata(tmp_path / "GROOT" / "colect_wood" / "e.mp4", "GROOT")
    with pytest.raises(ImportFileError, match=r"unknown task 'colect_wood'; did you mean 'collect_wood'"):
        import_path(db, video_dir, f, agent="GROOT", task_id="colect_wood")
    h264_with_metadata(tmp_path / "GROOT" / "collect_dirt" / "ok.mp4", "GROOT")
    r = import_path(db, video_dir, tmp_path)
    assert len(r.imported) == 1
    assert r.rejected == [("GROOT/colect_wood/e.mp4",
                           "unknown task 'colect_wood'; did you mean 'collect_wood', 'collect_wool', 'collect_dirt'?")]


def test_single_file_needs_agent_and_task_and_layout_errors(db, video_dir, tmp_path):
    f = h264_with_metadata(tmp_path / "one.mp4", "A")
    with pytest.raises(ImportFileError, match="needs --agent and --task"):
        import_path(db, video_dir, f, agent="A")
    with pytest.raises(ImportFileError, match="no such file"):
        import_path(db, video_dir, tmp_path / "missing")
    with pytest.raises(ImportFileError, match="no .mp4, .webm or .mov files"):
        (tmp_path / "empty").mkdir()
        import_path(db, video_dir, tmp_path / "empty")
    # a task folder with --agent and --task; a stray file at the wrong depth is rejected by name
    h264_with_metadata(tmp_path / "tf" / "episode_7.mp4", "A")
    h264_with_metadata(tmp_path / "tf" / "deeper" / "x.mp4", "A")
    r = import_path(db, video_dir, tmp_path / "tf", agent="STEVE-1(visual)", task_id="build_pillar")
    assert [label for label, *_ in r.imported] == ["episode_7.mp4"]
    assert r.rejected == [("deeper/x.mp4", "not laid out as <file> (with --agent and --task)")]


def test_import_everything_failed(db, video_dir, tmp_path):
    corrupt(tmp_path / "A" / "collect_wood" / "bad.mp4")
    r = import_path(db, video_dir, tmp_path)
    assert r.failed and r.imported == [] and not list(video_dir.rglob("*.mp4"))
    with db.session() as s:
        assert s.scalars(select(Agent)).all() == []  # no agent without videos


@pytest.mark.parametrize("stem, n", [("episode_3", 3), ("episode_012", 12), ("run-episode-4", 4), ("ep3", None),
                                     ("episode_x", None)])
def test_parse_episode(stem, n):
    assert parse_episode(stem) == n
