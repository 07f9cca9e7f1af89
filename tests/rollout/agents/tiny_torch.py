"""A small torch policy, as a researcher would bring one: a conv net over the downscaled frame that picks buttons and
a camera turn. ``make`` is its factory (``--entry tests.rollout.agents.tiny_torch:make``); ``make_bad`` returns one
that answers a wrong action at a chosen step; ``signal_at``/``signal_file`` let a test know when an episode is under
way (the file is written at that step, and each later step takes ``slow_s``), to kill the server then."""
from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Optional, Sequence

import cv2
import numpy as np
import torch

BUTTONS = ("forward", "jump", "attack", "left", "right")


class TinyPolicy(torch.nn.Module):
    def __init__(self, hidden: int):
        super().__init__()
        self.conv = torch.nn.Sequential(torch.nn.Conv2d(3, 8, 5, stride=4), torch.nn.ReLU(),
                                        torch.nn.Conv2d(8, hidden, 3, stride=2), torch.nn.ReLU(),
                                        torch.nn.AdaptiveAvgPool2d(1), torch.nn.Flatten())
        self.buttons = torch.nn.Linear(hidden, len(BUTTONS))
        self.camera = torch.nn.Linear(hidden, 2)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.conv(x)
        return self.buttons(h), torch.tanh(self.camera(h)) * 10.0


class TinyTorchAgent:
    def __init__(self, hidden: int = 16, seed: int = 0, signal_at: Optional[int] = None,
                 signal_file: Optional[str] = None, slow_s: float = 0.0):
        torch.manual_seed(seed)
        self.net = TinyPolicy(hidden).eval()
        self.seed, self.signal_at, self.signal_file, self.slow_s = seed, signal_at, signal_file, slow_s
        self.resets: list[tuple[str, Optional[tuple]]] = []

    def reset(self, task: str, reference: Optional[np.ndarray]) -> None:
        self.resets.append((task, None if reference is None else tuple(reference.shape)))
        self.t = 0
        self.gen = torch.Generator().manual_seed(self.seed)

    @torch.no_grad()
    def act(self, observation: dict) -> dict:
        if self.signal_at is not None and self.t >= self.signal_at:
            if self.t == self.signal_at and self.signal_file:
                Path(self.signal_file).write_text(str(self.t))
            time.sleep(self.slow_s)
        self.t += 1
        small = cv2.resize(observation["pov"], (64, 36), interpolation=cv2.INTER_AREA)
        x = torch.from_numpy(small).permute(2, 0, 1).float().unsqueeze(0) / 255.0
        logits, camera = self.net(x)
        pressed = torch.bernoulli(torch.sigmoid(logits[0]), generator=self.gen).int().tolist()
        action: dict[str, Any] = dict(zip(BUTTONS, pressed))
        action["camera"] = camera[0].numpy().astype(np.float64)
        return action


class BadAgent(TinyTorchAgent):
    """Acts well until ``step``, then answers a wrong action: an unknown key or a camera out of range."""

    def __init__(self, step: int = 3, what: str = "key", **kw: Any):
        super().__init__(**kw)
        self.bad_step, self.what = step, what

    def act(self, observation: dict) -> dict:
        t = self.t
        action = super().act(observation)
        if t == self.bad_step:
            if self.what == "key":
                action["jumpp"] = 1
            else:
                action["camera"] = [0.0, 720.0]
        return action


class BatchTinyAgent:
    """B episodes at once (reset_batch / act_batch); episode ``bad_index`` answers a bad camera at ``bad_step``."""

    def __init__(self, bad_index: Optional[int] = None, bad_step: int = 2):
        self.one = TinyTorchAgent()
        self.bad_index, self.bad_step = bad_index, bad_step

    def reset(self, task: str, reference: Optional[np.ndarray]) -> None:
        self.reset_batch([task], [reference])

    def act(self, observation: dict) -> dict:
        return self.act_batch([observation])[0]

    def reset_batch(self, tasks: Sequence[str], references: Sequence[Optional[np.ndarray]]) -> None:
        self.tasks, self.t = list(tasks), 0
        self.one.reset(tasks[0], references[0])

    def act_batch(self, observations: Sequence[dict]) -> list[dict]:
        out = [self.one.act(o) for o in observations]
        if self.t == self.bad_step and self.bad_index is not None:
            out[self.bad_index]["camera"] = [float("nan"), 0.0]
        self.t += 1
        return out


def make(hidden: int = 16, seed: int = 0, **kw: Any) -> TinyTorchAgent:
    return TinyTorchAgent(hidden, seed, **kw)


def make_bad(step: int = 3, what: str = "key") -> BadAgent:
    return BadAgent(step, what)


def make_batch(bad_index: Optional[int] = None, bad_step: int = 2) -> BatchTinyAgent:
    return BatchTinyAgent(bad_index, bad_step)
