"""The episode format GROOT trains on, a lazy segment loader, and a tiny synthetic-episode maker.

Episode format: a data folder holds one sub-folder per episode (any name; sorted order is the episode order):

    DATA/
      ep_0001/
        frames.npy      uint8 (T, H, W, 3) RGB, any H x W (resized to the model's size when read)
                        -- or video.mp4 (any codec PyAV decodes; the first video stream, T frames)
        actions.jsonl   T lines, line t = the MineRL action dict taken after seeing frame t
                        (keys as groot.actions.MINERL_KEYS; missing keys = not pressed; camera = [pitch, yaw]
                        degrees)
        meta.json       optional, free-form (task id, seed, ...); not read by training
      ep_0002/ ...

Why this shape: frames.npy memory-maps, so a loader reads only the segment it needs; an mp4 keeps
recorded rollouts small; JSON lines of MineRL dicts are what every Minecraft tool writes and what
``evalapp`` rollouts produce, and they stay human-readable.

Segments: each episode is cut into consecutive segments of T = chunk (128) steps; the last, shorter
one is padded and masked. Null actions are dropped first, as VPT's behaviour cloning does (idle frames teach
the policy to idle); ``drop_null=False`` keeps them.
"""
from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from . import actions as A
from .errors import GrootError
from .frames import resize_frames


class EpisodeFormatError(GrootError):
    """An episode folder that does not follow the documented format (the message names the file)."""


def read_video(path: Path) -> np.ndarray:
    """Decode every frame of a video file with PyAV -> (T, H, W, 3) uint8 RGB."""
    import av

    try:
        with av.open(str(path)) as container:
            frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    except (av.error.FFmpegError, IndexError) as exc:  # IndexError: no video stream
        raise EpisodeFormatError(f"{path}: cannot decode video ({exc})") from exc
    if not frames:
        raise EpisodeFormatError(f"{path}: video has no frames")
    return np.stack(frames)


def read_actions(path: Path) -> list[dict]:
    actions = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                a = json.loads(line)
            except json.JSONDecodeError as exc:
                raise EpisodeFormatError(f"{path}:{n}: not JSON ({exc.msg})") from exc
            if not isinstance(a, dict):
                raise EpisodeFormatError(f"{path}:{n}: expected a MineRL action dict, got {type(a).__name__}")
            actions.append(a)
    return actions


@dataclass
class Episode:
    """One episode folder, indexed: joint action indices are computed up front, frames stay on disk."""

    path: Path
    buttons: np.ndarray   # (T,) int64 joint button index per step
    cameras: np.ndarray   # (T,) int64 joint camera index per step
    keep: np.ndarray      # (K,) int64 step indices kept (null actions dropped, if asked)
    _frames: Optional[np.ndarray] = None
    _features: dict = field(default_factory=dict)  # backbone key -> its cached embeddings (memory-mapped)

    @classmethod
    def open(cls, path: Path, drop_null: bool = True) -> "Episode":
        path = Path(path)
        act_path = path / "actions.jsonl"
        if not act_path.is_file():
            raise EpisodeFormatError(f"{path}: missing actions.jsonl")
        actions = read_actions(act_path)
        try:
            buttons, cameras = A.env_to_agent_batch(actions)
        except (TypeError, ValueError) as exc:
            raise EpisodeFormatError(f"{act_path}: bad action dict ({exc})") from exc
        n_frames = cls._count_frames(path)
        if n_frames != len(actions):
            raise EpisodeFormatError(f"{path}: {n_frames} frames but {len(actions)} actions in actions.jsonl")
        null = (buttons == A.NULL_BUTTON) & (cameras == A.NULL_CAMERA)
        keep = np.flatnonzero(~null) if drop_null else np.arange(len(actions))
        return cls(path, buttons, cameras, keep)

    @staticmethod
    def _count_frames(path: Path) -> int:
        npy, mp4 = path / "frames.npy", path / "video.mp4"
        if npy.is_file():
            try:
                arr = np.load(npy, mmap_mode="r")
            except ValueError as exc:
                raise EpisodeFormatError(f"{npy}: not a NumPy array file ({exc})") from exc
            if arr.ndim != 4 or arr.shape[-1] != 3 or arr.dtype != np.uint8:
                raise EpisodeFormatError(f"{npy}: expected uint8 (T, H, W, 3), got {arr.dtype} {arr.shape}")
            return len(arr)
        if mp4.is_file():
            import av

            try:
                with av.open(str(mp4)) as c:
                    n = c.streams.video[0].frames
            except (av.error.FFmpegError, IndexError) as exc:
                raise EpisodeFormatError(f"{mp4}: cannot open video ({exc})") from exc
            return n if n > 0 else len(read_video(mp4))
        raise EpisodeFormatError(f"{path}: missing frames.npy (or video.mp4)")

    def frames(self) -> np.ndarray:
        """(T, H, W, 3) uint8: a memory map for frames.npy, a decoded array (cached) for video.mp4."""
        if self._frames is None:
            npy = self.path / "frames.npy"
            self._frames = np.load(npy, mmap_mode="r") if npy.is_file() else read_video(self.path / "video.mp4")
        return self._frames

    def features(self, key: str) -> np.ndarray:
        """(T, d) float16: the cached embeddings of a frozen backbone (groot/features.py), memory-mapped."""
        if key not in self._features:
            path = self.path / f"x-{key}.npy"
            if not path.is_file():
                raise EpisodeFormatError(f"{path}: no cached embeddings of backbone {key} (groot/features.py)")
            x = np.load(path, mmap_mode="r")
            if len(x) != len(self.buttons):
                raise EpisodeFormatError(f"{path}: {len(x)} embeddings for {len(self.buttons)} steps")
            self._features[key] = x
        return self._features[key]


