"""Inference: encode a reference video once, then act step by step with a recurrent K/V memory.

    agent = GrootAgent.load("groot_small.pt", seed=0)
    agent.reset(reference_video, bias_video=travel_video, cond_scale=1.5)   # videos: (T, H, W, 3) uint8
    action = agent.act({"pov": frame})                                      # a MineRL action dict

The same class drives the twins (``GrootConfig.conditioning``): VPT(bc) ignores the reference (its actions cannot
depend on it); STEVE-1(visual) embeds the last 16 frames of the reference instead of the first 128.

Batched episodes: pass a list of B reference videos (or ``batch_size=B``) to ``reset`` and a list of B
observations to ``act``; you get a list of B action dicts. Each step costs the same at step 600 as at step 10:
the decoder keeps only the last ``memory`` (128) keys/values per layer.

Condition scale (paper appendix "Inference", from STEVE-1): two branches with separate memories see the same
observations, one conditioned on the task video and one on a 128-frame free-travel video; their log-softmax
logits are combined as (1 + lambda) * f(o, g_goal) - lambda * f(o, g_bias) and sampled with the Gumbel-max trick
(the model's temperature divides the logits inside its heads, as the released code; ``temperature=`` here is an
extra sampling temperature on top, 1 by default). Both branches run in one batched decoder call and share the
frame embedding.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np
import torch
from torch.nn import functional as F

from . import actions as A
from .data import active_frames, resize_frames
from .config import BUNDLED_WEIGHTS
from .model import Groot
from .train import load_checkpoint

VideoLike = Union[np.ndarray, Sequence[np.ndarray]]
# one MineRL action list per reference video (a list of lists for B videos)
ActionsLike = Union[Sequence[dict], Sequence[Sequence[dict]]]
# {"pov": HxWx3 uint8} for one episode, or a list of B such dicts (or bare HxWx3 frames)
ObsLike = Union[dict, Sequence[Union[dict, np.ndarray]]]
# the trained small-preset checkpoints shipped with the package (how each was made: groot/weights/README.md)
WEIGHTS = Path(__file__).resolve().parent / "weights"
BUNDLED_FILES = {name: WEIGHTS / file for name, file in BUNDLED_WEIGHTS.items()}
BUNDLED = BUNDLED_FILES["bundled"]


def checkpoint_path(ckpt: Union[str, Path]) -> Path:
    """A checkpoint path; the names of ``BUNDLED_FILES`` ("bundled", "bundled:vpt-bc", ...) give the shipped ones."""
    return BUNDLED_FILES.get(str(ckpt), Path(ckpt))


def combine_logits(logp_goal: torch.Tensor, logp_bias: Optional[torch.Tensor], cond_scale: float) -> torch.Tensor:
    """(1 + lambda) * logp_goal - lambda * logp_bias (any shape); with no bias branch, logp_goal itself."""
    if logp_bias is None or cond_scale == 0:
        return logp_goal
    return (1.0 + cond_scale) * logp_goal - cond_scale * logp_bias


def gumbel_noise(shape: Sequence[int], generator: torch.Generator, device: Union[str, torch.device]) -> torch.Tensor:
    """Standard Gumbel noise of ``shape`` (float64) on ``device``. Drawn from ``generator`` on its own device (a CPU
    generator gives the same samples whatever device the model runs on) and then moved to ``device``."""
    u = torch.rand(shape, generator=generator, dtype=torch.float64, device=generator.device).clamp_(1e-12, 1 - 1e-12)
    g = -torch.log(-torch.log(u))
    return g.to(device) if torch.device(device).type != "mps" else g.float().to(device)


def gumbel_max(logits: torch.Tensor, generator: torch.Generator, temperature: float = 1.0) -> torch.Tensor:
    """Sample argmax(logits / T + Gumbel noise) along the last dim (exact categorical sampling). T = 0: argmax.
    The result is on the logits' device (the noise is moved there)."""
    if temperature == 0:
        return logits.argmax(-1)
    dtype = torch.float32 if logits.device.type == "mps" else torch.float64  # MPS has no float64
    noise = gumbel_noise(logits.shape, generator, logits.device).to(dtype)
    return (logits.to(dtype) / temperature + noise).argmax(-1)


