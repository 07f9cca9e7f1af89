"""The episode format and its lazy loader."""
from __future__ import annotations

import json

import numpy as np
import pytest

from groot import actions as A
from groot.data import EpisodeDataset, EpisodeFormatError, make_synthetic_episodes, write_episode
from groot.frames import resize_frames


def test_segments_targets_and_previous_actions(tmp_path):
    frames = np.random.default_rng(0).integers(0, 256, (10, 20, 30, 3), dtype=np.uint8)
    acts = [A.null_action() if t in (3, 4) else {"forward": 1, "camera": [0.0, float(t)]} for t in range(10)]
    write_episode(tmp_path / "ep", frames, acts)
    ds = EpisodeDataset(tmp_path, image_size=16, chunk=4)
    assert len(ds) == 2  # 8 non-null steps -> 2 segments of 4
    seg = ds[0]
    assert seg["frames"].shape == (4, 16, 16, 3) and seg["frames"].dtype == np.uint8
    kept = [0, 1, 2, 5]
    expect = [A.env_to_agent(acts[t]) for t in kept]
    assert seg["button"].tolist() == [b for b, _ in expect] and seg["camera"].tolist() == [c for _, c in expect]
    assert seg["prev_button"][0] == A.NULL_BUTTON and seg["prev_camera"][0] == A.NULL_CAMERA
    assert seg["prev_camera"][1:].tolist() == [c for _, c in expect[:-1]]
    assert np.array_equal(seg["frames"][3], resize_frames(frames[5:6], 16)[0])  # frame 5 follows frame 2
    assert seg["first"].tolist() == [True, False, False, False] and seg["mask"].all()
    assert seg["start"].tolist() == [True, False, False, False]  # the episode's first step
    seg2 = ds[1]  # the second segment's first previous action is the first segment's last action
    assert seg2["prev_camera"][0] == expect[-1][1]
    assert seg2["first"][0] and not seg2["start"].any()  # a segment start, not the episode's
    keep_all = EpisodeDataset(tmp_path, image_size=16, chunk=4, drop_null=False)
    assert len(keep_all) == 3 and keep_all[2]["mask"].tolist() == [True, True, False, False]


def test_frames_are_memory_mapped(synthetic_data):
    ds = EpisodeDataset(synthetic_data, image_size=32, chunk=24)
    assert isinstance(ds.episodes[0].frames(), np.memmap)
    assert ds.batch([0, 1])["frames"].shape == (2, 24, 32, 32, 3)


def test_mp4_episodes_are_decoded(tmp_path):
    root = make_synthetic_episodes(tmp_path / "v", n_episodes=1, length=16, size=32, as_video=True)
    ds = EpisodeDataset(root, image_size=32, chunk=8)
    assert (root / "ep_0000" / "video.mp4").is_file() and len(ds) == 2
    assert ds[0]["frames"].shape == (8, 32, 32, 3) and ds[0]["frames"].std() > 5


def test_bad_episodes_name_the_file(tmp_path):
    with pytest.raises(EpisodeFormatError, match="not a directory"):
        EpisodeDataset(tmp_path / "nope", 32)
    ep = tmp_path / "d" / "ep"
    ep.mkdir(parents=True)
    with pytest.raises(EpisodeFormatError, match="missing actions.jsonl"):
        EpisodeDataset(tmp_path / "d", 32)
    (ep / "actions.jsonl").write_text(json.dumps({"forward": 1}) + "\n{oops\n")
    with pytest.raises(EpisodeFormatError, match=r"actions.jsonl:2: not JSON"):
        EpisodeDataset(tmp_path / "d", 32)
    (ep / "actions.jsonl").write_text(json.dumps({"forward": 1}) + "\n")
    with pytest.raises(EpisodeFormatError, match="missing frames.npy"):
        EpisodeDataset(tmp_path / "d", 32)
    np.save(ep / "frames.npy", np.zeros((2, 8, 8, 3), np.uint8))
    with pytest.raises(EpisodeFormatError, match="2 frames but 1 actions"):
        EpisodeDataset(tmp_path / "d", 32)
    np.save(ep / "frames.npy", np.zeros((1, 8, 8), np.float32))
    with pytest.raises(EpisodeFormatError, match="frames.npy: expected uint8"):
        EpisodeDataset(tmp_path / "d", 32)
