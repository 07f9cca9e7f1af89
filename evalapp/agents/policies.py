"""The code behind each agent kind: policies that act for B episodes stepped in lockstep.

A policy sees what an agent may see (the observation dict and the step's info) plus, for ``scripted`` only, the
env's privileged state (the world's experts read it, as MineRL's scripted baselines read the simulator).
``Policy(spec, references)`` makes one (the kind table, ``registry.KIND``, names the class of each kind);
``reset(envs, episodes)`` starts B episodes; ``act(observations, envs, infos)`` returns B MineRL action dicts.
A kind whose code is not ours (python, remote) may put an :class:`evalapp.agents.failures.AgentFailed` in place of
an episode's action, or raise one for all of them: that fails those episodes, never the rollout.

The world's own baselines (``scripted``, ``random``, ``noop``) are one *player* per episode: a callable
``player(obs, env) -> action`` with ``reset(env)``, the shape of the world's experts. ``make_player`` gives the one
``evalapp sim record`` plays; the kinds' policies hold one player per episode (:class:`PerEpisode`).
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

import numpy as np

from .loaded import kept
from .seeds import stable_int

if TYPE_CHECKING:
    from ..sim.env import SimEnv
    from .references import References
    from .registry import AgentSpec

GROOT_MODELS = 4  # GROOT checkpoints kept loaded in one process (a worker's agents; evaluate-agents' three)


class Policy:
    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        self.spec = spec

    def reset(self, envs: Sequence, episodes: Sequence) -> None:  # episodes: EpisodeSpec
        raise NotImplementedError

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list:
        raise NotImplementedError

    def close(self) -> None:
        """The unit is over (finished, failed or cancelled): release what the episodes held."""


class PerEpisode(Policy):
    """A policy that is one player per episode (``player(env, episode)``), each reset with its env."""

    def player(self, env: Optional[SimEnv], episode: Any) -> Callable:
        raise NotImplementedError

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        self.players = []
        for env, e in zip(envs, episodes):
            p = self.player(env, e)
            p.reset(env)
            self.players.append(p)

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list[dict]:
        return [p(o, env) for p, o, env in zip(self.players, observations, envs)]


class NoopPlayer:
    """Stands still."""

    def reset(self, env: Optional[SimEnv]) -> None:
        pass

    def __call__(self, obs: dict, env: Optional[SimEnv]) -> dict:
        from ..sim.actions import noop

        return noop()


@dataclass(frozen=True)
class RandomActions:
    """A distribution of random MineRL actions: each of ``buttons`` held with its probability (drawn in this order),
    the camera turn uniform in +-``camera[1]`` degrees (``("uniform", deg)``) or normal with sd ``camera[1]`` clipped
    to +-``camera[2]`` (``("normal", sd, clip)``), and the ``screen`` keys from a stream of their own (a random
    action presses the screen keys too; without them a right click that opens a crafting table would keep the
    player in its screen to the end, and drawing them apart leaves every other draw of a seed as it was)."""

    buttons: tuple[tuple[str, float], ...]
    camera: tuple
    screen: tuple[tuple[str, float], ...]

    def draw(self, rng: np.random.Generator, screen_rng: np.random.Generator) -> dict:
        from ..sim.actions import noop

        a = noop()
        for b, p in self.buttons:
            a[b] = int(rng.random() < p)
        if self.camera[0] == "uniform":
            a["camera"] = rng.uniform(-self.camera[1], self.camera[1], 2)
        else:
            a["camera"] = np.clip(rng.normal(0, self.camera[1], 2), -self.camera[2], self.camera[2])
        for k, p in self.screen:
            a[k] = int(screen_rng.random() < p)
        return a


RANDOM_BUTTONS = ("attack", "back", "jump", "left", "right", "sneak", "sprint", "use")


def kind_random(s: dict) -> RandomActions:
    """The ``random`` kind's distribution with settings ``s`` (registry.SETTINGS["random"]): forward with p_forward,
    each other movement/attack/use button with p_button, camera uniform in +-camera_deg, inventory and ESC."""
    return RandomActions((("forward", s["p_forward"]), *((b, s["p_button"]) for b in RANDOM_BUTTONS)),
                         ("uniform", s["camera_deg"]), (("inventory", s["p_inventory"]), ("ESC", s["p_esc"])))


def _world_random() -> RandomActions:
    """``evalapp sim record``'s random player: every button held with p = 0.15, camera ~ N(0, 5 degrees) clipped to
    +-20, and the screen keys at rates where a screen opens about once per 100 steps and stays open about 25 (at
    0.15 the inventory would toggle every few steps)."""
    from ..sim.actions import BUTTONS

    return RandomActions(tuple((k, 0.15) for k in BUTTONS if k not in ("ESC", "inventory")), ("normal", 5, 20),
                         (("inventory", 0.01), ("ESC", 0.03)))


class RandomPlayer:
    """One episode of random actions from ``actions``, the buttons and camera from ``seed``'s stream, the screen
    keys from ``screen_seed``'s: seeded, so a recording can be replayed. The floor every agent must beat."""

    def __init__(self, actions: RandomActions, seed: Any, screen_seed: Any):
        self.actions = actions
        self.rng, self.screen_rng = np.random.default_rng(seed), np.random.default_rng(screen_seed)

    def reset(self, env: Optional[SimEnv]) -> None:
        pass

    def __call__(self, obs: dict, env: Optional[SimEnv]) -> dict:
        return self.actions.draw(self.rng, self.screen_rng)


