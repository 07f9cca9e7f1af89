"""`import` names every entry it does not import, and why: symlink loops, dangling symlinks, FIFOs, directory loops,
symlinked folders, hidden entries, non-video files; a cut-off MP4 is rejected as truncated."""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from sqlalchemy import func, select

from evalapp.formats.import_layout import ImportFileError
from evalapp.arena.imports import import_path
from evalapp.store.models import Video
from evalapp.media.mp4_boxes import truncation
from evalapp.media.probe import VideoError, probe
from tests.helpers.videos import corrupt, h264_with_metadata

TASK = "GROOT/collect_wood"


def _hostile(root: Path) -> Path:
    folder = root / TASK
    h264_with_metadata(folder / "good.mp4", "GROOT", seed=1)
    os.symlink("loop.mp4", folder / "loop.mp4")                 # a symlink to itself
    os.symlink("nowhere.mp4", folder / "dangling.mp4")          # to nothing
    os.mkfifo(folder / "pipe.mp4")                              # opening it would block the import
    os.symlink("pipe.mp4", folder / "to_pipe.mp4")
    os.symlink("..", folder / "up")                             # back up the tree: a directory loop
    os.symlink(".", root / "GROOT" / "self")                    # to its own folder
    (root / "elsewhere" / "collect_wood").mkdir(parents=True)
    os.symlink(root / "elsewhere", root / "VPT(bc)")            # an agent folder that is a symlink
    h264_with_metadata(root / ".cache" / "x" / "collect_wood" / "a.mp4", "x", seed=2)
    (root / "notes.txt").write_text("not a video")
    whole = h264_with_metadata(root / "tmp" / "whole.mp4", "GROOT", frames=40, seed=3).read_bytes()
    (folder / "cut.mp4").write_bytes(whole[: len(whole) * 3 // 4])
    (root / "tmp" / "whole.mp4").unlink()
    (root / "tmp").rmdir()
    return root


def test_every_entry_not_imported_is_named_with_why(db, video_dir, tmp_path):
    root = _hostile(tmp_path / "src")
    report = import_path(db, video_dir, root)  # returns at all: the FIFO was never opened
    assert [label for label, *_ in report.imported] == [f"{TASK}/good.mp4"]
    rejected = dict(report.rejected)
    assert list(rejected) == [f"{TASK}/cut.mp4"]
    assert rejected[f"{TASK}/cut.mp4"].startswith("truncated:") and "cut off" in rejected[f"{TASK}/cut.mp4"]
    assert report.ignored == ["notes.txt"]
    why = dict(report.passed_over)
    assert set(why) == {".cache", "GROOT/self", f"{TASK}/dangling.mp4", f"{TASK}/loop.mp4", f"{TASK}/pipe.mp4",
                        f"{TASK}/to_pipe.mp4", f"{TASK}/up", "VPT(bc)"}, why
    assert "hidden" in why[".cache"]
    assert "symlink loop" in why[f"{TASK}/loop.mp4"]
    assert "dangling symlink" in why[f"{TASK}/dangling.mp4"] and "nowhere.mp4" in why[f"{TASK}/dangling.mp4"]
    assert "FIFO" in why[f"{TASK}/pipe.mp4"] and "symlink to a FIFO" in why[f"{TASK}/to_pipe.mp4"]
    assert "directory loop" in why[f"{TASK}/up"] and "directory loop" in why["GROOT/self"]
    assert "symlink to a folder, not followed" in why["VPT(bc)"]
    summary = report.summary()
    assert "passed over 8 other entries" in summary.splitlines()[0]
    for label in [*why, "notes.txt", f"{TASK}/cut.mp4"]:
        assert label in summary, label
    with db.session() as s:
        assert s.scalar(select(func.count(Video.id))) == 1


def test_a_folder_of_nothing_importable_names_what_it_passed_over(db, video_dir, tmp_path):
    root = tmp_path / "src"
    (root / TASK).mkdir(parents=True)
    os.symlink("gone.mp4", root / TASK / "ep.mp4")
    with pytest.raises(ImportFileError, match=r"passed over GROOT/collect_wood/ep\.mp4: a dangling symlink"):
        import_path(db, video_dir, root)


def test_one_named_entry_that_is_no_file_says_what_it_is(db, video_dir, tmp_path):
    os.mkfifo(tmp_path / "p.mp4")
    os.symlink("gone.mp4", tmp_path / "d.mp4")
    with pytest.raises(ImportFileError, match="FIFO"):
        import_path(db, video_dir, tmp_path / "p.mp4", agent="GROOT", task_id="collect_wood")
    with pytest.raises(ImportFileError, match="dangling symlink"):
        import_path(db, video_dir, tmp_path / "d.mp4", agent="GROOT", task_id="collect_wood")


@pytest.mark.parametrize("keep", [0.999, 0.5, 0.1])
def test_a_cut_off_mp4_is_called_truncated(tmp_path, keep):
    whole = h264_with_metadata(tmp_path / "whole.mp4", "GROOT", frames=40, seed=4)
    assert truncation(whole) is None and probe(whole).frames == 40
    cut = tmp_path / "cut.mp4"
    data = whole.read_bytes()
    cut.write_bytes(data[: max(16, int(len(data) * keep))])
    with pytest.raises(VideoError, match="^truncated"):
        probe(cut)


def test_garbage_after_an_mp4_header_is_still_undecodable_not_truncated(tmp_path):
    assert truncation(corrupt(tmp_path / "broken.mp4")) is None
    with pytest.raises(VideoError, match="not a decodable video"):
        probe(tmp_path / "broken.mp4")
