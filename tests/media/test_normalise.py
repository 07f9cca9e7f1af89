"""Normalising imports: the limits (a clear error naming the file), the frame-rate and size conversion (the right
source frame in each output slot, letterboxed), and a source already in the serving format re-encoded anyway."""
from __future__ import annotations

from pathlib import Path

import av
import numpy as np
import pytest

from evalapp.arena.imports import import_path
from evalapp.media.normalise import MAX_SECONDS, MAX_SIDE, MIN_SIDE
from evalapp.media.video_format import FormatWriter, SERVING
from evalapp.media.probe import VideoError
from evalapp.media.videos import store_video
from tests.helpers.mp4 import sei_units, skeleton, stream_facts
from tests.helpers.videos import encode


def _grey(n: int, size=(64, 64), step: int = 4):
    """n uniformly grey frames (level step * i)."""
    w, h = size
    return [np.full((h, w, 3), min(255, step * i), np.uint8) for i in range(n)]


BITS = 6


def _numbered(n: int):
    """64x64 frames showing their index in binary: bit b white or black in columns 10b..10b+9."""
    out = []
    for i in range(n):
        img = np.zeros((64, 64, 3), np.uint8)
        for b in range(BITS):
            if i >> b & 1:
                img[:, 10 * b:10 * b + 10] = 255
        out.append(img)
    return out