class EpisodeDataset:
    """Segments of T steps over a folder of episodes, read lazily. ``dataset[i]`` -> dict of NumPy arrays:

    frames (T, S, S, 3) uint8, button / camera (T,) int64 targets, prev_button / prev_camera (T,) int64
    (a_{t-1} among the kept steps; null at the episode start), first (T,) bool (segment start), start (T,) bool
    (the episode's first kept step: only in its first segment), mask (T,) bool.

    ``features``: the key of a frozen backbone whose cached embeddings (groot/features.py) the items carry instead
    of the pixels: x (T, d) float32 in place of frames, and goal_x in place of goal_frames.
    """

    def __init__(self, root: Union[str, Path], image_size: int, chunk: int = 128, drop_null: bool = True,
                 min_steps: int = 2, features: Optional[str] = None):
        self.root, self.image_size, self.chunk = Path(root), image_size, chunk
        self.features = features
        if not self.root.is_dir():
            raise EpisodeFormatError(f"{self.root}: not a directory of episode folders")
        folders = sorted(p for p in self.root.iterdir() if p.is_dir())
        if (self.root / "actions.jsonl").is_file():
            folders = [self.root]  # a single episode folder is accepted too
        if not folders:
            raise EpisodeFormatError(f"{self.root}: no episode folders (see groot/data.py for the format)")
        self.episodes = [Episode.open(p, drop_null) for p in folders]
        self.segments: list[tuple[int, int]] = []  # (episode, start position in keep)
        for e, ep in enumerate(self.episodes):
            for start in range(0, len(ep.keep), chunk):
                if len(ep.keep) - start >= min_steps:
                    self.segments.append((e, start))
        if not self.segments:
            raise EpisodeFormatError(f"{self.root}: no segment of >= {min_steps} non-null steps in any episode")

    def __len__(self) -> int:
        return len(self.segments)

    def __getitem__(self, i: int) -> dict:
        e, start = self.segments[i]
        ep, T = self.episodes[e], self.chunk
        idx = ep.keep[start:start + T]
        n = len(idx)
        prev = ep.keep[start - 1:start + n - 1] if start > 0 else np.concatenate([[-1], idx[:-1]])
        prev_button = np.where(prev >= 0, ep.buttons[np.maximum(prev, 0)], A.NULL_BUTTON)
        prev_camera = np.where(prev >= 0, ep.cameras[np.maximum(prev, 0)], A.NULL_CAMERA)
        seen = self._seen(ep, idx)

        def pad(a: np.ndarray, value: int) -> np.ndarray:
            out = np.full((T,) + a.shape[1:], value, dtype=a.dtype)
            out[:n] = a
            return out

        first = np.zeros(T, dtype=bool)
        first[0] = True
        episode_start = np.zeros(T, dtype=bool)
        episode_start[0] = start == 0
        mask = np.zeros(T, dtype=bool)
        mask[:n] = True
        return {
            "x" if self.features else "frames": pad(seen, 0), "button": pad(ep.buttons[idx], A.NULL_BUTTON),
            "camera": pad(ep.cameras[idx], A.NULL_CAMERA), "prev_button": pad(prev_button, A.NULL_BUTTON),
            "prev_camera": pad(prev_camera, A.NULL_CAMERA), "first": first, "start": episode_start, "mask": mask,
        }

    def with_features(self, key: Optional[str]) -> "EpisodeDataset":
        """The same segments, their items carrying backbone ``key``'s cached embeddings (None: the pixels)."""
        twin = copy.copy(self)
        twin.features = key
        return twin

    def _seen(self, ep: Episode, idx: np.ndarray) -> np.ndarray:
        """What the model is given of steps ``idx``: frames (n, S, S, 3) uint8, or their embeddings (n, d) float32."""
        if self.features:
            return np.asarray(ep.features(self.features)[idx], dtype=np.float32)
        return resize_frames(np.asarray(ep.frames()[idx]), self.image_size)

    def batch(self, indices: Sequence[int]) -> dict:
        items = [self[i] for i in indices]
        return {k: np.stack([it[k] for it in items]) for k in items[0]}

    def goal_batch(self, indices: Sequence[int], rng: np.random.Generator, k: int) -> dict:
        """Hindsight-relabelled goals (STEVE-1): for each segment, the ``k`` kept frames ending at a step drawn
        uniformly from its own last step to the end of its episode, i.e. a state the episode went on to reach.
        -> {"goal_frames" (B, k, S, S, 3) uint8 (with ``features``: "goal_x" (B, k, d) float32), "goal_mask" (B, k)
        bool}; a window that would start before the episode's first kept step is shorter, left-padded and masked."""
        frames = None
        mask = np.zeros((len(indices), k), dtype=bool)
        for row, i in enumerate(indices):
            e, start = self.segments[i]
            ep = self.episodes[e]
            last = min(start + self.chunk, len(ep.keep)) - 1  # position (in keep) of the segment's last step
            end = int(rng.integers(last, len(ep.keep)))        # the goal's last step: this one or a later one
            idx = ep.keep[max(0, end - k + 1):end + 1]
            seen = self._seen(ep, idx)
            if frames is None:
                frames = np.zeros((len(indices), k) + seen.shape[1:], dtype=seen.dtype)
            frames[row, k - len(idx):] = seen
            mask[row, k - len(idx):] = True
        return {"goal_x" if self.features else "goal_frames": frames, "goal_mask": mask}