PLAYERS = ("scripted", "random", "noop")  # the built-in kinds that are the world's own baselines


def make_player(name: str, task_id: str, seed: int = 0) -> Callable:
    """The world's own baseline ``name`` (one of :data:`PLAYERS`) for one episode of ``task_id`` in world ``seed``:
    what ``evalapp sim record`` plays."""
    if name == "scripted":
        from ..sim.experts import make_expert

        return make_expert(task_id)
    if name == "random":
        return RandomPlayer(_world_random(), [seed, 99], [seed, 98])
    if name == "noop":
        return NoopPlayer()
    raise ValueError(f"unknown policy {name!r}; choose one of {', '.join(PLAYERS)}")


class NoopPolicy(PerEpisode):
    def player(self, env: Optional[SimEnv], episode: Any) -> NoopPlayer:
        return NoopPlayer()


class RandomPolicy(PerEpisode):
    """The ``random`` kind (:func:`kind_random`), seeded by the episode's world seed and the agent name, so a rerun
    makes the same video."""

    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        super().__init__(spec)
        self.actions = kind_random(spec.settings)

    def player(self, env: Optional[SimEnv], episode: Any) -> RandomPlayer:
        seed = stable_int(self.spec.name, episode.task, episode.seed)
        return RandomPlayer(self.actions, [seed], [seed, 1])


class ScriptedPolicy(PerEpisode):
    """The embedded world's expert of each episode's task (from a shared or group start, the expert that first
    picks the task's tool)."""

    def player(self, env: Optional[SimEnv], episode: Any) -> Callable:
        from ..sim.experts import make_expert
        from ..sim.experts.shared import make_start_expert
        from ..sim.tasks.shared import SharedStartTask

        task = getattr(env, "task", None)
        return make_start_expert(task) if isinstance(task, SharedStartTask) else make_expert(episode.task)


_GROOT_CACHE: OrderedDict = OrderedDict()  # (checkpoint, device) -> GrootAgent, the GROOT_MODELS used last


def groot_agent(spec: AgentSpec) -> Any:
    """The GrootAgent of a groot-kind spec: one per checkpoint and device per process, reused for every batch, with
    this spec's sampling temperature (two specs of one checkpoint may sample at two temperatures)."""
    from groot.agent import GrootAgent

    s = spec.settings
    agent = kept(_GROOT_CACHE, (s["checkpoint"], s["device"]),
                 lambda: GrootAgent.load(s["checkpoint"], device=s["device"]), GROOT_MODELS)
    agent.temperature = 1.0 if s["temperature"] is None else float(s["temperature"])
    return agent


class GrootPolicy(Policy):
    """A GROOT checkpoint: the B episodes go through the model as one batch each step.

    Goal = the task's reference video (128 frames by the scripted expert in another biome/seed); with
    ``cond_scale`` > 0 also the free-travel bias video. The twins run here too: STEVE-1(visual) is given the same
    reference (and embeds its last frames); VPT(bc) is given nothing. The observation is resized to the model's input
    (128x128 for the small preset) with cv2 INTER_LINEAR, as VPT does; the video keeps the full frame.
    """

    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        import torch

        from groot.errors import GrootError

        from .registry import AgentError

        if references is None:
            raise AgentError(f"agent {spec.name!r}: GROOT needs reference videos")

        # One torch thread: with two, OpenMP's spinning threads fought the renderer's numba threads and a
        # batch-4 step took 2.4 s instead of 0.07 s here. Parallelism comes from --workers instead.
        torch.set_num_threads(1)
        s = spec.settings
        try:
            self.agent = groot_agent(spec)
        except FileNotFoundError:
            raise AgentError(f"agent {spec.name!r}: checkpoint {s['checkpoint']} not found") from None
        except (GrootError, ValueError, RuntimeError, KeyError, OSError) as e:
            raise AgentError(f"agent {spec.name!r}: cannot load checkpoint {s['checkpoint']}: {e}") from None
        self.size = int(self.agent.config.image_size)
        self.spec = spec
        self.references = references  # callable task_id -> (T, H, W, 3) uint8; bias() -> (T, H, W, 3)

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        self.agent = groot_agent(self.spec)  # the process's one model of this checkpoint, at this spec's temperature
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