def _numbers(path: Path) -> list[int]:
    """The index each output frame shows (the 64x64 picture is 360x360 in the middle of 640x360)."""
    scale, x0 = SERVING.height / 64, (SERVING.width - SERVING.height) // 2
    xs = [int(x0 + (10 * b + 5) * scale) for b in range(BITS)]
    with av.open(str(path)) as c:
        rows = [f.to_ndarray(format="rgb24")[SERVING.height // 2] for f in c.decode(video=0)]
    return [sum(1 << b for b, x in enumerate(xs) if row[x].mean() > 128) for row in rows]


@pytest.mark.parametrize("size, fps, frames, message", [
    ((2, 2), 20, 20, "the video is 2x2; accepted are 64 to 1920 px per side"),
    ((64, 62), 20, 20, "the video is 64x62; accepted are 64 to 1920 px per side"),
    ((MAX_SIDE + 2, 64), 20, 20, f"the video is {MAX_SIDE + 2}x64; accepted are 64 to 1920 px per side"),
    ((64, 64), 20, 19, "the video lasts 0.95 s; accepted are 1 to 600 s"),
    ((64, 64), 1, MAX_SECONDS + 2,
     f"the video lasts {MAX_SECONDS + 2:.2f} s (as its container says); accepted are 1 to 600 s"),
])
def test_limits_reject_the_file_by_name(db, video_dir, tmp_path, size, fps, frames, message):
    src = encode(tmp_path / "in" / "A" / "collect_wood" / "episode_0.mp4", _grey(frames, size, step=0), fps=fps,
                  codec="mpeg4" if max(size) > 1000 else "libx264")
    ok = encode(tmp_path / "in" / "A" / "collect_wood" / "episode_1.mp4", _grey(20, (MIN_SIDE, MIN_SIDE)))
    report = import_path(db, video_dir, tmp_path / "in")
    assert report.rejected == [("A/collect_wood/episode_0.mp4", message)]
    assert "  rejected A/collect_wood/episode_0.mp4: " + message in report.summary()
    assert [label for label, *_ in report.imported] == ["A/collect_wood/episode_1.mp4"]  # 64x64, 1 s: accepted
    assert src.exists() and ok.exists()


def test_a_4000x4000_file_is_refused_before_it_is_decoded(tmp_path, monkeypatch):
    import cv2

    src = tmp_path / "huge.avi"
    w = cv2.VideoWriter(str(src), cv2.VideoWriter_fourcc(*"MJPG"), 20, (4000, 4000))
    for _ in range(2):
        w.write(np.zeros((4000, 4000, 3), np.uint8))
    w.release()
    import evalapp.media.videos as videos

    def no_decoding(*a, **k):
        raise AssertionError("probe ran: the header check should have refused the file")

    monkeypatch.setattr(videos, "probe", no_decoding)
    with pytest.raises(VideoError, match="the video is 4000x4000; accepted are 64 to 1920 px per side"):
        store_video(src, tmp_path / "store")


@pytest.mark.parametrize("fps, n, expected", [
    (30, 60, [int(1.5 * k) for k in range(40)]),  # 2 s: 40 slots, each the frame on screen at k/20 s
    (10, 15, [k // 2 for k in range(30)]),  # 1.5 s: every source frame twice
    (20, 25, list(range(25))),  # the serving rate: frame for frame
])
def test_other_frame_rates_show_the_frame_on_screen_at_each_slot(tmp_path, fps, n, expected):
    stored = store_video(encode(tmp_path / "src.mp4", _numbered(n), fps=fps), tmp_path / "store")
    assert stored.probe.frames == len(expected) and stored.probe.fps == SERVING.fps
    assert _numbers(tmp_path / "store" / stored.path) == expected


def test_another_aspect_ratio_is_centred_on_black(tmp_path):
    white = [np.full((240, 320, 3), 255, np.uint8)] * 20  # 4:3 -> 480x360 in the middle of 640x360
    stored = store_video(encode(tmp_path / "w.mp4", white), tmp_path / "store")
    with av.open(str(tmp_path / "store" / stored.path)) as c:
        img = next(c.decode(video=0)).to_ndarray(format="rgb24")
    assert img.shape == (SERVING.height, SERVING.width, 3)
    assert img[:, :76].max() < 20 and img[:, -76:].max() < 20  # black bars of 80 px (a few px of filter edge)
    assert img[:, 84:-84].min() > 235


def test_a_source_already_in_the_format_is_re_encoded_with_nothing_of_its_encoder(tmp_path):
    """A foreign x264 at 640x360, 20 fps (other preset, CRF, B-frames, keyframe interval, tags): the stored file's
    SPS/PPS and every other non-picture byte are those of the app's own encoder, and its SEI string is gone."""
    ramp = np.broadcast_to(np.linspace(0, 255, 640, dtype=np.uint8)[None, :, None], (360, 640, 3))
    frames = [np.roll(ramp, 8 * i, axis=1) for i in range(24)]
    src = encode(tmp_path / "foreign.mp4", frames, options={"preset": "slow", "crf": "18", "x264-params": "bframes=3:keyint=12"},
                  tags={"title": "GROOT", "encoder": "GROOT-recorder"})
    assert any(b"x264 - core" in u for u in sei_units(src))  # the test is real: the source carries x264's string
    stored = store_video(src, tmp_path / "store")
    assert stored.action == "re-encoded"
    out = tmp_path / "store" / stored.path
    assert sei_units(out) == [] and b"x264" not in out.read_bytes() and b"GROOT" not in out.read_bytes()

    ours = FormatWriter(tmp_path / "ours.mp4")  # what a rollout writes: the same 24 pictures
    for f in frames:
        ours.write(f)
    ours.close()
    assert skeleton(out) == skeleton(tmp_path / "ours.mp4")
    facts, mine = stream_facts(out), stream_facts(tmp_path / "ours.mp4")
    assert facts == mine and facts["profile"] == SERVING.profile and facts["keyframes"] == [0]
    assert stream_facts(src)["extradata"] != facts["extradata"]  # the source's SPS/PPS did differ


def test_a_recording_with_actions_must_be_at_the_serving_rate(db, video_dir, tmp_path):
    """MineStudio v1 actions are one per frame: a 30 fps recording would be resampled to 20 fps and its actions
    would no longer belong to any frame, so it is refused by name and nothing is stored."""
    import json

    from tests.helpers.minestudio import steps

    folder = tmp_path / "in" / "GROOT" / "collect_wood"
    encode(folder / "episode_0.mp4", _grey(31, step=8), fps=30)
    (folder / "episode_0_action.json").write_text(json.dumps([{}] + steps(30)))
    report = import_path(db, video_dir, tmp_path / "in")
    assert report.rejected == [("GROOT/collect_wood/episode_0.mp4",
                                "GROOT/collect_wood/episode_0.mp4 actions: one action per frame at 30 fps, but videos "
                                "are stored at 20 fps (21 frames); record at 20 fps to import the actions")]
    assert not list(video_dir.rglob("*.mp4"))
