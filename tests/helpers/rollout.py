"""Helpers for the rollout tests: the CLI run in-process, the rollout rows of a database, the files of a video
store, a small imported clip, a stored video checked against the serving format, one pass of the jobs worker."""
from __future__ import annotations

from pathlib import Path

SIZE = "160x90"  # small frames keep the suite fast; the default 640x360 is what the benchmark measures


def evalapp(folder: Path, *args: str):
    """Run `evalapp --instance FOLDER ARGS...` in-process; returns click's Result."""
    from click.testing import CliRunner

    from evalapp.cli import main

    return CliRunner().invoke(main, ["--instance", str(folder), *args], catch_exceptions=False)


def rollout_rows(db):
    from sqlalchemy import select

    from evalapp.store.models import Agent, Video

    with db.session() as s:
        return [dict(agent=n, task=v.task_id, seed=v.seed, episode=v.episode, level=v.level, success=v.success,
                     path=v.path, frames=v.frames, origin=v.origin, id=v.id, sha=v.sha256)
                for v, n in s.execute(select(Video, Agent.name).join(Agent).order_by(Video.id))]


def store_files(video_dir: Path) -> set[str]:
    """Every file in the store outside .tmp, as paths relative to the store."""
    return {str(p.relative_to(video_dir)) for p in video_dir.rglob("*") if p.is_file() and ".tmp" not in p.parts}


def make_clip(path: Path, frames: int = 40, size=(160, 90), seed: int = 0) -> Path:
    """A small H.264 clip of moving noise (for imported reference videos)."""
    import av
    import numpy as np

    rng = np.random.default_rng(seed)
    with av.open(str(path), "w", format="mp4") as out:
        st = out.add_stream("libx264", rate=20)
        st.width, st.height = size
        st.pix_fmt = "yuv420p"
        for _ in range(frames):
            img = rng.integers(0, 255, (size[1], size[0], 3), dtype=np.uint8)
            for p in st.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                out.mux(p)
        for p in st.encode():
            out.mux(p)
    return path


def assert_h264(path: Path, frames: int, size=None) -> None:
    """Rendered at SIZE, stored in the serving format (``size``: the serving format's, unless given)."""
    import av

    from evalapp.media.video_format import SERVING

    size = SERVING.size if size is None else size
    data = path.read_bytes()
    assert data.index(b"moov") < data.index(b"mdat"), "not faststart: the index must come first"
    with av.open(str(path)) as c:
        st = c.streams.video[0]
        assert st.codec_context.name == "h264"
        assert st.codec_context.pix_fmt == "yuv420p"
        assert (st.codec_context.width, st.codec_context.height) == size
        assert float(st.average_rate) == 20.0
        assert sum(1 for _ in c.decode(st)) == frames


def run_worker_once(app):
    """Run the queued jobs of ``app``'s instance in this process (the worker's ``once`` pass)."""
    from evalapp.config import references_dir
    from evalapp.rollout.jobs import run_worker

    return run_worker(app.extensions["evalapp.db"], app.config["VIDEO_DIR"], references_dir(app.config), once=True)
