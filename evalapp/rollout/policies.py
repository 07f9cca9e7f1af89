"""The code behind each agent kind: policies that act for B episodes stepped in lockstep.

A policy sees what an agent may see (the observation dict and the step's info) plus, for ``scripted`` only, the
env's privileged state (the world's experts read it, as MineRL's scripted baselines read the simulator).
``Policy(spec, references)`` makes one (the kind table, ``agents.KIND``, names the class of each kind);
``reset(envs, episodes)`` starts B episodes; ``act(observations, envs, infos)`` returns B MineRL action dicts.
A kind whose code is not ours (python, remote) may put an :class:`evalapp.agents.failures.AgentFailed` in place of
an episode's action, or raise one for all of them: that fails those episodes, never the rollout.
"""
from __future__ import annotations

import hashlib
import importlib
from typing import TYPE_CHECKING, Optional, Sequence

import numpy as np

from .agents import AgentSpec

if TYPE_CHECKING:
    from .references import References


def stable_int(*parts) -> int:
    """A 31-bit integer from ``parts`` that is the same on every machine and Python run (no hash())."""
    h = hashlib.blake2b(":".join(str(p) for p in parts).encode(), digest_size=8).digest()
    return int.from_bytes(h, "little") & 0x7FFFFFFF


class Policy:
    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        self.spec = spec

    def reset(self, envs: Sequence, episodes: Sequence) -> None:  # episodes: EpisodeSpec
        raise NotImplementedError

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list:
        raise NotImplementedError

    def close(self) -> None:
        """The unit is over (finished, failed or cancelled): release what the episodes held."""


class NoopPolicy(Policy):
    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        from ..sim.actions import noop

        self._noop = noop

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list[dict]:
        return [self._noop() for _ in observations]


class RandomPolicy(Policy):
    """Each step: forward with p_forward, each other button with p_button, ``inventory`` with p_inventory and
    ``ESC`` with p_esc (a random action presses the screen keys too; without them a right click that opens a
    crafting table would keep the agent in its screen to the end), camera uniform in +-camera_deg.
    Seeded by the episode's world seed and the agent name, so a rerun makes the same video."""

    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        super().__init__(spec)
        self.s = spec.settings
        self.name = spec.name

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        self.rngs = [np.random.default_rng([stable_int(self.name, e.task, e.seed)]) for e in episodes]
        # the screen keys draw from their own streams, so the buttons and camera are those of the same seed without them
        self.screen_rngs = [np.random.default_rng([stable_int(self.name, e.task, e.seed), 1]) for e in episodes]

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list[dict]:
        return [random_action(rng, srng, self.s) for rng, srng in zip(self.rngs, self.screen_rngs)]


RANDOM_BUTTONS = ("attack", "back", "jump", "left", "right", "sneak", "sprint", "use")


def random_action(rng: np.random.Generator, screen_rng: np.random.Generator, s: dict) -> dict:
    """One action of the ``random`` kind with settings ``s`` (agents.SETTINGS["random"]); the screen keys draw
    from ``screen_rng``."""
    from ..sim.actions import noop

    a = noop()
    a["forward"] = int(rng.random() < s["p_forward"])
    for b in RANDOM_BUTTONS:
        a[b] = int(rng.random() < s["p_button"])
    a["camera"] = rng.uniform(-s["camera_deg"], s["camera_deg"], 2)
    a["inventory"] = int(screen_rng.random() < s["p_inventory"])
    a["ESC"] = int(screen_rng.random() < s["p_esc"])
    return a


class ScriptedPolicy(Policy):
    """The embedded world's expert of each episode's task (from a shared or group start, the expert that first
    picks the task's tool)."""

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        from ..sim.experts import make_expert
        from ..sim.experts.shared import make_start_expert
        from ..sim.tasks.shared import SharedStartTask

        self.experts = []
        for env, e in zip(envs, episodes):
            task = getattr(env, "task", None)
            ex = make_start_expert(task) if isinstance(task, SharedStartTask) else make_expert(e.task)
            ex.reset(env)
            self.experts.append(ex)

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list[dict]:
        return [ex(o, env) for ex, o, env in zip(self.experts, observations, envs)]