class GrootAgent:
    """A GROOT policy driven by a reference video; keeps per-episode recurrent state between ``act`` calls."""

    def __init__(self, model: Groot, device: Union[str, torch.device] = "cpu", seed: int = 0,
                 temperature: Optional[float] = None):
        self.model = model.to(device).eval()
        self.config = model.config
        self.device = torch.device(device)
        # an extra sampling temperature: the checkpoint's own (config.temperature) is applied inside the heads
        self.temperature = 1.0 if temperature is None else float(temperature)
        self.generator = torch.Generator().manual_seed(seed)
        self.goal: Optional[torch.Tensor] = None
        self.state: Optional[list] = None  # the decoder's memory, made by reset
        self.generators: Optional[list] = None  # per-episode samplers (reset with a list of seeds)
        self.cond_scale = 0.0

    @classmethod
    def load(cls, ckpt: Union[str, Path], device: Union[str, torch.device] = "cpu", seed: int = 0,
             temperature: Optional[float] = None) -> "GrootAgent":
        """``ckpt="bundled"``: the trained small-preset GROOT shipped in groot/weights/ ("bundled:vpt-bc",
        "bundled:steve1-visual": its twins)."""
        model, _ = load_checkpoint(checkpoint_path(ckpt), map_location=device)
        return cls(model, device=device, seed=seed, temperature=temperature)

    # ------------------------------------------------------------------ episodes
    def _encode(self, video: VideoLike, batch_size: Optional[int],
                actions: Optional[ActionsLike] = None) -> torch.Tensor:
        """One video (T, H, W, 3) -> its goal repeated batch_size times; a list of B videos -> B goals (B, N, d).
        Idle frames are dropped first, as training drops null-action steps (``groot.data.active_frames``; with the
        video's ``actions`` the rule is exactly training's)."""
        single = isinstance(video, np.ndarray) and video.ndim == 4
        videos = [video] if single else list(video)
        if not single and batch_size is not None and len(videos) != batch_size:
            raise ValueError(f"{len(videos)} reference videos for batch_size {batch_size}")
        n = self.config.max_video_len
        if actions is not None and single:
            actions = [actions]
        if actions is not None and len(actions) != len(videos):
            raise ValueError(f"{len(actions)} action lists for {len(videos)} reference videos")
        goals = []
        for i, v in enumerate(videos):  # one at a time: the encoder's activations stay small, lengths may differ
            v = np.asarray(v)
            if v.ndim != 4 or v.shape[-1] != 3 or len(v) == 0:
                raise ValueError(f"a reference video must be (T, H, W, 3) uint8 with T >= 1, got {v.shape}")
            v = active_frames(v, None if actions is None else actions[i])
            v = v[-self.config.goal_frames:] if self.config.conditioning == "last_frames" else v[:n]
            clip = torch.from_numpy(resize_frames(v, self.config.image_size)).to(self.device)[None]
            goals.append(self.model.encode_video(clip))
        goal = torch.cat(goals)  # (B, N, d)
        if single and batch_size:
            goal = goal.expand(batch_size, -1, -1)
        return goal

    @property
    def conditioned(self) -> bool:
        """False for VPT(bc) (conditioning "none"): references are then accepted and ignored."""
        return self.config.conditioning != "none"

    @torch.no_grad()
    def reset(self, reference_video: Optional[VideoLike] = None, bias_video: Optional[VideoLike] = None,
              cond_scale: Optional[float] = None, batch_size: Optional[int] = None,
              seed: Union[int, Sequence[int], None] = None,
              reference_actions: Optional[ActionsLike] = None) -> None:
        """Start new episode(s): encode the reference video(s) once (goal = mu) and clear memory.

        reference_video: (T, H, W, 3) uint8 for one goal (repeated ``batch_size`` times), or a list of B videos.
        bias_video: same forms; enables the condition scale. cond_scale: lambda (default 1.5, the paper's value,
        when a bias video is given). seed: reseed the sampler (same seed -> same actions); a list of B seeds gives each
        episode its own sampler, so that its actions depend on its own inputs only, not on the rest of the batch
        (common random numbers for comparing references or condition scales). reference_actions: the
        MineRL action dicts of the reference video (a list, or a list of lists for B videos), if known: its
        null-action frames are then dropped exactly as in training; without them idle (unchanged) frames are.

        An unconditioned model (VPT(bc)) never looks at the videos: only their number (or ``batch_size``) is used,
        so its actions are exactly those of any other reference, and the condition scale does not apply.
        """
        self.generators = None
        if isinstance(seed, (list, tuple)):  # one sampler per episode: its actions do not depend on the batch
            self.generators = [torch.Generator().manual_seed(int(s)) for s in seed]
        elif seed is not None:
            self.generator.manual_seed(seed)
        self.bias_goal = None
        self.cond_scale = 0.0
        if not self.conditioned:
            single = reference_video is None or (isinstance(reference_video, np.ndarray) and reference_video.ndim == 4)
            B = (batch_size or 1) if single else len(reference_video)
            if B < 1:
                raise ValueError("reset needs at least one episode")
            self.goal = None
            self._start(B)
            return
        if reference_video is None:
            raise ValueError(f"a {self.config.conditioning!r}-conditioned agent needs a reference video")
        self.goal = self._encode(reference_video, batch_size, reference_actions)  # (B, N, d)
        B = self.goal.shape[0]
        if bias_video is not None:
            self.cond_scale = 1.5 if cond_scale is None else float(cond_scale)
            bias = self._encode(bias_video, None)
            if bias.shape[0] == 1 and B > 1:
                bias = bias.expand(B, -1, -1)
            if bias.shape[0] != B:
                raise ValueError(f"{bias.shape[0]} bias videos for {B} episodes")
            self.bias_goal = bias
        elif cond_scale:
            raise ValueError("cond_scale needs a bias_video (the free-travel reference)")
        self._start(B)

    def _start(self, B: int) -> None:
        if self.generators is not None and len(self.generators) != B:
            raise ValueError(f"{len(self.generators)} seeds for {B} episodes")
        self.batch_size = B
        n_branches = 2 if self._two_branches else 1
        self.state = self.model.initial_state(B * n_branches, self.device)
        self.first = torch.ones(B * n_branches, 1, dtype=torch.bool, device=self.device)
        self.prev_button = torch.full((B, 1), A.NULL_BUTTON, dtype=torch.long, device=self.device)
        self.prev_camera = torch.full((B, 1), A.NULL_CAMERA, dtype=torch.long, device=self.device)
        self.steps = 0

    @property
    def _two_branches(self) -> bool:
        return self.bias_goal is not None and self.cond_scale != 0

    # ------------------------------------------------------------------ stepping
    def _povs(self, obs: ObsLike) -> tuple[np.ndarray, bool]:
        single = isinstance(obs, dict)
        items = [obs] if single else list(obs)
        if len(items) != self.batch_size:
            raise ValueError(f"got {len(items)} observations for {self.batch_size} episodes")
        povs = []
        for o in items:
            pov = o["pov"] if isinstance(o, dict) else o
            pov = np.asarray(pov)
            if pov.ndim != 3 or pov.shape[-1] != 3 or pov.dtype != np.uint8:
                raise ValueError(f"obs['pov'] must be HxWx3 uint8, got {pov.shape} {pov.dtype}")
            povs.append(resize_frames(pov[None], self.config.image_size)[0])
        return np.stack(povs), single

    @torch.no_grad()
    def action_logits(self, obs: ObsLike) -> tuple[torch.Tensor, torch.Tensor]:
        """Advance the memory by one step and return the combined log-probs ((B, 8641), (B, 121)) before
        temperature and sampling. ``act`` = this + sampling + bookkeeping of the previous action."""
        if self.state is None:
            raise RuntimeError("call reset(reference_video) before act()")
        povs, _ = self._povs(obs)
        frames = torch.from_numpy(povs).to(self.device)[:, None]  # (B, 1, S, S, 3)
        x = self.model.embed_frames(frames)  # (B, 1, d), shared by both branches
        goal, pb, pc = self.goal, self.prev_button, self.prev_camera
        if self._two_branches:
            x, goal = torch.cat([x, x]), torch.cat([self.goal, self.bias_goal])
            pb, pc = torch.cat([pb, pb]), torch.cat([pc, pc])
        (lb, lc), self.state = self.model.policy(x, pb, pc, self.first, goal, self.state)
        self.first = torch.zeros_like(self.first)
        lb, lc = F.log_softmax(lb[:, 0].float(), -1), F.log_softmax(lc[:, 0].float(), -1)  # (B*, 8641), (B*, 121)
        if self._two_branches:
            B = self.batch_size
            lb = combine_logits(lb[:B], lb[B:], self.cond_scale)
            lc = combine_logits(lc[:B], lc[B:], self.cond_scale)
        return lb, lc

    @torch.no_grad()
    def act(self, obs: ObsLike) -> Union[dict, list[dict]]:
        """obs: {"pov": HxWx3 uint8} (one episode) or a list of B such dicts -> MineRL action dict(s)."""
        single = isinstance(obs, dict)
        lb, lc = self.action_logits(obs)
        button, camera = self._sample(lb), self._sample(lc)  # (B,)
        self._took(button, camera)
        out = A.agent_to_env_batch(button.cpu().numpy(), camera.cpu().numpy())
        return out[0] if single else out

    def _sample(self, logits: torch.Tensor) -> torch.Tensor:
        if self.generators is None:
            return gumbel_max(logits, self.generator, self.temperature)
        return torch.cat([gumbel_max(logits[i:i + 1], g, self.temperature) for i, g in enumerate(self.generators)])

    def observe(self, actions: Union[dict, Sequence[dict]]) -> None:
        """After ``action_logits``: record the MineRL action(s) actually taken (one per episode) as the previous
        action, instead of sampling one: lets the agent be driven by actions chosen elsewhere (teacher forcing, or
        measuring two agents on one trajectory)."""
        items = [actions] if isinstance(actions, dict) else list(actions)
        if len(items) != self.batch_size:
            raise ValueError(f"got {len(items)} actions for {self.batch_size} episodes")
        button, camera = A.env_to_agent_batch(items)
        self._took(torch.from_numpy(np.asarray(button)), torch.from_numpy(np.asarray(camera)))

    def _took(self, button: torch.Tensor, camera: torch.Tensor) -> None:
        self.prev_button = button.to(self.device, torch.long)[:, None]
        self.prev_camera = camera.to(self.device, torch.long)[:, None]
        self.steps += 1
