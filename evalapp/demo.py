"""Demo videos, made by the project itself, so a newcomer can judge right away (`evalapp demo`, `evalapp up`).

Until rollout generation exists, these stand in for agents' videos: synthetic animated scenes
(sky, ground, a task's target) encoded as H.264 with PyAV at 20 fps, and imported through the
real import path (probe, remux without metadata, content-addressed store). Every frame says
"DEMO DATA"; no frame and no metadata names the agent (the folder names do, as in a real import,
and those stay admin-only).

Why the agents look different: judging must be meaningful. Each demo agent has a skill
(``DEMO_AGENTS``): a skilled one turns to the target, walks up and completes it (logs collected,
pillar built); a weak one wanders and rarely finishes. Files are deterministic (seeded by agent,
task and episode), so making the demo twice stores nothing new.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Callable, Optional

import av
import cv2
import numpy as np

from .store.db import Database
from .store.importer import ImportReport, import_path

DEMO_AGENTS = {"VPT(bc)": 0.3, "STEVE-1(visual)": 0.6, "GROOT": 0.9}  # agent -> skill in [0, 1]
DEMO_TASKS = ("collect_wood", "collect_dirt", "build_pillar", "combat_enemies")
EPISODES = 2
WIDTH, HEIGHT = 256, 144  # 16:9 like Minecraft's 640x360, small enough to encode fast
FPS = 20  # as VPT / GROOT / MineStudio
SECONDS = 3.0

# target look per task (BGR): what the agent should reach and "complete"
_TARGET = {
    "collect_wood": {"body": (30, 75, 110), "top": (40, 140, 40), "done": "logs"},
    "collect_dirt": {"body": (40, 85, 135), "top": (60, 160, 80), "done": "dirt"},
    "build_pillar": {"body": (120, 120, 120), "top": (150, 150, 150), "done": "blocks"},
    "combat_enemies": {"body": (60, 140, 60), "top": (40, 90, 40), "done": "hits"},
}


@dataclass(frozen=True)
class DemoVideo:
    agent: str
    task: str
    episode: int
    path: Path


def _rng(agent: str, task: str, episode: int) -> np.random.Generator:
    return np.random.default_rng(zlib.crc32(f"{agent}|{task}|{episode}".encode()))


def _background(rng: np.random.Generator) -> np.ndarray:
    img = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
    horizon = HEIGHT // 2 + int(rng.integers(-8, 8))
    sky = np.linspace(235, 170, horizon)[:, None]
    img[:horizon, :, 0] = sky.astype(np.uint8)  # B
    img[:horizon, :, 1] = (sky * 0.8).astype(np.uint8)
    img[:horizon, :, 2] = (sky * 0.55).astype(np.uint8)
    img[horizon:, :] = (45, 125, 70)  # grass
    for _ in range(40):  # ground blocks' edges, so that walking is visible
        x, y = int(rng.integers(0, WIDTH)), int(rng.integers(horizon, HEIGHT))
        cv2.rectangle(img, (x, y), (x + 10, y + 5), (35, 105, 60), 1)
    return img


def _frames(agent: str, task: str, episode: int):
    """Yield (HEIGHT, WIDTH, 3) BGR frames of one demo episode."""
    rng = _rng(agent, task, episode)
    skill = float(np.clip(DEMO_AGENTS[agent] + rng.normal(0.0, 0.08), 0.05, 0.98))
    bg = _background(rng)
    look = _TARGET[task]
    n = int(SECONDS * FPS)
    target_x = float(rng.uniform(-1.2, 1.2)) * WIDTH  # where the target is, relative to the view centre
    dist = 1.0  # 1 far .. 0 reached
    yaw_drift = float(rng.normal(0.0, 1.0))
    progress = 0.0
    for t in range(n):
        # a skilled agent turns towards the target and walks; a weak one drifts and dithers
        turn = skill * 0.12 * -target_x + (1.0 - skill) * 6.0 * (yaw_drift + rng.normal(0.0, 1.5))
        target_x += turn
        facing = abs(target_x) < WIDTH * 0.25
        if facing:
            dist = max(0.0, dist - 0.035 * skill * (0.6 + rng.random()))
        if dist < 0.15 and facing:
            progress = min(1.0, progress + 0.05 * skill)
        shift = int(target_x * 0.25) % WIDTH
        frame = np.roll(bg, -shift, axis=1).copy()
        scale = 1.0 + 3.0 * (1.0 - dist)
        cx = int(WIDTH / 2 + target_x)
        base = HEIGHT // 2 + int(18 * scale)
        w, h = int(8 * scale), int(22 * scale)
        if task == "build_pillar":  # the pillar grows with progress
            blocks = int(round(progress * 5))
            bw = int(3 * scale) + 2
            cv2.rectangle(frame, (cx - bw, base - 2), (cx + bw, base + 2), (40, 40, 40), -1)  # the spot to build on
            for k in range(blocks):
                y = base - (k + 1) * bw
                cv2.rectangle(frame, (cx - bw // 2, y), (cx + bw // 2, y + bw), look["top"], -1)
                cv2.rectangle(frame, (cx - bw // 2, y), (cx + bw // 2, y + bw), (70, 70, 70), 1)
        elif progress < 1.0:
            fade = 1.0 - 0.6 * progress
            body = tuple(int(c * fade) for c in look["body"])
            cv2.rectangle(frame, (cx - w // 2, base - h), (cx + w // 2, base), body, -1)
            cv2.circle(frame, (cx, base - h), int(w * 1.2), look["top"], -1)
            if progress > 0 and t % 4 < 2:  # breaking/hitting flashes
                cv2.rectangle(frame, (cx - w, base - h - w), (cx + w, base), (255, 255, 255), 1)
        # HUD: crosshair, hotbar, the task counter (no agent name anywhere)
        cv2.line(frame, (WIDTH // 2 - 4, HEIGHT // 2), (WIDTH // 2 + 4, HEIGHT // 2), (255, 255, 255), 1)
        cv2.line(frame, (WIDTH // 2, HEIGHT // 2 - 4), (WIDTH // 2, HEIGHT // 2 + 4), (255, 255, 255), 1)
        cv2.rectangle(frame, (WIDTH // 2 - 45, HEIGHT - 12), (WIDTH // 2 + 45, HEIGHT - 3), (60, 60, 60), -1)
        count = int(round(progress * (5 if task == "build_pillar" else 3)))
        cv2.putText(frame, f"{look['done']}: {count}", (WIDTH // 2 - 40, HEIGHT - 5), cv2.FONT_HERSHEY_PLAIN,
                    0.7, (255, 255, 255), 1, cv2.LINE_AA)
        cv2.rectangle(frame, (3, 3), (84, 17), (0, 0, 170), -1)
        cv2.putText(frame, "DEMO DATA", (6, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1, cv2.LINE_AA)
        yield frame


def write_demo_video(agent: str, task: str, episode: int, path: Path) -> Path:
    """Encode one demo episode as H.264 yuv420p MP4 (PyAV), written atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial")
    with av.open(str(tmp), "w", format="mp4") as c:
        st = c.add_stream("libx264", rate=FPS)
        st.width, st.height, st.pix_fmt = WIDTH, HEIGHT, "yuv420p"
        st.codec_context.time_base = Fraction(1, FPS)
        st.options = {"preset": "veryfast", "crf": "23", "threads": "1"}
        for i, img in enumerate(_frames(agent, task, episode)):
            frame = av.VideoFrame.from_ndarray(img, format="bgr24")
            frame.pts = i
            for pkt in st.encode(frame):
                c.mux(pkt)
        for pkt in st.encode():
            c.mux(pkt)
    tmp.replace(path)
    return path


def make_demo_videos(src_dir: str | Path, agents: Optional[dict[str, float]] = None,
                     tasks: tuple[str, ...] = DEMO_TASKS, episodes: int = EPISODES) -> list[DemoVideo]:
    """Write ``<src_dir>/<agent>/<task>/episode_<n>.mp4`` (existing files are kept)."""
    src_dir = Path(src_dir)
    out = []
    for agent in agents or DEMO_AGENTS:
        for task in tasks:
            for ep in range(episodes):
                p = src_dir / agent / task / f"episode_{ep}.mp4"
                if not p.exists():
                    write_demo_video(agent, task, ep, p)
                out.append(DemoVideo(agent, task, ep, p))
    return out


def make_and_import_demo(db: Database, video_dir: str | Path, src_dir: str | Path,
                         progress: Optional[Callable[[str], None]] = None) -> ImportReport:
    """Make the demo videos under ``src_dir`` and import them (origin "demo") like any folder."""
    make_demo_videos(src_dir)
    return import_path(db, video_dir, src_dir, origin="demo", progress=progress)