_GROOT_CACHE: dict = {}


class GrootPolicy(Policy):
    """A GROOT checkpoint: the B episodes go through the model as one batch each step.

    Goal = the task's reference video (128 frames by the scripted expert in another biome/seed); with
    ``cond_scale`` > 0 also the free-travel bias video. The twins run here too: STEVE-1(visual) is given the same
    reference (and embeds its last frames); VPT(bc) is given nothing. The observation is resized to the model's input
    (128x128 for the small preset) with cv2 INTER_LINEAR, as VPT does; the video keeps the full frame.
    """

    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        from groot.agent import GrootAgent
        from groot.errors import GrootError

        import torch

        if references is None:
            from .agents import AgentError

            raise AgentError(f"agent {spec.name!r}: GROOT needs reference videos")

        # One torch thread: with two, OpenMP's spinning threads fought the renderer's numba threads and a
        # batch-4 step took 2.4 s instead of 0.07 s here. Parallelism comes from --workers instead.
        torch.set_num_threads(1)
        s = spec.settings
        key = (s["checkpoint"], s["device"])
        if key not in _GROOT_CACHE:  # one model per process, reused for every batch
            try:
                _GROOT_CACHE[key] = GrootAgent.load(s["checkpoint"], device=s["device"], temperature=s["temperature"])
            except FileNotFoundError:
                from .agents import AgentError

                raise AgentError(f"agent {spec.name!r}: checkpoint {s['checkpoint']} not found") from None
            except (GrootError, ValueError, RuntimeError, KeyError, OSError) as e:
                from .agents import AgentError

                raise AgentError(f"agent {spec.name!r}: cannot load checkpoint {s['checkpoint']}: {e}") from None
        self.agent = _GROOT_CACHE[key]
        self.size = int(self.agent.config.image_size)
        self.spec = spec
        self.references = references  # callable task_id -> (T, H, W, 3) uint8; bias() -> (T, H, W, 3)

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        seed = stable_int(self.spec.name, *[f"{e.task}/{e.seed}" for e in episodes])
        if not self.agent.conditioned:  # VPT(bc): no reference, no bias video
            self.agent.reset(None, batch_size=len(episodes), seed=seed)
            return
        refs = [self.references.frames(e.task) for e in episodes]
        lam = float(self.spec.settings["cond_scale"])
        bias = self.references.frames("bias") if lam > 0 else None
        self.agent.reset(refs, bias_video=bias, cond_scale=lam if lam > 0 else None, seed=seed)

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list[dict]:
        import cv2

        povs = [{"pov": cv2.resize(o["pov"], (self.size, self.size), interpolation=cv2.INTER_LINEAR)}
                for o in observations]
        return self.agent.act(povs)


def make_policy(spec: AgentSpec, references: Optional[References] = None) -> Policy:
    """The policy of ``spec``'s kind (``agents.KIND[kind].policy``, imported when first needed)."""
    from .agents import KIND, AgentError

    where = KIND[spec.kind].policy
    if where is None:
        raise AgentError(f"agent {spec.name!r} of kind {spec.kind!r} cannot act (videos only)")
    module, attr = where.split(":")
    return getattr(importlib.import_module(module), attr)(spec, references)


def check_experts(tasks: Sequence[str]) -> Optional[str]:
    """A message naming the tasks that have no scripted expert, or None."""
    from ..sim.experts import EXPERTS

    missing = [t for t in tasks if t not in EXPERTS]
    if missing:
        return (f"no scripted expert for {', '.join(missing)} (experts exist for: {', '.join(sorted(EXPERTS))})")
    return None