# ------------------------------------------------------------------------------------ synthetic episodes
def write_episode(folder: Union[str, Path], frames: np.ndarray, actions: Sequence[dict], meta: Optional[dict] = None,
                  as_video: bool = False) -> Path:
    """Write one episode in the documented format (frames.npy, or video.mp4 via PyAV H.264 when ``as_video``)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    frames = np.asarray(frames, dtype=np.uint8)
    if len(frames) != len(actions):
        raise ValueError(f"{len(frames)} frames but {len(actions)} actions")
    if as_video:
        import av

        with av.open(str(folder / "video.mp4"), "w") as c:
            s = c.add_stream("h264", rate=20)
            s.width, s.height, s.pix_fmt = frames.shape[2], frames.shape[1], "yuv420p"
            for f in frames:
                for p in s.encode(av.VideoFrame.from_ndarray(f, format="rgb24")):
                    c.mux(p)
            for p in s.encode():
                c.mux(p)
    else:
        np.save(folder / "frames.npy", frames)
    with open(folder / "actions.jsonl", "w") as f:
        for a in actions:
            f.write(json.dumps({k: (np.asarray(v).tolist()) for k, v in a.items()}) + "\n")
    if meta is not None:
        (folder / "meta.json").write_text(json.dumps(meta))
    return folder


def make_synthetic_episodes(root: Union[str, Path], n_episodes: int = 2, length: int = 64, size: int = 32, seed: int = 0,
                            as_video: bool = False) -> Path:
    """A tiny learnable world for tests: each episode has a "skill" (its colour) and a fixed action pattern
    that depends on the skill and on a moving bar in the frame, so both the goal and the frames carry signal."""
    rng = np.random.default_rng(seed)
    root = Path(root)
    skills = [  # (button index, camera index) patterns: forward+attack, jump+left, use with camera moves
        [A.env_to_agent({"forward": 1, "attack": 1}), A.env_to_agent({"forward": 1})],
        [A.env_to_agent({"jump": 1, "left": 1}), A.env_to_agent({"camera": [0.0, 5.0]})],
        [A.env_to_agent({"use": 1, "camera": [-5.0, 0.0]}), A.env_to_agent({"hotbar.3": 1})],
    ]
    for e in range(n_episodes):
        skill = e % len(skills)
        frames = np.zeros((length, size, size, 3), dtype=np.uint8)
        frames[..., skill] = 120 + rng.integers(0, 20)
        actions = []
        for t in range(length):
            phase = (t // 4) % 2
            bar = (t * 3) % size
            frames[t, :, bar:bar + 3, :] = 255 if phase else 30
            b, c = skills[skill][phase]
            actions.append(A.agent_to_env(b, c))
        write_episode(root / f"ep_{e:04d}", frames, actions, {"skill": skill}, as_video=as_video)
    return root
