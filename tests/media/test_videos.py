"""The video store: every file re-encoded into the serving format, metadata gone, stored content-addressed."""
from __future__ import annotations

import pytest
from tests.helpers.videos import corrupt, decode, h264_with_metadata, opencv_mp4v, vp9_webm

from evalapp.media.video_format import SERVING
from evalapp.media.probe import VideoError, probe
from evalapp.media.videos import sha256_file, store_video


def test_opencv_mp4v_is_transcoded_to_h264(tmp_path):
    src = opencv_mp4v(tmp_path / "cv.mp4", frames=20)
    assert probe(src).codec == "mpeg4"
    stored = store_video(src, tmp_path / "store")
    assert stored.action == "transcoded" and stored.format == SERVING.key
    f = tmp_path / "store" / stored.path
    codec, frames, _, _ = decode(f)
    assert codec == "h264" and frames == 20
    assert stored.probe.pix_fmt == "yuv420p" and stored.probe.frames == 20
    assert (stored.probe.width, stored.probe.height) == SERVING.size
    data = f.read_bytes()
    assert data.find(b"moov") < data.find(b"mdat")  # faststart: the index first


def test_mp4v_rejected_without_transcode(tmp_path):
    src = opencv_mp4v(tmp_path / "cv.mp4")
    with pytest.raises(VideoError, match=r"mpeg4 96x64 at 20 fps, not the serving format.*--no-transcode"):
        store_video(src, tmp_path / "store", transcode=False)
    assert not any((tmp_path / "store").rglob("*.mp4"))  # nothing left behind


def test_metadata_naming_the_agent_is_gone_after_the_re_encode(tmp_path):
    src = h264_with_metadata(tmp_path / "g.mp4", "GROOT", frames=24, audio=True)
    _, _, cmeta, smeta = decode(src)
    assert "GROOT" in cmeta["title"] + cmeta["comment"] and "GROOT" in smeta["handler_name"]  # the test is real
    stored = store_video(src, tmp_path / "store")
    assert stored.action == "transcoded"  # 96x64 -> 640x360
    f = tmp_path / "store" / stored.path
    codec, frames, cmeta, smeta = decode(f)
    assert codec == "h264" and frames == 24
    assert not ({"title", "comment", "encoder"} & set(cmeta)), cmeta
    assert all("GROOT" not in str(v) for v in [*cmeta.values(), *smeta.values()])
    assert b"GROOT" not in f.read_bytes()
    import av

    with av.open(str(f)) as c:
        assert len(c.streams) == 1 and not c.streams.audio  # audio dropped
    # content-addressed, deterministic: the same input gives the same file
    assert f.name == f"{stored.sha256}.mp4" and f.parent.name == stored.sha256[:2] and sha256_file(f) == stored.sha256
    again = store_video(src, tmp_path / "store")
    assert again.path == stored.path
    assert sorted(p.name for p in (tmp_path / "store").rglob("*.mp4")) == [f.name]


def test_vp9_webm_becomes_h264_mp4(tmp_path):
    stored = store_video(vp9_webm(tmp_path / "v.webm"), tmp_path / "store")
    assert stored.action == "transcoded" and stored.path.endswith(".mp4")
    codec, frames, cmeta, _ = decode(tmp_path / "store" / stored.path)
    assert codec == "h264" and frames == 20 and "title" not in cmeta


def test_corrupt_and_truncated_files_are_rejected(tmp_path):
    with pytest.raises(VideoError, match="not a decodable video"):
        probe(corrupt(tmp_path / "bad.mp4"))
    (tmp_path / "empty.mp4").write_bytes(b"")
    with pytest.raises(VideoError, match="empty file"):
        probe(tmp_path / "empty.mp4")
    good = h264_with_metadata(tmp_path / "g.mp4", "X", frames=20).read_bytes()
    (tmp_path / "half.mp4").write_bytes(good[: len(good) // 2])
    with pytest.raises(VideoError):
        probe(tmp_path / "half.mp4")


def test_mov_h264_becomes_mp4(tmp_path):
    import av
    import numpy as np

    src = tmp_path / "clip.mov"
    with av.open(str(src), "w", format="mov") as c:
        c.metadata["title"] = "GROOT take 1"
        st = c.add_stream("libx264", rate=20)
        st.width, st.height, st.pix_fmt = 64, 64, "yuv420p"
        for i in range(20):
            for p in st.encode(av.VideoFrame.from_ndarray(np.full((64, 64, 3), i * 10, np.uint8), format="rgb24")):
                c.mux(p)
        for p in st.encode():
            c.mux(p)
    stored = store_video(src, tmp_path / "store")
    assert stored.action == "transcoded" and stored.path.endswith(".mp4")
    codec, frames, cmeta, _ = decode(tmp_path / "store" / stored.path)
    assert codec == "h264" and frames == 20 and "title" not in cmeta


def test_odd_sized_mjpeg_gets_the_serving_size(tmp_path):
    import cv2
    import numpy as np

    src = tmp_path / "odd.avi"
    w = cv2.VideoWriter(str(src), cv2.VideoWriter_fourcc(*"MJPG"), 20, (97, 65))
    for i in range(20):
        w.write(np.full((65, 97, 3), i * 12, np.uint8))
    w.release()
    stored = store_video(src, tmp_path / "store")
    assert stored.action == "transcoded" and (stored.probe.width, stored.probe.height) == SERVING.size
    assert decode(tmp_path / "store" / stored.path)[:2] == ("h264", 20)
