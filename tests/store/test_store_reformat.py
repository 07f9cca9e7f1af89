"""`evalapp videos reformat`: videos stored before the serving format are re-encoded into it in place (served again,
same ids and outcomes), and a file that cannot be re-encoded is named and left as it was."""
from __future__ import annotations

import av
from click.testing import CliRunner
from sqlalchemy import select, update

from evalapp.cli import main
from evalapp.arena.imports import import_path
from evalapp.store.models import Video
from evalapp.arena.reformat import reformat_videos, unformatted_count
from evalapp.media.video_format import SERVING
from tests.helpers.arena import make_mp4


def _rows(db):
    with db.session() as s:
        return {v.id: (v.format, v.path, v.frames, v.agent_id, v.task_id) for v in s.scalars(select(Video))}


def test_reformat_brings_old_rows_into_the_serving_format(make_instance, tmp_path):
    inst = make_instance()
    for agent in ("A", "B"):
        make_mp4(tmp_path / "in" / agent / "collect_wood" / "episode_0.mp4", seed=len(agent) + ord(agent))
    import_path(inst.db, inst.video_dir, tmp_path / "in")
    before = _rows(inst.db)
    assert len(before) == 2 and all(f == SERVING.key for f, *_ in before.values())
    assert unformatted_count(inst.db) == 0
    with inst.db.write() as s:  # as a row stored before the format migration reads
        s.execute(update(Video).values(format=None))
    assert unformatted_count(inst.db) == 2

    result = CliRunner().invoke(main, ["--instance", str(inst.folder), "videos", "reformat"])
    assert result.exit_code == 0, result.output
    assert "re-encoded 2 videos" in result.output
    after = _rows(inst.db)
    assert unformatted_count(inst.db) == 0
    for vid, (fmt, path, frames, agent, task) in after.items():
        assert fmt == SERVING.key and (frames, agent, task) == before[vid][2:]
        with av.open(str(inst.video_dir / path)) as c:
            st = c.streams.video[0]
            assert (st.codec_context.width, st.codec_context.height) == (SERVING.width, SERVING.height)
            assert sum(1 for _ in c.decode(video=0)) == frames


def test_a_missing_file_is_named_and_its_row_kept(make_instance, tmp_path):
    inst = make_instance()
    make_mp4(tmp_path / "in" / "A" / "collect_wood" / "episode_0.mp4", seed=3)
    import_path(inst.db, inst.video_dir, tmp_path / "in")
    with inst.db.write() as s:
        s.execute(update(Video).values(format=None))
    (vid, (_, path, *_)), = _rows(inst.db).items()
    (inst.video_dir / path).unlink()
    report = reformat_videos(inst.db, inst.video_dir)
    assert report.done == [] and report.failed[0][0] == vid and "missing" in report.failed[0][1]
    assert _rows(inst.db)[vid][0] is None  # still unserved, nothing else changed
